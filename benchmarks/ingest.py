"""Ingest throughput against bare reading of the same logs, and memory against recording length.

    python benchmarks/ingest.py [--frames 60] [--width 640 --height 480]
        [--compression lz4,rgb=none] [--sessions data/raw/sim ...]

Writes synthetic stereo RGB-D recordings in the four formats (textured images, depth in mm).
For each, and for the demonstration of every session under ``--sessions`` (by default the
recorder's in ``data/raw/sim`` when there: rendered content, which codecs treat otherwise
than the synthetic images), it reads every message's raw bytes with the bare reader (rosbags
AnyReader, or mcap for plain MCAP) and runs the full ingest (decode, pairing, frame-table
Parquet write), printing MB of log per second (the fastest of a few warm passes) and their
ratio (goal >= 0.5). Beside them, two ceilings of that ratio on this machine, each against
the bare read: pyarrow alone writing the decoded frames (the ingest's own table, held in
memory) with the same codecs (the ingest reads, decodes and pairs besides), and a byte copy
of the log's files, which decodes and encodes nothing (where it is near 0.5, no ingest that
writes as many bytes as it reads can reach the goal). Then the peak RSS of
ingesting a recording ten times longer against the short one (goal <= 1.2x), each in a
fresh process.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from pipeline.geometry import make_transform
from pipeline.recordings.frames import FRAME_COMPRESSION, FRAME_COMPRESSION_LEVEL, FRAME_ROW_GROUP_ROWS
from pipeline.recordings.session_folders import find_sessions
from pipeline.recordings.writers import FORMATS, SUFFIX, RecordingWriter
from pipeline.shards.codecs import Compression, column_codecs, column_levels, describe, parse_compression

RATIO_GOAL, MEMORY_GOAL = 0.5, 1.2
#: Timed passes of each reading (after an untimed one); the fastest counts.
REPEATS = 2


def write_recording(path: Path, fmt: str, frames: int, width: int, height: int) -> None:
    """A stereo recording of ``frames`` frames with camera-like content."""
    rng = np.random.default_rng(0)
    K = np.array([[600.0, 0, width / 2 - 0.5], [0, 600.0, height / 2 - 0.5], [0, 0, 1]])
    v, u = np.mgrid[0:height, 0:width]
    base = np.stack([(u * 255 // width), (v * 255 // height), ((u + v) * 127 // (width + height))], -1)
    with RecordingWriter(path, fmt) as writer:
        writer.write(
            "/tf_static", writer.tf(0, [("cam1", "cam2", make_transform(np.eye(3), [0.3, 0, 0]))]), 1
        )
        for i in range(frames):
            for camera in (1, 2):
                stamp = 1_000_000_000 + i * 66_666_667 + camera * 1_000_000
                rgb = np.clip(base + rng.normal(0, 3, base.shape), 0, 255).astype(np.uint8)
                depth = (800 + (u + i) % 400 + rng.normal(0, 2, u.shape)).astype(np.uint16)
                writer.write(
                    f"/camera{camera}/color/camera_info",
                    writer.camera_info(stamp, f"cam{camera}", width, height, K, np.zeros(5)),
                    stamp,
                )
                writer.write(
                    f"/camera{camera}/color/image_raw",
                    writer.image(stamp, f"cam{camera}", rgb, "rgb8"),
                    stamp,
                )
                writer.write(
                    f"/camera{camera}/depth/image_raw",
                    writer.image(stamp, f"cam{camera}", depth, "16UC1"),
                    stamp,
                )


def remove(path: Path) -> None:
    """Delete a log: a ROS 2 bag folder or a single file."""
    if path.is_dir():
        shutil.rmtree(path)
    else:
        path.unlink()


def size_of(path: Path) -> int:
    return sum(p.stat().st_size for p in ([path] if path.is_file() else path.rglob("*")) if p.is_file())


def bare_read(path: Path, fmt: str) -> float:
    """Seconds to read every message's bytes without decoding."""
    start = time.perf_counter()
    if fmt == "mcap":
        from mcap.reader import make_reader

        with path.open("rb") as stream:
            for _ in make_reader(stream).iter_messages():
                pass
    else:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore

        store = get_typestore(Stores.ROS1_NOETIC if fmt == "ros1" else Stores.ROS2_HUMBLE)
        with AnyReader([path], default_typestore=store) as reader:
            for _ in reader.messages():
                pass
    return time.perf_counter() - start


