"""Writing files so that a crash or a bad input never leaves half a file."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _mode_for(target: Path) -> int:
    try:
        return target.stat().st_mode & 0o777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_text_atomically(path: str | Path, text: str) -> None:
    """Write to a temporary file beside `path`, fsync it, then rename it over `path`.

    Either the old file or the complete new one is there afterwards, never a part.

    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "demo.txt"
    >>> write_text_atomically(p, "hello\\n"); p.read_text()
    'hello\\n'
    """
    target = Path(path).resolve()
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp makes the file private; give it the mode a plain open() would,
        # or keep the mode of the file it replaces.
        os.chmod(tmp, _mode_for(target))
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_text_file(path: str | Path, what: str, expected: str, error: type[Exception]) -> str:
    """The text of a file, or `error` saying what could not be read and what was expected.

    >>> read_text_file("/no/such/file.toml", "the program", "a TOML program", ValueError)
    Traceback (most recent call last):
    ValueError: /no/such/file.toml: cannot read the program: No such file or directory
    """
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except OSError as exc:
        raise error(f"{p}: cannot read {what}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise error(f"{p.name}: not a text file (expected {expected})") from None


def save_text_file(path: str | Path, text: str, what: str, error: type[Exception]) -> None:
    """`write_text_atomically`, with a missing folder or a failed write raised as `error`."""
    p = Path(path)
    if not p.resolve().parent.is_dir():
        raise error(f"{p}: the folder {p.parent} does not exist")
    try:
        write_text_atomically(p, text)
    except OSError as exc:
        raise error(f"{p}: cannot write {what}: {exc.strerror or exc}") from None
