"""The package installed from its wheel (not editable) reads its schemas and a dataset."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from tests.conftest import REPO

PROGRAM = """
import sys
from pathlib import Path
sys.path.append(sys.argv[3])  # the source tree after the installed copy: its test helpers alone
import pipeline
from pipeline.cli import main
from pipeline.shards import DatasetWriter, Provenance, open_dataset
from pipeline.shards.schema import SCHEMAS_DIR
assert Path(pipeline.__file__).is_relative_to(sys.argv[1]), pipeline.__file__
assert Path(SCHEMAS_DIR).is_relative_to(sys.argv[1]), SCHEMAS_DIR
main(["schema", "sequence"])
from tests.shards.helpers import DIMS, sample_rows
with DatasetWriter(sys.argv[2], "sequence", DIMS, Provenance.collect()) as writer:
    writer.write_rows("train", sample_rows(3))
frame = open_dataset(sys.argv[2], "train").to_pandas(["sample_id", "points"])
print("read", len(frame), "rows of", open_dataset(sys.argv[2]).info.table)
"""


def test_a_wheel_install_runs_oksm_schema_and_reads_a_dataset(tmp_path: Path) -> None:
    wheels, site, source = tmp_path / "wheels", tmp_path / "site", tmp_path / "source"
    tracked = subprocess.run(["git", "ls-files"], cwd=REPO, check=True, capture_output=True, text=True)
    for name in tracked.stdout.split():  # a copy: building writes build/ into the tree it builds
        if (REPO / name).is_file():
            (source / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, source / name)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-q",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(wheels),
            ".",
        ],
        cwd=source,
        check=True,
        capture_output=True,
    )
    (wheel,) = wheels.glob("oksm_pipeline-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "pipeline/schemas/sequence.v2.json" in names and "pipeline/schemas/oksm.v1.json" in names
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site), str(wheel)],
        check=True,
        capture_output=True,
    )
    environment = {**os.environ, "PYTHONPATH": str(site)}
    environment.pop("OKSM_SCHEMAS_DIR", None)
    result = subprocess.run(
        [sys.executable, "-c", PROGRAM, str(site), str(tmp_path / "data"), str(REPO)],
        cwd=tmp_path,  # not the source tree: only the installed copy can be imported
        env=environment,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "points" in result.stdout and "read 3 rows of sequence" in result.stdout
