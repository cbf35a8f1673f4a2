"""Atomic writes: a file or a folder is the old one or the whole new one, never half of either."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.io import atomic_write_text, staged_folder


def _previous(path: Path) -> None:
    path.mkdir()
    (path / "old.txt").write_text("previous run")


def test_a_staged_folder_replaces_the_old_one_whole_on_success(tmp_path: Path) -> None:
    _previous(tmp_path / "out")
    with staged_folder(tmp_path / "out") as staging:
        assert staging.parent == tmp_path and not any(staging.iterdir())
        (staging / "new.txt").write_text("this run")
        assert (tmp_path / "out" / "old.txt").exists()  # untouched until the block ends
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["new.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_a_failed_block_leaves_the_old_folder_and_no_staging(tmp_path: Path) -> None:
    _previous(tmp_path / "out")
    with pytest.raises(RuntimeError, match="stage failed"), staged_folder(tmp_path / "out") as staging:
        (staging / "half.txt").write_text("half")
        raise RuntimeError("stage failed")
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["old.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_what_a_killed_run_left_is_cleaned_or_restored(tmp_path: Path) -> None:
    _previous(tmp_path / "out")
    (tmp_path / ".out.staging-new-abc").mkdir()  # killed while building
    with staged_folder(tmp_path / "out") as staging:
        (staging / "new.txt").write_text("this run")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    (tmp_path / "out").rename(tmp_path / ".out.staging-old-123")  # killed between the two renames
    with pytest.raises(KeyboardInterrupt), staged_folder(tmp_path / "out"):
        assert (tmp_path / "out" / "new.txt").read_text() == "this run"  # the old output came back
        raise KeyboardInterrupt
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_an_atomic_file_is_the_old_or_the_new(tmp_path: Path) -> None:
    atomic_write_text(tmp_path / "a.json", "old")
    with pytest.raises(ZeroDivisionError):
        from pipeline.io import atomic_path

        with atomic_path(tmp_path / "a.json") as temporary:
            temporary.write_text("half")
            raise ZeroDivisionError
    assert (tmp_path / "a.json").read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]
