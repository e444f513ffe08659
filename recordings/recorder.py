"""The session recorder: one thread drains a queue of bus envelopes into an MCAP file.

The mcap `Writer` is not thread-safe, so publishers only enqueue (cheap, in
their own thread) and the recorder thread encodes and writes. The file is
`NAME.mcap.part` while it grows; about every second the open chunk is
closed, written and fsync'ed, so a crash loses at most that second; `stop()`
writes the summary and renames the file to `NAME.mcap`.

>>> import tempfile, pathlib
>>> from rhino.topics.bus import Bus, LOG
>>> from rhino.topics.messages import LogLine
>>> bus = Bus()
>>> rec = Recorder(pathlib.Path(tempfile.mkdtemp()) / "demo.mcap", metadata={"robot": "demo"})
>>> rec.start(bus)
>>> _ = bus.publish(LOG, LogLine("hello"))
>>> rec.stop().name
'demo.mcap'
"""

from __future__ import annotations

import contextlib
import logging
import os
import queue
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from mcap.writer import CompressionType, Writer

from recordings.codec import DEFAULT_IMAGES, ImageOptions, encode
from recordings.errors import RecordingError, RecordingNameTaken
from recordings.schemas import SCHEMAS, schema_bytes
from rhino.topics.bus import TOPICS, Bus, Envelope, Subscription

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows has no flock; recovery then goes by age
    fcntl = None  # type: ignore[assignment]

_log = logging.getLogger(__name__)
PART_SUFFIX = ".part"
_STOP = object()
_DEFAULT_SCHEMAS = {t.name: t.schema_name for t in TOPICS}


@dataclass(frozen=True)
class Attachment:
    name: str
    media_type: str
    data: bytes


def part_path(final: Path) -> Path:
    """`NAME.mcap` -> `NAME.mcap.part`, the name while the file is being written."""
    return final.with_name(final.name + PART_SUFFIX)


def lock_file(f: IO[bytes]) -> bool:
    """Take an exclusive, non-blocking lock on an open file; False if another process has it."""
    if fcntl is None:  # pragma: no cover
        return True
    try:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    return True


