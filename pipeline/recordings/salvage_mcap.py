"""The readable part of a damaged MCAP file, record by record without its summary: a chunk
that fails its CRC is skipped (its bytes counted lost), a cut last chunk decoded as far as it
reaches."""

from __future__ import annotations

import mmap
import struct
import zlib
from collections.abc import Iterator
from pathlib import Path

from pipeline.recordings.damage import Damage, RawMessage

MCAP_MAGIC = b"\x89MCAP0\r\n"
_MCAP_SCHEMA, _MCAP_CHANNEL, _MCAP_MESSAGE, _MCAP_CHUNK, _MCAP_FOOTER = 0x03, 0x04, 0x05, 0x06, 0x02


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
