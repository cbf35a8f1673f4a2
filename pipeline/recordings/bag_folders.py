"""A ROS 2 bag folder's storage files: their order, which looks broken, what metadata.yaml says."""

from __future__ import annotations

import struct
from pathlib import Path

from pipeline.recordings.salvage_mcap import MCAP_MAGIC


def storage_files(folder: Path) -> list[Path]:
    """A ROS 2 bag folder's storage files, in the order metadata.yaml lists them (else by name)."""
    files = sorted(p for p in folder.iterdir() if p.suffix in (".mcap", ".db3"))
    try:
        import yaml

        info = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        listed = [folder / name for name in info["relative_file_paths"]]
        return [p for p in listed if p.is_file()] + [p for p in files if p not in listed]
    except Exception:  # missing or broken metadata.yaml: by name
        return files


def broken_storage(path: Path) -> str:
    """For a bag folder, which storage file inside it looks broken and how ('' if none does):
    an MCAP file without its end magic, a sqlite3 file shorter than its header's page count."""
    if not path.is_dir():
        return ""
    found = []
    for file in storage_files(path):
        size = file.stat().st_size
        with file.open("rb") as stream:
            head = stream.read(100)
            stream.seek(max(0, size - 8))
            tail = stream.read(8)
        if size == 0:
            found.append(f"{file.name} is empty")
        elif file.suffix == ".mcap" and tail != MCAP_MAGIC:
            found.append(f"{file.name} is cut short (no MCAP end magic; {size} bytes)")
        elif file.suffix == ".db3" and len(head) == 100:
            pages = struct.unpack_from(">I", head, 28)[0] * (struct.unpack_from(">H", head, 16)[0] or 65536)
            if size < pages:
                found.append(f"{file.name} is cut short ({size} of the {pages} bytes its header gives)")
    return f" ({'; '.join(found)})" if found else ""


def ros2_expectation(path: Path) -> tuple[int | None, float | None]:
    """Message count and duration (s) a ROS 2 bag folder's metadata.yaml gives, if it does."""
    try:
        import yaml

        info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        return int(info["message_count"]), float(info["duration"]["nanoseconds"]) / 1e9
    except Exception:
        return None, None
