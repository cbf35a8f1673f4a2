"""The software Vulkan driver of the checkout, found without the set-up's environment."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline import vulkan


def _checkout(root: Path) -> Path:
    icd = root / vulkan.CHECKOUT_ICD
    icd.parent.mkdir(parents=True)
    icd.write_text("{}")
    return icd


def test_a_shell_without_the_variable_gets_the_checkouts_driver(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    icd = _checkout(tmp_path)
    monkeypatch.delenv("VK_ICD_FILENAMES", raising=False)
    monkeypatch.delenv("MESA_SHADER_CACHE_DIR", raising=False)
    monkeypatch.setattr(vulkan, "gpu_driver", lambda: False)  # the machine's drivers are not the subject
    assert vulkan.use_checkout_vulkan(tmp_path) == str(icd)
    assert vulkan.os.environ["VK_ICD_FILENAMES"] == str(icd)
    assert vulkan.os.environ["MESA_SHADER_CACHE_DIR"] == str(tmp_path / ".cache" / "mesa-shaders")


def test_a_value_set_a_gpu_or_no_unpacked_driver_changes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _checkout(tmp_path / "with")
    monkeypatch.setenv("VK_ICD_FILENAMES", "/chosen/icd.json")
    assert vulkan.use_checkout_vulkan(tmp_path / "with") is None
    assert vulkan.os.environ["VK_ICD_FILENAMES"] == "/chosen/icd.json"
    monkeypatch.delenv("VK_ICD_FILENAMES")
    assert vulkan.use_checkout_vulkan(tmp_path / "without") is None
    monkeypatch.setattr(vulkan, "gpu_driver", lambda: True)
    assert vulkan.use_checkout_vulkan(tmp_path / "with") is None
    assert "VK_ICD_FILENAMES" not in vulkan.os.environ


def test_a_gpu_driver_is_an_nvidia_icd_file_or_a_render_node(tmp_path: Path) -> None:
    icd, dri = tmp_path / "icd.d", tmp_path / "dri"
    icd.mkdir()
    dri.mkdir()
    (icd / "lvp_icd.x86_64.json").write_text("{}")
    assert not vulkan.gpu_driver((icd,), dri)
    (icd / "nvidia_icd.json").write_text("{}")
    assert vulkan.gpu_driver((icd,), dri)
    (icd / "nvidia_icd.json").unlink()
    (dri / "renderD128").write_text("")
    assert vulkan.gpu_driver((icd, tmp_path / "absent"), dri)
