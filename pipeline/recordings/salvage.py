"""The readable part of a damaged recording, as ``rosbag reindex`` and ``mcap recover`` find it;
the ROS 1 reader here, the MCAP and sqlite3 ones in ``salvage_mcap`` and ``salvage_sqlite3``.

Each reader walks its format's records in file order, needing no index, footer or summary,
and stops where the data ends or breaks: ROS 1 bags record by record (chunks decompressed
as far as they reach), MCAP files record by record (a chunk failing its CRC skipped, a cut
chunk decoded as far as it reaches), ROS 2 sqlite3 databases row by row (a cut file read
from a copy padded to the page count its header gives). What was kept and lost goes to a
``Damage``.
"""

from __future__ import annotations

import bz2
import struct
from collections.abc import Iterator
from io import BytesIO
from pathlib import Path
from typing import Any, BinaryIO

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from pipeline.recordings.damage import Damage, RawMessage
from pipeline.recordings.topic_names import ros2_name

ROS1_MAGIC = b"#ROSBAG V2.0\n"
_OP_MESSAGE, _OP_CHUNK, _OP_CONNECTION = 0x02, 0x05, 0x07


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


class SalvageDecoder:
    """Salvaged messages decoded with rosbags, their types registered from the definitions the
    recording carries where the bundled ROS 1 Noetic / ROS 2 Humble stores lack them."""

    def __init__(self) -> None:
        self.stores = {"ros1": get_typestore(Stores.ROS1_NOETIC), "cdr": get_typestore(Stores.ROS2_HUMBLE)}

    def decode(self, raw: RawMessage) -> Any | None:
        """The message, or None when its encoding or type cannot be decoded."""
        store = self.stores.get(raw.encoding)
        if store is None:
            return None
        name = ros2_name(raw.msgtype)
        if name not in store.types:
            if not raw.definition:
                return None
            try:
                store.register(get_types_from_msg(raw.definition, name))
            except Exception:  # a definition rosbags cannot parse: its messages are skipped
                return None
        try:
            if raw.encoding == "ros1":
                return store.deserialize_ros1(raw.data, name)
            return store.deserialize_cdr(raw.data, name)
        except Exception:  # a cut or garbled payload
            return None
