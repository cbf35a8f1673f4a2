"""Which CPU kernels torch runs: AVX2 wherever the CPU has it, so that a training gives the
same weights on any x86-64 machine.

torch picks its vectorised kernels by the CPU (AVX2, or AVX-512 where present), and so does
oneDNN, which runs ScrewNet*'s LSTM; they sum in different orders, so the same training
drifts apart on the two from its first step. Both libraries read their variable at their
first operation: every entry point that runs torch (``pipeline.stage.open_stage`` with
``pins_torch``, the ``oksm`` command) calls ``pin_cpu_kernels`` before it. A value the user
set is kept (``ATEN_CPU_CAPABILITY=default`` or ``avx512`` to choose otherwise); CPUs without
AVX2 keep the libraries' choice, and their models differ.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

#: The environment variable torch's kernel dispatch reads.
CAPABILITY_VARIABLE = "ATEN_CPU_CAPABILITY"
#: Each library's variable and its value for AVX2, the kernels every x86-64 machine of the last decade runs.
PINNED = {CAPABILITY_VARIABLE: "avx2", "ONEDNN_MAX_CPU_ISA": "AVX2"}


def cpu_has_avx2(cpuinfo: Path = Path("/proc/cpuinfo")) -> bool:
    """Whether the CPU is x86-64 and lists the avx2 flag (Linux's ``/proc/cpuinfo``; False elsewhere)."""
    if platform.machine().lower() not in {"x86_64", "amd64"}:
        return False
    try:
        with cpuinfo.open(errors="replace") as lines:  # every core repeats its flags: the first will do
            flags = next((line for line in lines if line.startswith("flags")), "")
    except OSError:
        return False
    return "avx2" in flags.split()


def pin_cpu_kernels() -> str | None:
    """Ask torch and oneDNN for AVX2 kernels unless the CPU lacks them, each variable the user
    set kept; returns torch's variable afterwards (None: torch chooses)."""
    if cpu_has_avx2():
        for variable, value in PINNED.items():
            os.environ.setdefault(variable, value)
    return os.environ.get(CAPABILITY_VARIABLE)