def parquet_write(table: pa.Table, work: Path, compression: Compression) -> float:
    """Seconds for pyarrow alone to write ``table`` (an ingest's frame table, in memory) to a new
    file with the same codec and row groups: what an ingest that read and decoded nothing
    would take."""
    target = work / "parquet_write.parquet"
    codecs = column_codecs(compression, table.schema)
    start = time.perf_counter()
    pq.write_table(
        table,
        target,
        row_group_size=FRAME_ROW_GROUP_ROWS,
        compression=codecs,
        compression_level=column_levels(codecs, FRAME_COMPRESSION_LEVEL),
        use_dictionary=False,
        write_statistics=False,
    )
    seconds = time.perf_counter() - start
    target.unlink()
    return seconds


def copy_log(path: Path, work: Path) -> float:
    """Seconds to copy the log's files byte for byte (``shutil``, no decode, no Parquet): the
    least any ingest that writes what it reads must spend, as a fraction of the bare read."""
    target = work / "copied_log"
    start = time.perf_counter()
    if path.is_dir():
        shutil.copytree(path, target)
    else:
        shutil.copyfile(path, target)
    seconds = time.perf_counter() - start
    remove(target)
    return seconds


def ingest(path: Path, out: Path, compression: Compression = FRAME_COMPRESSION) -> float:
    """Seconds for the full ingest of ``path`` into a frame table under ``out``. The last pass's
    table is removed first, untimed, as DVC removes a stage's outputs before it runs it."""
    from pipeline.recordings.formats import Recording
    from pipeline.recordings.frames import FrameDatasetWriter
    from pipeline.recordings.ingest import IngestConfig, ingest_recording
    from pipeline.shards.provenance import Provenance

    shutil.rmtree(out, ignore_errors=True)
    start = time.perf_counter()
    dataset = FrameDatasetWriter(out, Provenance(), compression)
    with Recording(path) as recording:
        ingest_recording(recording, IngestConfig(), lambda row: dataset.write("demo", row), path.name)
    dataset.close(None)
    return time.perf_counter() - start


def bare_format(path: Path) -> str:
    """How ``bare_read`` reads a recording: a ROS 1 bag, a ROS 2 bag folder, or plain MCAP."""
    return "ros1" if path.suffix == ".bag" else "ros2" if path.is_dir() else "mcap"


def measure(
    label: str, path: Path, fmt: str, work: Path, compression: Compression
) -> tuple[float, float, float]:
    """Print one row (bare read, ingest, pyarrow alone and a byte copy of the log, in MB of log
    per second); returns the ingest/bare ratio and its two ceilings."""
    megabytes = size_of(path) / 1e6
    # Best of REPEATS, after one untimed pass of each: the first ingest would otherwise pay
    # for importing pandas and the shard code (about 0.3 s), and the first read for a cold cache;
    # each ingest writes a new frame table where the last one's was.
    bare = megabytes / min(bare_read(path, fmt) for _ in range(REPEATS + 1))
    full = megabytes / min(ingest(path, work / "frames", compression) for _ in range(REPEATS + 1))
    table = pq.read_table(sorted((work / "frames").rglob("*.parquet")))
    write = megabytes / min(parquet_write(table, work, compression) for _ in range(REPEATS + 1))
    del table
    shutil.rmtree(work / "frames")
    copy = megabytes / min(copy_log(path, work) for _ in range(REPEATS + 1))
    print(
        f"{label:<28} {megabytes:6.0f} {bare:10.0f} {full:12.0f} {full / bare:6.2f} "
        f"{write:13.0f} {write / bare:8.2f} {copy:8.0f} {copy / bare:6.2f}"
    )
    return full / bare, write / bare, copy / bare


