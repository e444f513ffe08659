"""Which paths a recording may be read from or written to: regular files only.

A FIFO, a device or a directory is refused before anything reads or writes
it: reading a FIFO blocks, `/dev/zero` never ends, and replacing `/dev/full`
by a file (as root) breaks the system. Opening is non-blocking, and the
kind is checked on the open file (fstat), so a path swapped in between
cannot slip past.

(The lead may merge this with the input-file helper of rhino/files.py.)

>>> file_kind(0o100644), file_kind(0o020666), file_kind(0o010600)
('regular file', 'character device', 'FIFO')
>>> import tempfile
>>> try:
...     open_recording_file(tempfile.gettempdir())
... except RecordingError as exc:
...     print(str(exc).split(": ", 1)[1])
is a directory, not a recording file
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
from pathlib import Path
from typing import BinaryIO

from recordings.errors import RecordingError

_KINDS = (
    (stat.S_ISREG, "regular file"),
    (stat.S_ISDIR, "directory"),
    (stat.S_ISFIFO, "FIFO"),
    (stat.S_ISCHR, "character device"),
    (stat.S_ISBLK, "block device"),
    (stat.S_ISSOCK, "socket"),
    (stat.S_ISLNK, "symbolic link"),
)


def file_kind(mode: int) -> str:
    """What `st_mode` says the path is, in words."""
    for test, name in _KINDS:
        if test(mode):
            return name
    return "special file"


def open_recording_file(path: str | Path) -> BinaryIO:
    """Open `path` for reading; RecordingError unless it is an existing regular file.

    Never blocks: a FIFO is opened with O_NONBLOCK and refused by its fstat.
    """
    p = Path(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(p, flags)
    except OSError as exc:
        if exc.errno == errno.ENOENT:
            raise RecordingError(f"{p}: no such file") from None
        with contextlib.suppress(OSError):
            kind = file_kind(os.stat(p).st_mode)
            if kind != "regular file":  # a socket cannot be opened at all
                raise RecordingError(f"{p}: is a {kind}, not a recording file") from None
        raise RecordingError(f"{p}: cannot open: {exc.strerror or exc}") from None
    try:
        kind = file_kind(os.fstat(fd).st_mode)
        if kind != "regular file":
            raise RecordingError(f"{p}: is a {kind}, not a recording file")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def check_output_path(output: Path, source: Path | None = None, *, force: bool = False) -> None:
    """Raise RecordingError unless a new file may be written at `output`.

    Refused: a directory, a device or any non-regular file (even with
    `force`), the source itself under any name (a symlink or hard link to
    it), and an existing file unless `force`. A dangling symlink counts as
    existing: writing there would replace the link.
    """
    if source is not None:
        with contextlib.suppress(OSError):
            if os.path.samefile(output, source):
                raise RecordingError(
                    f"{output}: is the file being recovered ({source}); write the recovered copy elsewhere"
                )
    parent = output.parent
    if not parent.is_dir():
        what = "no such folder" if not os.path.lexists(parent) else f"is a {file_kind(os.stat(parent).st_mode)}"
        raise RecordingError(f"{parent}: {what}; the recovered file cannot go to {output}")
    try:
        st = os.stat(output)
    except FileNotFoundError:
        if os.path.islink(output) and not force:
            raise RecordingError(
                f"{output}: exists already (a broken symbolic link); choose another name, or add --force"
            ) from None
        return
    except OSError as exc:
        raise RecordingError(f"{output}: cannot write there: {exc.strerror or exc}") from None
    kind = file_kind(st.st_mode)
    if kind != "regular file":
        raise RecordingError(f"{output}: is a {kind}, not a file; give the path of a new .mcap file")
    if not force:
        raise RecordingError(f"{output}: exists already; choose another name, or add --force to overwrite it")
