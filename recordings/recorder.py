"""The session recorder: one thread drains a queue of bus envelopes into an MCAP file.

The mcap `Writer` is not thread-safe, so publishers only enqueue (cheap, in
their own thread) and the recorder thread encodes and writes. The file is
`NAME.mcap.part` while it grows; about every second the open chunk is
closed, written and fsync'ed, so a crash loses at most that second; `stop()`
writes the summary and renames the file to `NAME.mcap`.

A write that fails (a full disk) ends the recording at once, not the session:
the file is cut back to its last whole record, `on_error` is told (the app
shows it), later messages are dropped, and `stop()` seals what was written
in place (a DataEnd and a Footer: 50 bytes, where a copy would need the
file's size again) and renames it to `NAME.mcap`, a finished file without
an index; if even that cannot be written, the `.part` stays, readable, and
a RecordingError says so.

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
import errno
import logging
import os
import queue
import struct
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from mcap.opcode import Opcode
from mcap.writer import CompressionType, Writer

from recordings.codec import DEFAULT_IMAGES, ImageOptions, encode
from recordings.errors import RecordingError, RecordingNameTaken
from recordings.scan import MAGIC
from recordings.schemas import SCHEMAS, schema_bytes
from rhino.topics.bus import TOPICS, Bus, Envelope, Subscription

if TYPE_CHECKING:
    from _typeshed import HasFileno

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows has no flock; recovery then goes by age
    fcntl = None  # type: ignore[assignment]  # mypy types the name as the module; None here means lock_file locks nothing

_log = logging.getLogger(__name__)
PART_SUFFIX = ".part"
_STOP = object()
_DEFAULT_SCHEMAS = {t.name: t.schema_name for t in TOPICS}
# Exclusive, and binary (Windows would otherwise turn each \n into \r\n).
_CREATE_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0) | getattr(os, "O_CLOEXEC", 0)
# The end of a file whose summary could not be written: DataEnd (no CRC), a Footer
# pointing to no summary, the closing magic. A reader scans such a file (it is finished).
SEAL = struct.pack("<BQI", Opcode.DATA_END, 4, 0) + struct.pack("<BQQQI", Opcode.FOOTER, 20, 0, 0, 0) + MAGIC
_os_write = os.write  # the one call that puts bytes on the disk (tests make it a full disk)


def write_failure(exc: OSError) -> str:
    """What a failed write means, for the header and the log.

    >>> write_failure(OSError(errno.ENOSPC, "No space left on device"))
    'disk full (No space left on device)'
    >>> write_failure(OSError(errno.EIO, "Input/output error"))
    'write failed (Input/output error)'
    """
    what = "disk full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else "write failed"
    return f"{what} ({exc.strerror or exc})"


class _DiskFile:
    """The `.part` file, unbuffered: every `write` is on the disk (or raised) when it returns.

    No buffer holds bytes a failed write left behind, so after a failure the file is
    cut back to `good_bytes` (the end of the last whole write) and stays readable.
    """

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.offset = 0

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            n = _os_write(self.fd, view)  # a short write (the disk filling) loops, then raises
            self.offset += n
            view = view[n:]
        return len(data)

    def tell(self) -> int:
        return self.offset

    def flush(self) -> None:
        """Nothing is buffered."""

    def fileno(self) -> int:
        return self.fd

    def cut_back(self, good_bytes: int) -> None:
        """Drop what a failed write left after `good_bytes` (the file ends on a whole record)."""
        os.ftruncate(self.fd, good_bytes)
        os.lseek(self.fd, good_bytes, os.SEEK_SET)
        self.offset = good_bytes
        os.fsync(self.fd)

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


@dataclass(frozen=True)
class Attachment:
    name: str
    media_type: str
    data: bytes


def part_path(final: Path) -> Path:
    """`NAME.mcap` -> `NAME.mcap.part`, the name while the file is being written."""
    return final.with_name(final.name + PART_SUFFIX)


def lock_file(f: HasFileno) -> bool:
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
    `on_error(text)` is called once, in the recorder's thread, when a write fails
    (`error` then says why, and the messages after it are counted in `lost`).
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
        on_error: Callable[[str], None] | None = None,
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
        self._file: _DiskFile | None = None
        self._writer: Writer | None = None
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self.written = 0
        self.dropped = 0
        self.failed_encodes = 0
        self.flushes = 0
        self.error: str = ""
        self.on_error = on_error
        self.lost = 0  # messages dropped after a failed write
        self._good_bytes = 0  # the file up to here is whole records
        self._good_written = 0  # messages in that part of the file

    # -------------------------------------------------------------- control
    def start(self, bus: Bus | None = None) -> None:
        """Create the `.part` file, write header, metadata and attachments, start the thread.

        With a bus, subscribe to all of it; without, feed `put()` yourself.
        """
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if self.path.exists():
                raise RecordingNameTaken(f"{self.path}: a recording of that name exists already")
            fd = os.open(self.part_path, _CREATE_FLAGS, 0o666)
        except FileExistsError:
            raise RecordingNameTaken(f"{self.part_path}: cannot create: a recording of that name "
                                     "is being written already") from None
        except OSError as exc:
            raise RecordingError(f"{self.part_path}: cannot create: {exc.strerror or exc}") from None
        if os.path.lexists(self.path):
            # Another session finished this name between the check above and the create (its
            # .part renamed away): ours would replace its file at stop. Take the next name.
            os.close(fd)
            self.part_path.unlink(missing_ok=True)
            raise RecordingNameTaken(f"{self.path}: a recording of that name was finished meanwhile")
        self._file = _DiskFile(fd)
        lock_file(self._file)
        try:
            # mcap types its output as IO; it uses write, tell and close, which _DiskFile has (an io
            # class would be wrapped in a buffer, the very thing _DiskFile is not).
            self._writer = Writer(self._file, compression=CompressionType.ZSTD)  # type: ignore[arg-type]  # _DiskFile has what mcap uses (above)
            self._writer.start(profile="", library=self.library)
            now_ns = time.time_ns()
            if self.metadata:
                self._writer.add_metadata("session", self.metadata)
            for a in self.attachments:
                self._writer.add_attachment(now_ns, now_ns, a.name, a.media_type, a.data)
            self._sync()
        except OSError as exc:  # a full disk before the first message: nothing worth keeping
            self._file.close()
            self._file = None
            self.part_path.unlink(missing_ok=True)
            raise RecordingError(f"{self.part_path}: cannot start the recording: {write_failure(exc)}") from None
        self._bus = bus
        self._thread = threading.Thread(target=self._run, name="recorder", daemon=True)
        self._thread.start()
        if bus is not None:
            self._sub = bus.subscribe_all(self.put)

    def put(self, env: Envelope) -> None:
        """Queue one envelope (called in the publisher's thread; never blocks)."""
        if self.error:
            self.lost += 1
            return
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

        After a failed write (`error` says why) what was written before it is
        sealed and renamed to `path` all the same (finished, without an index);
        if even the seal cannot be written, the `.part` stays (readable,
        unfinished) and a RecordingError says so.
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
        file = self._file
        try:
            if not self.error:
                assert self._writer is not None
                self._writer.finish()
                self._sync()
        except OSError as exc:
            self._fail(exc)
        self._file = None
        try:
            if self.error:
                self._seal(file)
            # Renamed while still locked: no other session's recovery takes it meanwhile.
            _rename_no_clobber(self.part_path, self.path)
        finally:
            file.close()
        fsync_dir(self.path.parent)
        return self.path

    def _seal(self, file: _DiskFile) -> None:
        """After a failed write: end the file, cut back to whole records, with `SEAL`."""
        try:
            file.write(SEAL)
            os.fsync(file.fileno())
        except OSError as exc:
            with contextlib.suppress(OSError):
                file.cut_back(self._good_bytes)  # readable as it was: whole records, no footer
            raise RecordingError(
                f"{self.part_path}: the recording stopped early: {self.error}; it holds the "
                f"{self._good_written} messages written before (readable, not finished: it cannot be "
                f"sealed either: {write_failure(exc)}); run `rhino-lab recover {self.part_path}` "
                "once the disk has room") from None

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
                else:
                    self.lost += 1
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
            self.lost += 1
            self._fail(exc)

    def _flush(self) -> None:
        assert self._writer is not None
        try:
            self._writer.flush()
            self._sync()
            self.flushes += 1
        except OSError as exc:
            self._fail(exc)

    def _sync(self) -> None:
        assert self._file is not None
        os.fsync(self._file.fileno())
        self._good_bytes, self._good_written = self._file.tell(), self.written

    def _fail(self, exc: OSError) -> None:
        """A write failed: cut the file back to whole records, stop writing, say so once."""
        self.error = write_failure(exc)
        _log.error("%s: the recording stopped: %s", self.part_path, self.error)
        if self._file is not None:
            with contextlib.suppress(OSError):
                self._file.cut_back(self._good_bytes)
        self.lost += max(0, self.written - self._good_written)  # those were in the chunk that failed
        self.written = self._good_written
        if self.on_error is not None:
            try:
                self.on_error(self.error)
            except Exception:  # noqa: BLE001 - whoever listens, the recorder must go on to stop()
                _log.exception("the recorder's on_error failed")


def _pixel_bytes(env: Envelope) -> int:
    """The memory a queued camera frame holds (0 for every other message)."""
    image = getattr(env.message, "image_bgr", None)
    return int(image.nbytes) if image is not None else 0


def _rename_no_clobber(part: Path, final: Path) -> None:
    """`part` -> `final`, never over a file that is there (a hard link, then the part removed)."""
    try:
        os.link(part, final)
    except FileExistsError:
        raise RecordingError(f"{part}: {final.name} exists already (written by another session meanwhile); "
                             f"this session stays in {part.name}: `rhino-lab recover {part}` makes it whole") from None
    except OSError:  # a file system without hard links
        try:
            os.replace(part, final)
        except OSError as exc:
            raise RecordingError(f"{part}: cannot rename to {final.name}: {exc.strerror or exc}") from None
        return
    with contextlib.suppress(OSError):
        part.unlink()


def fsync_dir(folder: Path) -> None:
    """Make a rename durable (a no-op where directories cannot be opened)."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
