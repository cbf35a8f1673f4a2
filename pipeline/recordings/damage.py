"""What a damaged recording kept and lost, and the undecoded messages its salvage readers yield."""

from __future__ import annotations

from dataclasses import dataclass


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
