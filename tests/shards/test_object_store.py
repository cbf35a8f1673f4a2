"""The shards in an object store: ``dvc push`` and ``dvc pull`` through an S3 remote, and Ray
Data reading a published dataset from ``s3://``, against a local S3 server (moto) this module
starts on 127.0.0.1 and stops by its PID."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import boto3
import numpy as np
import pyarrow.fs as pafs
import pytest
import ray

from pipeline.shards import DatasetWriter, Provenance, open_dataset
from pipeline.shards.publish import filesystem, publish
from tests.shards.helpers import DIMS, sample_rows

BUCKET = "oksm-shards"
CREDENTIALS = {
    "AWS_ACCESS_KEY_ID": "testing",
    "AWS_SECRET_ACCESS_KEY": "testing",
    "AWS_DEFAULT_REGION": "us-east-1",
}


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@pytest.fixture(scope="module")
def s3(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A moto S3 server on loopback with one bucket; yields its endpoint URL (also set, with
    test credentials, as the AWS variables of this process for the module)."""
    port = _free_port()
    log = tmp_path_factory.mktemp("moto") / "server.log"
    server = subprocess.Popen(
        [str(Path(sys.executable).with_name("moto_server")), "-H", "127.0.0.1", "-p", str(port)],
        stdout=log.open("w"),
        stderr=subprocess.STDOUT,
    )
    endpoint = f"http://127.0.0.1:{port}"
    saved = {name: os.environ.get(name) for name in [*CREDENTIALS, "AWS_ENDPOINT_URL"]}
    os.environ.update(CREDENTIALS, AWS_ENDPOINT_URL=endpoint)
    try:
        client = boto3.client("s3", endpoint_url=endpoint)
        deadline = time.monotonic() + 60
        while True:
            try:
                client.create_bucket(Bucket=BUCKET)
                break
            except Exception:
                assert server.poll() is None, log.read_text()
                assert time.monotonic() < deadline, "moto_server did not answer in 60 s"
                time.sleep(0.3)
        yield endpoint
    finally:
        server.terminate()
        try:
            server.wait(10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _dataset(root: Path) -> Path:
    with DatasetWriter(root, "sequence", DIMS, Provenance(git_commit="s3"), row_group_rows=8) as writer:
        writer.write_rows("train", sample_rows(20, seed=1))
        writer.write_rows("val", sample_rows(6, seed=2, start=20))
    return root


def _dvc(repo: Path, *args: str) -> str:
    run = subprocess.run([sys.executable, "-m", "dvc", *args], cwd=repo, capture_output=True, text=True)
    assert run.returncode == 0, f"dvc {' '.join(args)}: {run.stdout}{run.stderr}"
    return run.stdout


def test_dvc_pushes_to_and_pulls_from_an_s3_remote(s3: str, tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    repo.mkdir()
    subprocess.run(["git", "init", "-q"], cwd=repo, check=True)
    _dvc(repo, "init", "-q")
    written = open_dataset(_dataset(repo / "data" / "sim")).content_hash()
    _dvc(repo, "add", "-q", "data/sim")
    _dvc(repo, "remote", "add", "-d", "store", f"s3://{BUCKET}/dvc")
    _dvc(repo, "remote", "modify", "store", "endpointurl", s3)
    _dvc(repo, "push", "-q")
    stored = boto3.client("s3", endpoint_url=s3).list_objects_v2(Bucket=BUCKET, Prefix="dvc/")
    assert stored.get("KeyCount", 0) >= 5  # the shards, meta files and the folder's listing
    shutil.rmtree(repo / "data" / "sim")
    shutil.rmtree(repo / ".dvc" / "cache")
    _dvc(repo, "pull", "-q")
    assert open_dataset(repo / "data" / "sim").content_hash() == written


def test_ray_data_reads_a_published_dataset_from_s3(s3: str, tmp_path: Path) -> None:
    root = _dataset(tmp_path / "sim")
    url = f"s3://{BUCKET}/published/sim"
    assert publish(root, url) == ["train", "val", "README.md", "meta"]  # meta last
    store, base = filesystem(url)
    assert isinstance(store, pafs.S3FileSystem)
    with store.open_input_stream(f"{base}/meta/info.json") as stream:
        shape = json.loads(stream.read())["shapes"]["points"]
    expected = {row["sample_id"]: row["points"] for row in sample_rows(20, seed=1)}
    try:
        loaded = ray.data.read_parquet(f"{url}/train", filesystem=store).take_all()
    finally:
        ray.shutdown()
    assert len(loaded) == 20
    for row in loaded:
        points = np.asarray(row["points"], np.float32).reshape(shape)
        assert np.array_equal(points, expected[row["sample_id"]])


def test_publishing_a_folder_that_is_not_a_dataset_names_it(s3: str, tmp_path: Path) -> None:
    with pytest.raises((FileNotFoundError, ValueError, SystemExit), match=str(tmp_path)):
        publish(tmp_path, f"s3://{BUCKET}/nothing")
