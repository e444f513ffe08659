"""Which paths a recording may be read from or written to: regular files only.

Reading goes through the project's one input-file opener
(`rhino.files.open_input_file`: a FIFO, a device or a directory is refused
before anything reads it, and again on the open descriptor). Writing a
recovered file is checked here: replacing `/dev/full` by a file (as root)
would break the system, and writing over the source would lose it.

>>> import tempfile
>>> try:
...     open_recording_file(tempfile.gettempdir())
... except RecordingError as exc:
...     print(str(exc).split(": ", 1)[1])
a folder, not a file (expected an MCAP recording)
"""

from __future__ import annotations

from pathlib import Path
from typing import BinaryIO

from recordings.errors import RecordingError
from rhino.files import GIB, open_input_file, output_conflict

# Larger than any session (about 1.2 GB an hour) a lab records.
RECORDING_MAX_BYTES = 1024 * GIB


def open_recording_file(path: str | Path) -> BinaryIO:
    """Open `path` for reading; RecordingError unless it is an existing regular file. Never blocks."""
    return open_input_file(path, "the recording", "an MCAP recording", RecordingError, RECORDING_MAX_BYTES)


def check_output_path(output: Path, source: Path | None = None, *, force: bool = False) -> None:
    """Raise RecordingError unless a new file may be written at `output`.

    Refused: a directory, a device or any non-regular file (even with
    `force`), the source itself under any name (a symlink or hard link to
    it), and an existing file unless `force`. A dangling symlink counts as
    existing: writing there would replace the link.
    """
    conflict = output_conflict(output, source)
    if conflict is None:
        return
    reason, detail = conflict
    if reason == "source":
        raise RecordingError(f"{output}: is the file being recovered ({source}); write the recovered copy elsewhere")
    if reason == "folder":
        raise RecordingError(f"{output.parent}: {detail}; the recovered file cannot go to {output}")
    if reason == "unreadable":
        raise RecordingError(f"{output}: cannot write there: {detail}")
    if reason == "non-file":
        raise RecordingError(f"{output}: is {detail}, not a file; give the path of a new .mcap file")
    if force:
        return
    if reason == "broken-link":
        raise RecordingError(f"{output}: exists already (a broken symbolic link); choose another name, or add --force")
    raise RecordingError(f"{output}: exists already; choose another name, or add --force to overwrite it")
