"""The readable part of a damaged recording, as ``rosbag reindex`` and ``mcap recover`` find it.

Each reader walks its format's records in file order, needing no index, footer or summary,
and stops where the data ends or breaks: ROS 1 bags record by record (chunks decompressed
as far as they reach), MCAP files record by record (a chunk failing its CRC skipped, a cut
chunk decoded as far as it reaches), ROS 2 sqlite3 databases row by row (a cut file read
from a copy padded to the page count its header gives). What was kept and lost goes to a
``Damage``.
"""

from __future__ import annotations

import bz2
import mmap
import random
import shutil
import sqlite3
import struct
import tempfile
import zlib
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from typing import BinaryIO

ROS1_MAGIC = b"#ROSBAG V2.0\n"
MCAP_MAGIC = b"\x89MCAP0\r\n"
_OP_MESSAGE, _OP_CHUNK, _OP_CONNECTION = 0x02, 0x05, 0x07
_MCAP_SCHEMA, _MCAP_CHANNEL, _MCAP_MESSAGE, _MCAP_CHUNK, _MCAP_FOOTER = 0x03, 0x04, 0x05, 0x06, 0x02


@dataclass(frozen=True)
class RawMessage:
    """One undecoded message as a salvage reader finds it."""

    topic: str
    """Topic (channel) name."""
    msgtype: str
    """Type name as the file gives it (``sensor_msgs/Image``, ``sensor_msgs/msg/Image``)."""
    definition: str
    """The message definition the file carries (ROS 1 ``message_definition``, MCAP schema)."""
    encoding: str
    """``ros1`` or ``cdr`` (other MCAP encodings are passed on, for the caller to skip)."""
    log_time_ns: int
    """When it was recorded."""
    data: bytes
    """The serialised message."""


@dataclass
class Damage:
    """What a damaged recording kept and lost; filled in as its messages are read."""

    path: str
    """The damaged file."""
    problem: str
    """Why the normal reader refused it, or where this reader stopped."""
    total_bytes: int = 0
    """Size of the recording's files."""
    lost_bytes: int = 0
    """Bytes after the point where reading stopped, plus chunks skipped for a failed CRC."""
    kept_messages: int = 0
    """Messages read."""
    expected_messages: int | None = None
    """How many the recording says it holds (ROS 2 ``metadata.yaml``, a ROS 1 index), if it says."""
    first_ns: int | None = None
    """Log time of the first kept message."""
    last_ns: int | None = None
    """Log time of the last kept message."""
    expected_seconds: float | None = None
    """The recording's duration as its metadata gives it, if it does."""

    def keep(self, log_time_ns: int) -> None:
        """Count one kept message."""
        self.kept_messages += 1
        self.first_ns = log_time_ns if self.first_ns is None else min(self.first_ns, log_time_ns)
        self.last_ns = log_time_ns if self.last_ns is None else max(self.last_ns, log_time_ns)

    @property
    def kept_seconds(self) -> float:
        """Log-time span of the kept messages."""
        return 0.0 if self.first_ns is None or self.last_ns is None else (self.last_ns - self.first_ns) / 1e9

    @property
    def kept_share(self) -> float:
        """Share kept: of the messages the recording says it holds, else of its bytes."""
        if self.expected_messages:
            return min(1.0, self.kept_messages / self.expected_messages)
        if self.total_bytes:
            return max(0.0, 1.0 - self.lost_bytes / self.total_bytes)
        return 0.0

    def summary(self) -> dict[str, object]:
        """What the reports and metrics record."""
        lost = None if self.expected_messages is None else max(0, self.expected_messages - self.kept_messages)
        lost_seconds = (
            None if self.expected_seconds is None else max(0.0, self.expected_seconds - self.kept_seconds)
        )
        return {
            "file": self.path,
            "problem": self.problem,
            "kept_share": round(self.kept_share, 4),
            "kept_messages": self.kept_messages,
            "lost_messages": lost,
            "kept_seconds": round(self.kept_seconds, 3),
            "lost_seconds": None if lost_seconds is None else round(lost_seconds, 3),
            "total_bytes": self.total_bytes,
            "lost_bytes": self.lost_bytes,
        }


# ROS 1 ----------------------------------------------------------------------------------------


def _ros1_fields(raw: bytes) -> dict[str, bytes]:
    """A ROS 1 record header: length-prefixed ``name=value`` fields."""
    fields, at = {}, 0
    while at + 4 <= len(raw):
        (size,) = struct.unpack_from("<I", raw, at)
        field = raw[at + 4 : at + 4 + size]
        if len(field) < size or b"=" not in field:
            raise ValueError(f"malformed header field at byte {at}")
        name, _, value = field.partition(b"=")
        fields[name.decode("latin-1")] = value
        at += 4 + size
    return fields


