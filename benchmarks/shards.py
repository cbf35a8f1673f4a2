"""Shard store against bare pyarrow on the same samples, same zstd level, same row groups.

    python benchmarks/shards.py [--samples 1000] [--points 1024] [--data data/shards/sim]

Prints throughputs side by side and the ratios; goals: store write and read >= 0.8 of bare
pyarrow, the PyTorch loader (ShardStream through a DataLoader) >= 0.7 of bare pyarrow read.
The samples are synthetic (continuous points) unless ``--data`` names a sequence
dataset, whose first ``--samples`` training rows are used instead.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
from torch.utils.data import DataLoader

from pipeline.oksm import OKSM, Joint, JointType, oksm_to_dict
from pipeline.shards import DatasetWriter, Provenance, load_schema, open_dataset, rows_to_table
from pipeline.shards.torch_dataset import ShardStream
from pipeline.shards.writer import COMPRESSION

ROW_GROUP = 32
COLUMNS = ["points", "point_link", "dof", "camera_intrinsics"]


def _rows(count: int, points: int) -> list[dict[str, object]]:
    rng = np.random.default_rng(0)
    joint = Joint(
        type=JointType.REVOLUTE,
        direction=np.array([0, 0, 1.0]),
        position=np.array([0, 0, 1.0]),
        states=np.linspace(0, 1, 12),
        limits=(0.0, 1.0),
    )
    oksm = oksm_to_dict(OKSM("o", "fridge", "procedural", 12, (joint,)))
    # Continuous coordinates, as the renders and back-projected depth give (x and y of a pixel
    # are not on any grid): a millimetre grid let bare pyarrow's dictionary pages shrink
    # them to a thousand values, which no real cloud allows (reports/timings.md).
    base = rng.uniform(-0.5, 0.5, size=(12, points, 3)).astype(np.float32)
    return [
        {
            "sample_id": f"s{i:06d}",
            "object_id": "o",
            "category": "fridge",
            "source": "procedural",
            "split": "train",
            "seed": i,
            "dof": 1,
            "points": base + np.float32(i * 1e-3),
            "point_link": np.zeros((12, points), np.int16),
            "camera_intrinsics": np.eye(3, dtype=np.float32),
            "image_size": np.array([320, 240], np.int32),
            "camera_pose": np.eye(4, dtype=np.float32),
            "front_yaw": 0.0,
            "oksm": oksm,
        }
        for i in range(count)
    ]


def _best(run: Callable[[], object], repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--points", type=int, default=1024)
    parser.add_argument("--data", type=Path, help="a sequence dataset whose training rows to use")
    args = parser.parse_args()
    if args.data:
        dataset = open_dataset(args.data, "train")
        dims, schema = dataset.dimensions, dataset.schema.remove_metadata()
        table = dataset.to_pyarrow().head(args.samples).cast(schema)
        rows: list[dict[str, object]] = []
        args.samples, args.points = table.num_rows, dims["points"]
    else:
        dims = {"frames": 12, "points": args.points}
        schema = load_schema("sequence").arrow(dims)
        rows = _rows(args.samples, args.points)
        table = rows_to_table(rows, schema)
    work = Path(tempfile.mkdtemp(prefix="bench-shards-"))
    bare_file = work / "bare.parquet"
    store_root = work / "store"

    def write_bare() -> None:
        pq.write_table(
            table, bare_file, compression=COMPRESSION, compression_level=3, row_group_size=ROW_GROUP
        )

    def write_store() -> None:
        with DatasetWriter(
            store_root,
            "sequence",
            dims,
            Provenance(),
            row_group_rows=ROW_GROUP,
            target_shard_bytes=1 << 40,
        ) as writer:
            writer.split("train").write_table(table)

    def read_bare() -> None:
        file = pq.ParquetFile(bare_file)
        for index in range(file.num_row_groups):
            group = file.read_row_group(index, columns=COLUMNS)
            for name in ("points", "point_link", "camera_intrinsics"):
                group.column(name).combine_chunks().flatten().to_numpy()

    def read_store() -> None:
        for _ in open_dataset(store_root, "train").iter_arrays(COLUMNS):
            pass

    def read_torch() -> None:
        stream = ShardStream(store_root, "train", columns=COLUMNS, batch_size=ROW_GROUP)
        for _ in DataLoader(stream, batch_size=None, num_workers=0):
            pass

    samples = args.samples
    t_write_bare, t_write_store = _best(write_bare), _best(write_store)
    t_read_bare, t_read_store, t_torch = _best(read_bare), _best(read_store), _best(read_torch)
    t_rows = _best(lambda: rows_to_table(rows, schema), repeats=1) if rows else float("nan")
    size = sum(p.stat().st_size for p in store_root.rglob("*.parquet")) / 1e6
    source = f"the training rows of {args.data}" if args.data else "synthetic samples"
    print(f"{samples} {source}, 12 x {args.points} points, {size:.0f} MB zstd, row groups of {ROW_GROUP}")
    print(f"{'':28s}{'bare pyarrow':>14s}{'store':>14s}{'ratio':>8s}")
    lines = [
        ("write (samples/s)", t_write_bare, t_write_store, 0.8),
        ("read (samples/s)", t_read_bare, t_read_store, 0.8),
        ("PyTorch loader (samples/s)", t_read_bare, t_torch, 0.7),
    ]
    for name, bare, store, goal in lines:
        ratio = bare / store
        print(f"{name:28s}{samples / bare:14.0f}{samples / store:14.0f}{ratio:8.2f}   goal >= {goal}")
    if rows:
        print(f"(rows -> Arrow table, not in the ratios: {samples / t_rows:.0f} samples/s)")
    shutil.rmtree(work)


if __name__ == "__main__":
    main()
