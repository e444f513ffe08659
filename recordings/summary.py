"""What a recording holds, as the reader reports it: its summary and its raw messages.

>>> s = RecordingSummary(0, 2_000_000_000, 3, {}, 1, {"zstd": 1}, True, True, 0, 0)
>>> s.duration_s, s.problem
(2.0, '')
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class TopicSummary:
    count: int
    schema_name: str
    message_encoding: str


@dataclass(frozen=True)
class RecordingSummary:
    """What `rhino-lab info` shows; `problem` is "" for a whole, finished file."""

    start_ns: int
    end_ns: int
    message_count: int
    topics: dict[str, TopicSummary]
    chunk_count: int
    compression: dict[str, int]
    indexed: bool
    finished: bool
    attachment_count: int
    metadata_count: int
    problem: str = ""
    library: str = ""

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) / 1e9 if self.message_count else 0.0


@dataclass(frozen=True)
class RawMessage:
    """One message as stored: topic, schema name, encoding, times (ns) and bytes."""

    topic: str
    schema_name: str
    message_encoding: str
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes = field(repr=False)