def _ros1_records(stream: BinaryIO) -> Iterator[tuple[dict[str, bytes], bytes, bool]]:
    """(header, data, whole) of each record; the last may be cut (``whole`` false)."""
    while True:
        prefix = stream.read(4)
        if len(prefix) < 4:
            return
        (header_size,) = struct.unpack("<I", prefix)
        header = stream.read(header_size)
        size_field = stream.read(4)
        if len(header) < header_size or len(size_field) < 4:
            return
        header_fields = _ros1_fields(header)
        (data_size,) = struct.unpack("<I", size_field)
        data = stream.read(data_size)
        yield header_fields, data, len(data) == data_size
        if len(data) < data_size:
            return


def _ros1_decompress(data: bytes, compression: str) -> bytes:
    """A chunk's records, as far as its (possibly cut) compressed data reaches."""
    if compression == "none":
        return data
    if compression == "bz2":
        return bz2.BZ2Decompressor().decompress(data)
    if compression == "lz4":
        import lz4.frame

        return bytes(lz4.frame.LZ4FrameDecompressor().decompress(data))
    raise ValueError(f"unknown chunk compression {compression!r}")


def ros1_messages(path: Path, damage: Damage) -> Iterator[RawMessage]:
    """Messages of a ROS 1 bag in file order, without its index, until the data ends: a chunk
    that cannot be decompressed is skipped, a cut last chunk read as far as it reaches. The
    share kept is of the data section the bag header gives (``index_pos``), when it gives one."""
    size = path.stat().st_size
    damage.total_bytes = size
    connections: dict[int, tuple[str, str, str]] = {}  # conn -> topic, type, definition
    with path.open("rb") as stream:
        if stream.read(len(ROS1_MAGIC)) != ROS1_MAGIC:
            damage.problem += "; not a ROS 1 bag of version 2.0"
            damage.lost_bytes = size
            return
        reached = stream.tell()
        try:
            for header, data, whole in _ros1_records(stream):
                op = header.get("op", b"\0")[0]
                if op == 0x03 and "index_pos" in header:  # the bag header: where the data section ends
                    (index_pos,) = struct.unpack("<Q", header["index_pos"])
                    damage.total_bytes = index_pos or size
                elif op == _OP_CHUNK:
                    yield from _ros1_chunk(header, data, reached, connections, damage)
                elif whole:
                    yield from _ros1_record(header, data, connections, damage)
                reached = stream.tell()
        except (ValueError, KeyError, struct.error) as error:
            damage.problem += f"; stopped at byte {reached}: {type(error).__name__}: {error}"
    damage.lost_bytes += max(0, damage.total_bytes - reached)


def _ros1_chunk(
    header: dict[str, bytes],
    data: bytes,
    at: int,
    connections: dict[int, tuple[str, str, str]],
    damage: Damage,
) -> Iterator[RawMessage]:
    try:
        records = BytesIO(_ros1_decompress(data, header["compression"].decode()))
    except (ValueError, OSError, EOFError, RuntimeError) as error:
        damage.problem += f"; chunk at byte {at} skipped: {type(error).__name__}: {error}"
        damage.lost_bytes += len(data)
        return
    for inner, inner_data, inner_whole in _ros1_records(records):
        if inner_whole:
            yield from _ros1_record(inner, inner_data, connections, damage)


def _ros1_record(
    header: dict[str, bytes], data: bytes, connections: dict[int, tuple[str, str, str]], damage: Damage
) -> Iterator[RawMessage]:
    op = header.get("op", b"\0")[0]
    if op == _OP_CONNECTION:
        (conn,) = struct.unpack("<I", header["conn"])
        fields = _ros1_fields(data)
        connections[conn] = (
            header["topic"].decode(),
            fields["type"].decode(),
            fields.get("message_definition", b"").decode(),
        )
    elif op == _OP_MESSAGE:
        (conn,) = struct.unpack("<I", header["conn"])
        if conn not in connections:
            return  # its connection record was lost
        seconds, nanoseconds = struct.unpack("<II", header["time"])
        topic, msgtype, definition = connections[conn]
        log_time = seconds * 1_000_000_000 + nanoseconds
        damage.keep(log_time)
        yield RawMessage(topic, msgtype, definition, "ros1", log_time, data)


# MCAP -----------------------------------------------------------------------------------------


def _mcap_records(data: bytes) -> Iterator[tuple[int, bytes]]:
    """(opcode, body) of each whole record in ``data`` (a chunk's records, or the file's)."""
    at = 0
    while at + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, at)
        if at + 9 + length > len(data):
            return
        yield opcode, data[at + 9 : at + 9 + length]
        at += 9 + length