def benchmark(
    frames_short: int,
    width: int,
    height: int,
    compression: Compression,
    sessions: list[str | Path],
    work: Path,
) -> None:
    """Print the throughput table and the memory ratio, writing the logs under ``work``."""
    print(
        f"{frames_short} stereo frames at {width}x{height}, rgb8 + 16UC1 depth; frame table "
        f"{describe(compression)}"
    )
    print(
        f"{'recording':<28} {'MB':>6} {'bare MB/s':>10} {'ingest MB/s':>12} {'ratio':>6} "
        f"{'Parquet MB/s':>13} {'ceiling':>8} {'copy MB/s':>8} {'ratio':>6}"
    )
    ratios, ceilings, copies = [], [], []
    for fmt in FORMATS:
        path = work / f"demo_{fmt}{SUFFIX[fmt]}"
        write_recording(path, fmt, frames_short, width, height)
        ratio, ceiling, copy = measure(f"synthetic {fmt}", path, fmt, work, compression)
        ratios.append(ratio)
        ceilings.append(ceiling)
        copies.append(copy)
        remove(path)
    for session in find_sessions(sessions) if sessions else []:
        ratio, ceiling, copy = measure(
            session.name, session.demo, bare_format(session.demo), work, compression
        )
        ratios.append(ratio)
        ceilings.append(ceiling)
        copies.append(copy)
    print(
        f"ingest/bare ratio: worst {min(ratios):.2f}, best {max(ratios):.2f} (goal >= {RATIO_GOAL}); "
        f"pyarrow writing the decoded frames alone reaches {min(ceilings):.2f} at worst on this machine, "
        f"and copying the log byte for byte {min(copies):.2f}"
    )
    peaks, codec = [], json.dumps(compression)
    for frames in (frames_short, 10 * frames_short):
        path = work / f"memory_{frames}.mcap"
        write_recording(path, "mcap", frames, width, height)
        result = subprocess.run(
            [sys.executable, __file__, "--child", str(path), str(work / f"m{frames}"), codec],
            capture_output=True,
            text=True,
            check=True,
        )
        peaks.append(json.loads(result.stdout.strip().splitlines()[-1])["peak_rss_mb"])
        path.unlink()
    print(
        f"peak RSS: {peaks[0]:.0f} MB for {frames_short} frames, {peaks[1]:.0f} MB for {10 * frames_short} "
        f"frames: {peaks[1] / peaks[0]:.2f}x (goal <= {MEMORY_GOAL}x)"
    )


def peak_rss_mb() -> float:
    """This process's peak resident set since it started (``VmHWM``). Not ``getrusage``'s
    ``ru_maxrss``: Linux carries that over from the parent through fork and exec, so a child
    started by a big parent reports the parent's size."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("/proc/self/status has no VmHWM line (not Linux?)")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument(
        "--compression",
        type=parse_compression,
        default=FRAME_COMPRESSION,
        help="frame table codec (lz4, zstd, snappy, none), or per column: lz4,rgb=none (the default)",
    )
    default_sessions = [Path("data/raw/sim")] if Path("data/raw/sim").is_dir() else []
    parser.add_argument(
        "--sessions",
        nargs="*",
        type=Path,
        default=default_sessions,
        help="session folders whose demonstrations are measured too (default: data/raw/sim if present)",
    )
    parser.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        ingest(Path(args.child[0]), Path(args.child[1]), json.loads(args.child[2]))
        print(json.dumps({"peak_rss_mb": peak_rss_mb()}))
        return
    with tempfile.TemporaryDirectory(prefix="oksm-ingest-bench-") as work:  # gigabytes of logs: removed after
        compression = args.compression if isinstance(args.compression, str) else dict(args.compression)
        benchmark(args.frames, args.width, args.height, compression, args.sessions, Path(work))


if __name__ == "__main__":
    main()
