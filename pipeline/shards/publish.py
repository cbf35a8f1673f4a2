"""A dataset folder copied as it is to an object store (``s3://``, ``gs://``, a local path), so
that readers which take a URL (Ray Data, pyarrow, DuckDB, Hugging Face) load it from there.

pyarrow's filesystems do the copying. The shards go first and ``meta/`` last, so a reader that
finds ``meta/info.json`` finds every shard it names. An S3-compatible server other than AWS is
named by ``AWS_ENDPOINT_URL`` (or ``endpoint``), the credentials by the usual AWS variables.
"""

from __future__ import annotations

import os
from pathlib import Path
from urllib.parse import urlparse

import pyarrow.fs as pafs

from pipeline.shards.info import DatasetInfo


def filesystem(url: str, endpoint: str | None = None) -> tuple[pafs.FileSystem, str]:
    """The pyarrow filesystem of ``url`` and the path inside it; S3 at ``endpoint`` (or
    ``AWS_ENDPOINT_URL``) when given."""
    parsed = urlparse(url)
    endpoint = endpoint or os.environ.get("AWS_ENDPOINT_URL")
    if parsed.scheme == "s3" and endpoint:
        address = urlparse(endpoint)
        store = pafs.S3FileSystem(endpoint_override=address.netloc, scheme=address.scheme or "https")
        return store, parsed.netloc + parsed.path
    store, path = pafs.FileSystem.from_uri(url if parsed.scheme else str(Path(url).resolve()))
    return store, path


def publish(root: str | Path, url: str, endpoint: str | None = None) -> list[str]:
    """Copy the dataset at ``root`` to ``url``; returns what was copied, ``meta`` last."""
    root = Path(root)
    info = DatasetInfo.read(root)  # refuses a folder that is not a dataset, naming it
    store, base = filesystem(url, endpoint)
    local = pafs.LocalFileSystem()
    names = [name for name in [*sorted(info.splits), "README.md", "meta"] if (root / name).exists()]
    for name in names:
        if (root / name).is_dir():
            store.create_dir(f"{base}/{name}", recursive=True)
        pafs.copy_files(str((root / name).resolve()), f"{base}/{name}", local, store)
    return names
