"""Which CPU kernels torch runs: AVX2 wherever the CPU has it, so that a training gives the
same weights on any x86-64 machine.

torch picks its vectorised kernels by the CPU (AVX2, or AVX-512 where present), and so does
oneDNN, which runs its LSTM; they sum in different orders. A default training on an AVX-512
machine drifts from the same training on an AVX2 one from its first epoch (Pokenet's mean
loss 5.4844379690 against 5.4844380485) and ends a different model (sim_test axis 1,
2026-12-20: 1.12° / 4.51 cm against 1.06° / 4.34 cm). With ``ATEN_CPU_CAPABILITY=avx2``
Pokenet and the GRU repeated the AVX2 machine's trainings bit for bit on the AVX-512
machine, at the same speed (``benchmarks/train.py``, 340-410 samples/s either way);
ScrewNet*'s LSTM needed ``ONEDNN_MAX_CPU_ISA=AVX2`` as well. Both libraries read their
variable at their first operation, so they are set when ``pipeline`` is imported; a value the
user set is kept (``ATEN_CPU_CAPABILITY=default`` or ``avx512`` to choose otherwise). CPUs
without AVX2 (other architectures, old x86) keep the libraries' choice, and their models differ.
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
