"""Finding recordings on disk and streaming their messages, whatever the format.

Readers: rosbags' ``AnyReader`` for ROS 1 bags, ROS 2 bag folders and ROS 2 profile MCAP
files; the ``mcap`` package's non-seeking reader (with the ROS 1 and ROS 2 decoders) for MCAP
files AnyReader refuses. Both check MCAP chunk CRCs. Every failure is a ``RecordingError``
naming the file and the cause; with ``salvage``, a recording those readers refuse or break off
is read as far as ``salvage`` reaches instead, and ``Recording.damage`` says what was lost.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from pipeline.recordings.bag_folders import broken_storage, ros2_expectation, storage_files
from pipeline.recordings.damage import Damage, RawMessage
from pipeline.recordings.salvage import SalvageDecoder, ros1_messages
from pipeline.recordings.salvage_mcap import mcap_messages
from pipeline.recordings.salvage_sqlite3 import sqlite3_messages
from pipeline.recordings.topic_names import ros2_name


class RecordingError(RuntimeError):
    """A recording cannot be read; the message names the file and what is wrong."""

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{path}: {problem}")


@dataclass(frozen=True)
class Message:
    """One decoded message."""

    topic: str
    """Topic (channel) name."""
    msgtype: str
    """ROS 2 style type name, e.g. ``sensor_msgs/msg/Image``."""
    log_time_ns: int
    """When it was recorded (nanoseconds since the epoch)."""
    data: Any
    """The decoded message (attributes as in the ROS definition)."""


@dataclass
class Inventory:
    """What a recording holds: message count per topic, and what could not be decoded."""

    kind: str
    """``ros1``, ``ros2`` or ``mcap``."""
    topics: dict[str, tuple[str, int]] = field(default_factory=dict)
    """Topic -> (message type, message count)."""
    undecodable: dict[str, str] = field(default_factory=dict)
    """Topic -> why its messages cannot be decoded (non-ROS encodings)."""
    spans: dict[str, tuple[int, int]] = field(default_factory=dict)
    """Topic -> log times of its first and last message (nanoseconds)."""


def find_recordings(folder: str | Path) -> list[Path]:
    """Every recording under ``folder``: ``.bag`` files, ROS 2 bag folders, loose ``.mcap``/``.db3`` files."""
    folder = Path(folder)
    if not folder.exists():
        raise RecordingError(folder, "no such file or folder")
    if folder.is_file():
        return [folder]
    bags = {p.parent for p in folder.rglob("metadata.yaml")}
    loose = [
        p
        for p in folder.rglob("*")
        if p.suffix in (".bag", ".mcap", ".db3") and p.is_file() and not any(b in p.parents for b in bags)
    ]
    # Several ROS 2 storage files in a folder without metadata.yaml: one split bag to re-index.
    parents = Counter(
        (p.parent, match.group(1))
        for p in loose
        if (match := re.fullmatch(r"(.+)_\d+\.(?:mcap|db3)", p.name))
    )
    split = {parent for (parent, _), count in parents.items() if count > 1 and parent != folder}
    loose = [p for p in loose if p.parent not in split]
    return sorted([*bags, *split, *loose])


def kind_of(path: Path) -> str:
    """The format of a recording path."""
    if path.is_dir():
        return "ros2"
    if path.suffix == ".bag":
        return "ros1"
    if path.suffix == ".db3":
        return "ros2"
    if path.suffix == ".mcap":
        return "mcap"
    raise RecordingError(
        path, f"unknown recording format {path.suffix!r} (expected .bag, .mcap, .db3 or a bag folder)"
    )


class Recording:
    """A recording opened for streaming (nothing is loaded up front).

    One rosbags reader serves every pass over the recording (finding topics, then the
    messages): opening one parses each connection's message definition, which costs as much
    as reading a short recording. Use it as a context manager, or call ``close``.
    """

    def __init__(self, path: str | Path, salvage: bool = False) -> None:
        self.path = Path(path)
        self.salvage = salvage
        self.damage: Damage | None = None
        """What the last pass over the messages lost (None: nothing)."""
        self._refused: str | None = None  # why the normal reader refused it (salvage mode)
        if not self.path.exists():
            raise RecordingError(self.path, "no such file or folder")
        self.kind = kind_of(self.path)
        if self.path.is_file() and self.path.stat().st_size == 0:
            raise RecordingError(self.path, "empty file (0 bytes)")
        self._use_mcap = False
        self._reader: AnyReader | None = None
        self._paths = [self.path]
        if self.path.is_dir() and not (self.path / "metadata.yaml").is_file():
            self._paths = sorted(p for p in self.path.iterdir() if p.suffix in (".mcap", ".db3"))
            if not self._paths:
                raise RecordingError(self.path, "a folder with no metadata.yaml and no .mcap/.db3 files")
        if self.kind == "mcap":
            try:
                self._open()
            except RecordingError as error:  # AnyReader refuses non-ROS 2 profiles: fall back to mcap
                if "Profile is not ros2" in error.problem:
                    self._use_mcap = True
                elif self.salvage:
                    self._refused = error.problem
                else:
                    raise
        elif self.salvage:
            try:
                self._open()
            except RecordingError as error:
                self._refused = error.problem

    def _open(self) -> AnyReader:
        """The rosbags reader, opened on first use (a RecordingError if it cannot be)."""
        if self._reader is None:
            store = Stores.ROS1_NOETIC if self.kind == "ros1" else Stores.ROS2_HUMBLE
            try:
                reader = AnyReader(self._paths, default_typestore=get_typestore(store))
                reader.open()
            except Exception as error:  # rosbags raises many kinds for broken bags
                raise RecordingError(self.path, _reason(error) + broken_storage(self.path)) from error
            self._reader = reader
        return self._reader

    def close(self) -> None:
        """Close the reader (a later pass opens it again)."""
        if self._reader is not None:
            reader, self._reader = self._reader, None
            reader.close()

    def __enter__(self) -> Recording:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    def messages(self, topics: set[str] | None = None) -> Iterator[Message]:
        """Decoded messages of ``topics`` (all when None), in log-time order (file order when
        salvaged). With ``salvage``, a read that breaks off ends there and ``damage`` says so."""
        self.damage = None
        if self._refused is not None:
            yield from self._salvaged(topics, self._refused, set())
            return
        seen: set[tuple[str, int]] = set()
        try:
            for message in self._mcap_messages(topics) if self._use_mcap else self._indexed_messages(topics):
                seen.add((message.topic, message.log_time_ns))
                yield message
        except RecordingError as error:
            if not self.salvage:
                raise
            # On from the break with the salvage readers, past the messages already given.
            expected = self._reader.message_count if self._reader is not None else None
            yield from self._salvaged(topics, error.problem, seen, expected)

    def _indexed_messages(self, topics: set[str] | None) -> Iterator[Message]:
        reader = self._open()
        try:
            connections = [c for c in reader.connections if topics is None or c.topic in topics]
            for connection, timestamp, raw in reader.messages(connections=connections):
                data = reader.deserialize(raw, connection.msgtype)
                yield Message(connection.topic, ros2_name(connection.msgtype), timestamp, data)
        except Exception as error:  # rosbags raises many kinds for broken bags
            raise RecordingError(self.path, _reason(error)) from error

    def _salvaged(
        self, topics: set[str] | None, problem: str, seen: set[tuple[str, int]], expected: int | None = None
    ) -> Iterator[Message]:
        """Decoded messages as far as the salvage readers reach, in file order, but ``seen``."""
        damage = Damage(str(self.path), problem)
        damage.expected_messages, damage.expected_seconds = ros2_expectation(self.path)
        damage.expected_messages = damage.expected_messages or expected
        self.damage = damage
        decoder = SalvageDecoder()
        for raw in self._raw_salvaged(damage):
            if (topics is not None and raw.topic not in topics) or (raw.topic, raw.log_time_ns) in seen:
                continue
            data = decoder.decode(raw)
            if data is not None:
                yield Message(raw.topic, ros2_name(raw.msgtype), raw.log_time_ns, data)
        if damage.kept_messages == 0 and not seen:
            raise RecordingError(self.path, f"{damage.problem}; no message could be salvaged")

    def _raw_salvaged(self, damage: Damage) -> Iterator[RawMessage]:
        if self.kind == "ros1":
            yield from ros1_messages(self.path, damage)
            return
        files = [self.path] if self.path.is_file() else storage_files(self.path)
        for file in files:
            yield from (mcap_messages if file.suffix == ".mcap" else sqlite3_messages)(file, damage)

    def _mcap_messages(self, topics: set[str] | None) -> Iterator[Message]:
        from mcap.reader import NonSeekingReader
        from mcap_ros1.decoder import DecoderFactory as Ros1Decoders
        from mcap_ros2.decoder import DecoderFactory as Ros2Decoders

        factories = [Ros2Decoders(), Ros1Decoders()]
        decoders: dict[int, Any] = {}  # schema id -> decode function
        try:
            with self.path.open("rb") as stream:
                wanted = list(topics) if topics else None
                reader = NonSeekingReader(stream, validate_crcs=True)
                for schema, channel, message in reader.iter_messages(topics=wanted):
                    if channel.message_encoding not in ("cdr", "ros1") or schema is None:
                        continue  # non-ROS channels are listed by inventory(), not decoded
                    if schema.id not in decoders:
                        found = (f.decoder_for(channel.message_encoding, schema) for f in factories)
                        decoder = next((d for d in found if d is not None), None)
                        if decoder is None:
                            raise ValueError(f"no decoder for schema {schema.name!r} ({schema.encoding})")
                        decoders[schema.id] = decoder
                    yield Message(
                        channel.topic,
                        ros2_name(schema.name),
                        message.log_time,
                        decoders[schema.id](message.data),
                    )
        except Exception as error:  # truncated or corrupt MCAP
            raise RecordingError(self.path, _reason(error)) from error

    def topic_types(self) -> dict[str, str]:
        """Topic -> message type, from the recording's connection records (no pass over messages
        where the format indexes them; plain MCAP of another profile and salvage need one)."""
        if self._refused is not None:
            found: dict[str, str] = {}
            damage = Damage(str(self.path), self._refused)
            for raw in self._raw_salvaged(damage):
                found.setdefault(raw.topic, ros2_name(raw.msgtype))
            if not found:
                raise RecordingError(self.path, f"{damage.problem}; no message could be salvaged")
            return found
        if self._use_mcap:
            return {topic: kind for topic, (kind, _) in self.inventory().topics.items()}
        return {c.topic: ros2_name(c.msgtype) for c in self._open().connections}

    def inventory(self) -> Inventory:
        """Message counts per topic (reads the whole recording, decoding nothing); with
        ``salvage``, of what the salvage readers reach when the normal reader breaks off."""
        self.damage = None
        if self._refused is None:
            try:
                if self._use_mcap:
                    return self._mcap_inventory(Inventory(self.kind))
                return self._indexed_inventory()
            except RecordingError as error:
                if not self.salvage:
                    raise
                self._refused = error.problem
        return self._salvaged_inventory(Inventory(self.kind))

    def _indexed_inventory(self) -> Inventory:
        found = Inventory(self.kind)
        reader = self._open()
        try:
            counts: Counter[str] = Counter()
            types = {}
            for connection, timestamp, _ in reader.messages():
                counts[connection.topic] += 1
                types[connection.topic] = ros2_name(connection.msgtype)
                _extend(found.spans, connection.topic, int(timestamp))
            for connection in reader.connections:
                types.setdefault(connection.topic, ros2_name(connection.msgtype))
            found.topics = {topic: (types[topic], counts[topic]) for topic in sorted(types)}
        except Exception as error:  # rosbags raises many kinds for broken bags
            raise RecordingError(self.path, _reason(error)) from error
        return found

    def _mcap_inventory(self, found: Inventory) -> Inventory:
        from mcap.reader import NonSeekingReader

        counts: Counter[str] = Counter()
        types: dict[str, str] = {}
        try:
            with self.path.open("rb") as stream:
                for schema, channel, message in NonSeekingReader(stream, validate_crcs=True).iter_messages():
                    counts[channel.topic] += 1
                    _extend(found.spans, channel.topic, int(message.log_time))
                    types[channel.topic] = ros2_name(schema.name) if schema else ""
                    if channel.message_encoding not in ("cdr", "ros1"):
                        found.undecodable[channel.topic] = (
                            f"message encoding {channel.message_encoding!r} is not ROS"
                        )
        except Exception as error:  # truncated or corrupt MCAP
            raise RecordingError(self.path, _reason(error)) from error
        found.topics = {topic: (types[topic], counts[topic]) for topic in sorted(types)}
        return found

    def _salvaged_inventory(self, found: Inventory) -> Inventory:
        counts: Counter[str] = Counter()
        types: dict[str, str] = {}
        self.damage = Damage(str(self.path), self._refused or "")
        self.damage.expected_messages, self.damage.expected_seconds = ros2_expectation(self.path)
        for raw in self._raw_salvaged(self.damage):
            counts[raw.topic] += 1
            types[raw.topic] = ros2_name(raw.msgtype)
            _extend(found.spans, raw.topic, raw.log_time_ns)
            if raw.encoding not in ("cdr", "ros1"):
                found.undecodable[raw.topic] = f"message encoding {raw.encoding!r} is not ROS"
        found.topics = {topic: (types[topic], counts[topic]) for topic in sorted(types)}
        return found


def _extend(spans: dict[str, tuple[int, int]], topic: str, time_ns: int) -> None:
    start, end = spans.get(topic, (time_ns, time_ns))
    spans[topic] = (min(start, time_ns), max(end, time_ns))


def _reason(error: BaseException) -> str:
    text = " ".join(line.strip() for line in str(error).strip().splitlines() if line.strip())
    return f"{type(error).__name__}: {text[:240]}" if text else type(error).__name__
