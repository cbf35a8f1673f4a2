"""torch's CPU kernels pinned to AVX2 (pipeline.kernels), so that trainings repeat across machines."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline import kernels
from pipeline.kernels import CAPABILITY_VARIABLE, PINNED, cpu_has_avx2, pin_cpu_kernels


def _capability_in_fresh_process(**env: str) -> str:
    """What torch dispatches to in a new interpreter that imports torch and then pins, as a
    stage script does (its imports first, ``open_stage`` in ``main``)."""
    environment = {k: v for k, v in os.environ.items() if k not in PINNED} | env
    code = (
        "import torch, pipeline.kernels; pipeline.kernels.pin_cpu_kernels(); "
        "torch.ones(2) + 1; print(torch.backends.cpu.get_cpu_capability())"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], env=environment, capture_output=True, text=True, check=True
    )
    return result.stdout.strip().splitlines()[-1]


def test_avx2_is_read_from_the_cpu_flags(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(kernels.platform, "machine", lambda: "x86_64")
    with_avx2, without = tmp_path / "with", tmp_path / "without"
    with_avx2.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx avx2 fma\n")
    without.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx fma avx2x\n")
    assert cpu_has_avx2(with_avx2)
    assert not cpu_has_avx2(without)
    assert not cpu_has_avx2(tmp_path / "missing")
    monkeypatch.setattr(kernels.platform, "machine", lambda: "aarch64")
    assert not cpu_has_avx2(with_avx2)


def test_the_pin_keeps_a_users_choice_and_skips_cpus_without_avx2(monkeypatch: pytest.MonkeyPatch) -> None:
    for variable in PINNED:
        monkeypatch.delenv(variable, raising=False)
    monkeypatch.setattr(kernels, "cpu_has_avx2", lambda: False)
    assert pin_cpu_kernels() is None and not set(PINNED) & set(os.environ)
    monkeypatch.setattr(kernels, "cpu_has_avx2", lambda: True)
    assert pin_cpu_kernels() == "avx2"
    assert {variable: os.environ[variable] for variable in PINNED} == PINNED
    monkeypatch.setenv(CAPABILITY_VARIABLE, "default")
    monkeypatch.setenv("ONEDNN_MAX_CPU_ISA", "AVX512_CORE")
    assert pin_cpu_kernels() == "default" and os.environ["ONEDNN_MAX_CPU_ISA"] == "AVX512_CORE"


def test_the_pin_makes_torch_run_avx2_kernels() -> None:
    expected = "AVX2" if cpu_has_avx2() else None
    capability = _capability_in_fresh_process()
    if expected:
        assert capability == expected
    assert _capability_in_fresh_process(**{CAPABILITY_VARIABLE: "default"}) == "DEFAULT"


def test_importing_pipeline_sets_no_variable() -> None:
    environment = {k: v for k, v in os.environ.items() if k not in PINNED}
    code = (
        "import os, pipeline, pipeline.stage, pipeline.training.jobs, pipeline.cli; "
        f"print(sorted(set({sorted(PINNED)!r}) & set(os.environ)))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], env=environment, capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "[]"
