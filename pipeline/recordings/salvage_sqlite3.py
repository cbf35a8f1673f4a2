"""The readable part of a damaged ROS 2 sqlite3 database, row by row until its pages end or break."""

from __future__ import annotations

import random
import shutil
import sqlite3
import struct
import tempfile
from collections import deque
from collections.abc import Iterator
from pathlib import Path

from pipeline.recordings.damage import Damage, RawMessage


def sqlite3_messages(path: Path, damage: Damage) -> Iterator[RawMessage]:
    """Messages of a ROS 2 sqlite3 database in row order, until its pages end or break. A cut
    file is read from a copy cut to whole pages and padded to the page count its header gives
    (else sqlite refuses its schema), with random bytes: a page of them reads as broken, and a
    message whose last bytes lie in them (a blob ending in the cut page) is dropped, not kept
    with invented bytes."""
    size = path.stat().st_size
    damage.total_bytes += size
    with path.open("rb") as stream:
        header = stream.read(100)
    if len(header) < 100 or not header.startswith(b"SQLite format 3\0"):
        damage.problem += f"; {path.name}: no sqlite3 header"
        damage.lost_bytes += size
        return
    page_size = struct.unpack_from(">H", header, 16)[0] or 65536
    whole_pages = size // page_size * page_size
    pages = struct.unpack_from(">I", header, 28)[0]
    padding = random.Random(0).randbytes(max(0, pages * page_size - whole_pages))
    with tempfile.TemporaryDirectory(prefix="oksm-salvage-") as folder:
        copy = Path(folder) / path.name
        shutil.copyfile(path, copy)
        if padding:
            with copy.open("r+b") as padded:
                padded.truncate(whole_pages)
                padded.seek(whole_pages)
                padded.write(padding)
        yield from _sqlite3_rows(copy, path, size, padding, damage)


def _sqlite3_rows(copy: Path, path: Path, size: int, padding: bytes, damage: Damage) -> Iterator[RawMessage]:
    read_bytes = 0
    held: deque[RawMessage] = deque()  # the last rows read, checked against the padding at the end
    connection = sqlite3.connect(f"file:{copy}?mode=ro&immutable=1", uri=True)
    try:
        topics = {row[0]: (row[1], row[2]) for row in connection.execute("SELECT id, name, type FROM topics")}
        rows = connection.execute("SELECT topic_id, timestamp, data FROM messages ORDER BY id")
        for topic_id, timestamp, data in rows:
            read_bytes += len(data or b"")
            if topic_id in topics and data is not None:
                held.append(RawMessage(*topics[topic_id], "", "cdr", int(timestamp), bytes(data)))
            if len(held) > _SQLITE_HELD:
                yield _kept(held.popleft(), damage)
    except sqlite3.DatabaseError as error:
        damage.problem += f"; {path.name}: stopped after {damage.kept_messages + len(held)} rows: {error}"
        damage.lost_bytes += max(0, size - read_bytes)
    finally:
        connection.close()
    for message in held:
        if padding and len(message.data) >= 16 and padding.find(message.data[-16:]) >= 0:
            damage.problem += f"; {path.name}: a message running into the cut dropped"
            continue
        yield _kept(message, damage)


#: Rows held back from a salvaged database until its end: only the last rows written can
#: run into a cut (sqlite appends the pages of each new row).
_SQLITE_HELD = 16


def _kept(message: RawMessage, damage: Damage) -> RawMessage:
    damage.keep(message.log_time_ns)
    return message