def _chunk_records(body: bytes, whole: bool) -> tuple[bytes, str]:
    """A chunk's records, decompressed as far as ``body`` reaches, and a CRC problem or ''."""
    _, _, uncompressed_size, crc = struct.unpack_from("<QQQI", body)
    (name_size,) = struct.unpack_from("<I", body, 28)
    compression = body[32 : 32 + name_size].decode()
    records = body[32 + name_size + 8 :]
    if compression == "zstd":
        import zstandard

        raw = zstandard.ZstdDecompressor().decompressobj().decompress(records)
    elif compression == "lz4":
        import lz4.frame

        raw = bytes(lz4.frame.LZ4FrameDecompressor().decompress(records))
    elif compression == "":
        raw = records
    else:
        raise ValueError(f"unknown chunk compression {compression!r}")
    if whole and len(raw) != uncompressed_size:
        return raw, f"chunk holds {len(raw)} bytes, its header says {uncompressed_size}"
    if whole and crc and zlib.crc32(raw) != crc:
        return raw, "chunk fails its CRC"
    return raw, ""


def mcap_messages(path: Path, damage: Damage) -> Iterator[RawMessage]:
    """Messages of an MCAP file in file order, without its summary: a chunk that fails its CRC
    is skipped (its bytes counted lost), a cut last chunk read as far as it reaches."""
    size = path.stat().st_size
    damage.total_bytes += size
    if size < len(MCAP_MAGIC):
        damage.problem += f"; {path.name}: shorter than the MCAP magic"
        damage.lost_bytes += size
        return
    with path.open("rb") as stream, mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as data:
        yield from _mcap_file(data, path, size, damage)


def _mcap_file(data: mmap.mmap, path: Path, size: int, damage: Damage) -> Iterator[RawMessage]:
    schemas: dict[int, tuple[str, str]] = {}
    channels: dict[int, tuple[str, str, int]] = {}
    if data[: len(MCAP_MAGIC)] != MCAP_MAGIC:
        damage.problem += f"; {path.name}: no MCAP magic"
        damage.lost_bytes += size
        return
    at = len(MCAP_MAGIC)
    while at + 9 <= size:
        opcode, length = struct.unpack_from("<BQ", data, at)
        body = data[at + 9 : at + 9 + length]
        whole = len(body) == length
        if opcode == _MCAP_FOOTER:
            at = size
            break
        if opcode == _MCAP_CHUNK:
            try:
                records, problem = _chunk_records(body, whole)
            except (ValueError, struct.error, OSError, RuntimeError) as error:
                records, problem = b"", f"chunk cannot be decompressed ({type(error).__name__}: {error})"
            if problem:
                damage.problem += f"; {path.name}: {problem} at byte {at}, skipped"
                damage.lost_bytes += len(body) + 9
            else:
                yield from _mcap_inner(records, schemas, channels, damage)
                at += 9 + len(body)  # a cut chunk is read as far as it reaches
                if not whole:
                    break
                continue
        elif whole:
            yield from _mcap_inner(data[at : at + 9 + length], schemas, channels, damage)
        if not whole:
            break
        at += 9 + length
    damage.lost_bytes += max(0, size - at)


def _mcap_inner(
    records: bytes,
    schemas: dict[int, tuple[str, str]],
    channels: dict[int, tuple[str, str, int]],
    damage: Damage,
) -> Iterator[RawMessage]:
    for opcode, body in _mcap_records(records):
        try:
            if opcode == _MCAP_SCHEMA:
                schema_id, name_size = struct.unpack_from("<HI", body)
                name = body[6 : 6 + name_size].decode()
                rest = 6 + name_size
                (encoding_size,) = struct.unpack_from("<I", body, rest)
                (data_size,) = struct.unpack_from("<I", body, rest + 4 + encoding_size)
                start = rest + 8 + encoding_size
                schemas[schema_id] = (name, body[start : start + data_size].decode())
            elif opcode == _MCAP_CHANNEL:
                channel_id, schema_id, topic_size = struct.unpack_from("<HHI", body)
                topic = body[8 : 8 + topic_size].decode()
                (encoding_size,) = struct.unpack_from("<I", body, 8 + topic_size)
                start = 12 + topic_size
                channels[channel_id] = (topic, body[start : start + encoding_size].decode(), schema_id)
            elif opcode == _MCAP_MESSAGE:
                channel_id, _, log_time, _ = struct.unpack_from("<HIQQ", body)
                if channel_id not in channels:
                    continue
                topic, encoding, schema_id = channels[channel_id]
                name, definition = schemas.get(schema_id, ("", ""))
                damage.keep(log_time)
                yield RawMessage(topic, name, definition, encoding, log_time, body[22:])
        except (struct.error, UnicodeDecodeError):
            continue  # a malformed record inside a whole chunk: skipped


# ROS 2 sqlite3 --------------------------------------------------------------------------------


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