def is_being_recorded(path: str | Path) -> bool:
    """True if a running recorder holds `path` (its exclusive lock); False where locks are not available."""
    if fcntl is None:  # pragma: no cover
        return False
    from recordings.paths import open_recording_file

    try:
        with open_recording_file(path) as f:  # never blocks, even on a FIFO
            fcntl.flock(f.fileno(), fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except (OSError, RecordingError):
        return False
    return False


class Recorder:
    """Records every message published on a bus into `path` (via `path.mcap.part`).

    `flush_interval_s` is the most a crash can lose; `queue_limit` (messages)
    and `queue_bytes_limit` (camera pixels waiting) bound the memory a stalled
    disk can take: messages beyond them are dropped and counted in `dropped`. `clock_s` paces the flushes (tests pass a fake one).
    """

    def __init__(
        self,
        path: Path,
        *,
        metadata: dict[str, str] | None = None,
        attachments: Sequence[Attachment] = (),
        images: ImageOptions = DEFAULT_IMAGES,
        flush_interval_s: float = 1.0,
        queue_limit: int = 20_000,
        queue_bytes_limit: int = 256 * 2**20,
        clock_s: Callable[[], float] = time.monotonic,
        library: str = "rhino-lab",
    ) -> None:
        self.path = Path(path)
        self.part_path = part_path(self.path)
        self.metadata = dict(metadata or {})
        self.attachments = tuple(attachments)
        self.images = images
        self.flush_interval_s = flush_interval_s
        self.clock_s = clock_s
        self.library = library
        self._queue: queue.Queue = queue.Queue(maxsize=queue_limit)
        self.queue_bytes_limit = queue_bytes_limit
        self._queued_bytes = 0
        self._bytes_lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._sub: Subscription | None = None
        self._bus: Bus | None = None
        self._file: IO[bytes] | None = None
        self._writer: Writer | None = None
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self.written = 0
        self.dropped = 0
        self.failed_encodes = 0
        self.flushes = 0
        self.error: str = ""

    # -------------------------------------------------------------- control
    def start(self, bus: Bus | None = None) -> None:
        """Create the `.part` file, write header, metadata and attachments, start the thread.

        With a bus, subscribe to all of it; without, feed `put()` yourself.
        """
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if self.path.exists():
                raise RecordingNameTaken(f"{self.path}: a recording of that name exists already")
            self._file = open(self.part_path, "xb")  # noqa: SIM115 - closed in stop()
        except FileExistsError:
            raise RecordingNameTaken(f"{self.part_path}: cannot create: a recording of that name "
                                     "is being written already") from None
        except OSError as exc:
            raise RecordingError(f"{self.part_path}: cannot create: {exc.strerror or exc}") from None
        lock_file(self._file)
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library=self.library)
        now_ns = time.time_ns()
        if self.metadata:
            self._writer.add_metadata("session", self.metadata)
        for a in self.attachments:
            self._writer.add_attachment(now_ns, now_ns, a.name, a.media_type, a.data)
        self._sync()
        self._bus = bus
        self._thread = threading.Thread(target=self._run, name="recorder", daemon=True)
        self._thread.start()
        if bus is not None:
            self._sub = bus.subscribe_all(self.put)

    def put(self, env: Envelope) -> None:
        """Queue one envelope (called in the publisher's thread; never blocks)."""
        size = _pixel_bytes(env)
        with self._bytes_lock:
            if size and self._queued_bytes + size > self.queue_bytes_limit:
                self.dropped += 1
                return
            self._queued_bytes += size
        try:
            self._queue.put_nowait(env)
        except queue.Full:
            with self._bytes_lock:
                self._queued_bytes -= size
                self.dropped += 1

    def stop(self) -> Path:
        """Write everything queued, finish the file, rename it to `path`; returns `path`.

        If writing failed on the way, the `.part` file stays for recovery and
        a RecordingError says why.
        """
        if self._sub is not None:
            self._sub.close()
            self._sub = None
        if self._thread is not None:
            self._queue.put(_STOP)
            self._thread.join()
            self._thread = None
        if self._file is None:
            raise RecordingError(f"{self.path}: the recorder was not started")
        try:
            if not self.error:
                assert self._writer is not None
                self._writer.finish()
                self._sync()
        except OSError as exc:
            self.error = f"cannot finish: {exc.strerror or exc}"
        finally:
            self._file.close()
            self._file = None
        if self.error:
            raise RecordingError(f"{self.part_path}: {self.error}; run `rhino-lab recover` on it")
        try:
            os.replace(self.part_path, self.path)
        except OSError as exc:
            raise RecordingError(f"{self.part_path}: cannot rename to {self.path.name}: {exc.strerror or exc}") from None
        fsync_dir(self.path.parent)
        return self.path

    # ------------------------------------------------------------- thread
    def _run(self) -> None:
        try:
            self._loop()
        except Exception as exc:  # the writer's state is unknown now: keep the .part for recovery
            self.error = f"the recorder stopped: {exc!r}"
            _log.exception("recorder thread failed")

    def _loop(self) -> None:
        next_flush = self.clock_s() + self.flush_interval_s
        dirty = False
        while True:
            timeout = max(0.0, next_flush - self.clock_s())
            try:
                item = self._queue.get(timeout=timeout)
            except queue.Empty:
                item = None
            if item is _STOP:
                return
            if item is not None:
                if not self.error:
                    self._write(item)
                    dirty = True
                size = _pixel_bytes(item)
                if size:
                    with self._bytes_lock:
                        self._queued_bytes -= size
            if self.clock_s() >= next_flush:
                if dirty and not self.error:
                    self._flush()
                    dirty = False
                next_flush = self.clock_s() + self.flush_interval_s

    def _channel(self, topic: str) -> int:
        cid = self._channels.get(topic)
        if cid is None:
            assert self._writer is not None
            schema_name = self._schema_name(topic)
            sid = self._schemas.get(schema_name)
            if sid is None:
                if schema_name in SCHEMAS:
                    sid = self._writer.register_schema(schema_name, "jsonschema", schema_bytes(schema_name))
                else:
                    sid = self._writer.register_schema(schema_name, "jsonschema", b"{}")
                self._schemas[schema_name] = sid
            cid = self._writer.register_channel(topic, "json", sid)
            self._channels[topic] = cid
        return cid

    def _schema_name(self, topic: str) -> str:
        if self._bus is not None:
            return self._bus.topic(topic).schema_name
        return _DEFAULT_SCHEMAS[topic]

    def _write(self, env: Envelope) -> None:
        assert self._writer is not None
        try:
            data = encode(self._schema_name(env.topic), env.message, env.log_time_ns, self.images)
        except Exception:  # one bad message must not end the recording
            self.failed_encodes += 1
            _log.exception("cannot encode a message on %s", env.topic)
            return
        try:
            self._writer.add_message(self._channel(env.topic), env.log_time_ns, data, env.log_time_ns)
            self.written += 1
        except OSError as exc:
            self.error = f"write failed: {exc.strerror or exc}"

    def _flush(self) -> None:
        assert self._writer is not None
        try:
            self._writer.flush()
            self._sync()
            self.flushes += 1
        except OSError as exc:
            self.error = f"write failed: {exc.strerror or exc}"

    def _sync(self) -> None:
        assert self._file is not None
        self._file.flush()
        os.fsync(self._file.fileno())


def _pixel_bytes(env: Envelope) -> int:
    """The memory a queued camera frame holds (0 for every other message)."""
    image = getattr(env.message, "image_bgr", None)
    return int(image.nbytes) if image is not None else 0


def fsync_dir(folder: Path) -> None:
    """Make a rename durable (a no-op where directories cannot be opened)."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
