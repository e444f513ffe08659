"""Reading input files without hanging, and writing files so that a crash never leaves half a file.

Every input file the CLI and the app read (configs, DH files, programs, tower
bases, images, videos) is opened by `open_input_file`: regular files only
(a FIFO's open() would block forever, /dev/zero would never end), at most
`max_bytes`, with one message per kind of refusal. Every TOML text (robot
configs, tower bases, calibrations, programs) is parsed by `parse_toml`.
"""

from __future__ import annotations

import os
import re
import stat
import tempfile
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import BinaryIO

KIB = 1024
MIB = 1024 * KIB
GIB = 1024 * MIB
TEXT_FILE_MAX_BYTES = 4 * MIB
"""Configs, DH files, programs, tower bases: a few kB each; 4 MiB is tens of thousands of steps."""

TOML_MAX_DEPTH = 32
"""rhino-lab's TOML files nest three levels at most; tomllib recurses once per level
of `[[[...` and `{a={...`, and a few thousand levels end it in RecursionError."""

_NOT_A_FILE = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
)


def format_bytes(n_bytes: int) -> str:
    """A size for a message, in the largest binary unit that keeps it >= 1.

    >>> format_bytes(512), format_bytes(4 * MIB), format_bytes(1536 * KIB), format_bytes(3 * GIB)
    ('512 bytes', '4 MiB', '1.5 MiB', '3 GiB')
    """
    for unit, size in (("GiB", GIB), ("MiB", MIB), ("KiB", KIB)):
        if n_bytes >= size:
            return f"{n_bytes / size:.1f}".removesuffix(".0") + f" {unit}"
    return f"{n_bytes} bytes"


def non_file_kind(st_mode: int) -> str | None:
    """What a path that is not a regular file is ("a folder", ...); None for a regular file.

    >>> import os
    >>> non_file_kind(os.stat("/").st_mode), non_file_kind(os.stat(__file__).st_mode)
    ('a folder', None)
    """
    if stat.S_ISREG(st_mode):
        return None
    return next((name for test, name in _NOT_A_FILE if test(st_mode)), "a special file")


def _check_stat(
    p: Path, st: os.stat_result, what: str, expected: str, error: type[Exception], max_bytes: int
) -> None:
    kind = non_file_kind(st.st_mode)
    if kind is not None:
        raise error(f"{p}: {kind}, not a file (expected {expected})")
    if st.st_size > max_bytes:
        raise error(
            f"{p}: {format_bytes(st.st_size)} is too large for {what} "
            f"(limit {format_bytes(max_bytes)})"
        )


def check_input_file(
    path: str | Path, what: str, expected: str, error: type[Exception], max_bytes: int
) -> os.stat_result:
    """Refuse (as `error`) a missing file, anything but a regular file, or one over `max_bytes`.

    Looks with os.stat only, so it never blocks; `open_input_file` checks again after opening.

    >>> check_input_file("/dev/zero", "the image", "an image file", ValueError, MIB)
    Traceback (most recent call last):
    ValueError: /dev/zero: a character device, not a file (expected an image file)
    >>> check_input_file("/", "the program", "a TOML program", ValueError, MIB)
    Traceback (most recent call last):
    ValueError: /: a folder, not a file (expected a TOML program)
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError as exc:
        raise error(f"{p}: cannot read {what}: {exc.strerror or exc}") from None
    except ValueError:  # a NUL byte in the name
        raise error(f"{p!r}: not a valid file name") from None
    _check_stat(p, st, what, expected, error, max_bytes)
    return st


def open_input_file(
    path: str | Path, what: str, expected: str, error: type[Exception], max_bytes: int
) -> BinaryIO:
    """The file opened for reading (binary), after the checks of `check_input_file`.

    The file is opened non-blocking and checked again on the open descriptor, so
    a FIFO put in its place between the two looks cannot hang the open.

    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a.txt"; _ = p.write_bytes(b"abc")
    >>> with open_input_file(p, "the note", "a note", ValueError, 10) as f: f.read()
    b'abc'
    >>> open_input_file(p, "the note", "a note", ValueError, 2)
    Traceback (most recent call last):
    ValueError: ...a.txt: 3 bytes is too large for the note (limit 2 bytes)
    """
    p = Path(path)
    check_input_file(p, what, expected, error, max_bytes)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except OSError as exc:
        raise error(f"{p}: cannot read {what}: {exc.strerror or exc}") from None
    try:
        _check_stat(p, os.fstat(fd), what, expected, error, max_bytes)
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_input_bytes(
    path: str | Path, what: str, expected: str, error: type[Exception], max_bytes: int
) -> bytes:
    """The bytes of an input file (see `open_input_file`), never more than `max_bytes`.

    >>> read_input_bytes("/no/such/image.png", "the image", "an image file", ValueError, MIB)
    Traceback (most recent call last):
    ValueError: /no/such/image.png: cannot read the image: No such file or directory
    """
    p = Path(path)
    with open_input_file(p, what, expected, error, max_bytes) as f:
        try:
            data = f.read(max_bytes + 1)
        except OSError as exc:
            raise error(f"{p}: cannot read {what}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:  # it grew after the check
        raise error(f"{p}: too large for {what} (limit {format_bytes(max_bytes)})")
    return data


def read_text_file(
    path: str | Path,
    what: str,
    expected: str,
    error: type[Exception],
    max_bytes: int = TEXT_FILE_MAX_BYTES,
) -> str:
    """The text of a file (UTF-8, a leading byte-order mark dropped, newlines as "\\n"),
    or `error` saying what could not be read and what was expected.

    >>> read_text_file("/no/such/file.toml", "the program", "a TOML program", ValueError)
    Traceback (most recent call last):
    ValueError: /no/such/file.toml: cannot read the program: No such file or directory
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "bom.txt"; _ = p.write_bytes(b"\\xef\\xbb\\xbfDOF=5\\r\\n")
    >>> read_text_file(p, "the DH file", "a Robotica DH file", ValueError)
    'DOF=5\\n'
    """
    p = Path(path)
    data = read_input_bytes(p, what, expected, error, max_bytes)
    try:
        # A NUL is valid UTF-8 but never in a text file: a binary file that happens to decode.
        if b"\0" in data:
            raise UnicodeDecodeError("utf-8", data, 0, 1, "NUL byte")
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise error(f"{p.name}: not a text file (expected {expected})") from None
    # Editors on Windows start UTF-8 files with a byte-order mark and end lines with \r\n.
    return text.removeprefix("\ufeff").replace("\r\n", "\n").replace("\r", "\n")


def output_conflict(output: str | Path, source: str | Path | None = None) -> tuple[str, str] | None:
    """Why writing a new file at `output` would lose something, or None when it is free.

    The one check behind every "write a new file" option (`recover -o`, `vision --out`);
    each caller words the refusal. Returns (reason, detail), reason one of:
    "source" (`output` is `source` under any name: a symlink or hard link),
    "folder" (the folder is missing or no folder; detail says which),
    "unreadable" (stat failed; detail is the reason), "non-file" (detail: the kind),
    "broken-link" and "exists" (a regular file, or a dangling symlink, is there).

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()); f = d / "a.txt"; _ = f.write_text("x")
    >>> output_conflict(d / "new.txt"), output_conflict(f), output_conflict(f, f), output_conflict(d)[0]
    (None, ('exists', ''), ('source', ''), 'non-file')
    """
    out = Path(output)
    if source is not None:
        try:
            if os.path.samefile(out, source):
                return ("source", "")
        except OSError:
            pass
    parent = out.parent
    if not parent.is_dir():
        return ("folder", "no such folder" if not os.path.lexists(parent) else f"is {non_file_kind(os.stat(parent).st_mode)}")
    try:
        st = os.stat(out)
    except FileNotFoundError:
        return ("broken-link", "") if os.path.islink(out) else None
    except OSError as exc:
        return ("unreadable", str(exc.strerror or exc))
    kind = non_file_kind(st.st_mode)
    return ("non-file", kind) if kind is not None else ("exists", "")


def _mode_for(target: Path) -> int:
    try:
        return target.stat().st_mode & 0o777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_bytes_atomically(path: str | Path, data: bytes) -> None:
    """Write to a temporary file beside `path`, fsync it, then rename it over `path`.

    Either the old file or the complete new one is there afterwards, never a part.
    A symbolic link at `path` is replaced by the new file; the file it points to is
    never written (`--force` over a link to someone's file must not change that file).

    >>> import os, tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()); p = d / "demo.txt"
    >>> write_bytes_atomically(p, b"hello\\n"); p.read_text()
    'hello\\n'
    >>> os.symlink(p, d / "link.txt"); write_bytes_atomically(d / "link.txt", b"new\\n")
    >>> p.read_text(), (d / "link.txt").is_symlink(), (d / "link.txt").read_text()
    ('hello\\n', False, 'new\\n')
    """
    target = Path(os.path.abspath(path))  # not resolve(): the link itself is replaced, not its target
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp makes the file private; give it the mode a plain open() would,
        # or keep the mode of the file it replaces.
        os.chmod(tmp, _mode_for(target))
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomically(path: str | Path, text: str) -> None:
    """`write_bytes_atomically` of the text in UTF-8."""
    write_bytes_atomically(path, text.encode("utf-8"))


def save_text_file(path: str | Path, text: str, what: str, error: type[Exception]) -> None:
    """`write_text_atomically`, with a missing folder or a failed write raised as `error`;
    a text larger than `read_text_file` takes back is refused before anything is written.

    >>> save_text_file("/tmp/big.toml", "#" * (5 * MIB), "the program", ValueError)
    Traceback (most recent call last):
    ValueError: /tmp/big.toml: the program would be 5 MiB, more than the 4 MiB a file of it may be (it could not be read back); nothing was written
    """
    data = text.encode("utf-8")
    if len(data) > TEXT_FILE_MAX_BYTES:
        raise error(f"{path}: {what} would be {format_bytes(len(data))}, more than the "
                    f"{format_bytes(TEXT_FILE_MAX_BYTES)} a file of it may be (it could not be read back); "
                    "nothing was written")
    save_bytes_file(path, data, what, error)


def save_bytes_file(path: str | Path, data: bytes, what: str, error: type[Exception]) -> None:
    """`write_bytes_atomically`, with a missing folder or a failed write raised as `error`."""
    p = Path(path)
    if not Path(os.path.abspath(p)).parent.is_dir():
        raise error(f"{p}: the folder {p.parent} does not exist")
    try:
        write_bytes_atomically(p, data)
    except OSError as exc:
        raise error(f"{p}: cannot write {what}: {exc.strerror or exc}") from None


_TOML_TOKEN = re.compile(r'"""|\'\'\'|["\'#\[\]{}]')
# Where a string that starts at a token ends (just after its closing quotes).
_STRING_REST = {
    '"""': re.compile(r'(?:[^"\\]|\\.|"(?!""))*"""', re.S),
    "'''": re.compile(r".*?'''", re.S),
    '"': re.compile(r'(?:[^"\\\n]|\\.)*"'),
    "'": re.compile(r"[^'\n]*'"),
}


def toml_bracket_depth(text: str) -> int:
    """The deepest nesting of [ and { in a TOML text, outside strings and comments.

    A scan without recursion (a regular expression jumps to the next quote, #,
    bracket or brace), so that it answers for any depth. For text that is not
    TOML it may count otherwise than a parser would; `parse_toml` catches
    tomllib's RecursionError as well.

    >>> toml_bracket_depth('[[step]]\\nkind = "a[b"  # [[[\\ncounts = { B = [1, {c = 2}] }')
    3
    """
    depth = deepest = pos = 0
    while (token := _TOML_TOKEN.search(text, pos)) is not None:
        kind, pos = token.group(), token.end()
        if kind in _STRING_REST:
            rest = _STRING_REST[kind].match(text, pos)
            if rest is not None:
                pos = rest.end()
            else:  # not closed: the parser says so; a one-line string ends at the line's end
                newline = text.find("\n", pos)
                pos = len(text) if newline < 0 or len(kind) == 3 else newline
        elif kind == "#":
            newline = text.find("\n", pos)
            pos = len(text) if newline < 0 else newline
        elif kind in "[{":
            depth += 1
            deepest = max(deepest, depth)
        else:
            depth = max(depth - 1, 0)
    return deepest


def json5_depth(text: str) -> int:
    """How deep a JSON or JSON5 text's objects and arrays nest (brackets in strings and comments
    do not count): a scan without recursion, to check before a parser that recurses.

    >>> json5_depth('{a: [1, {b: "[[[["}], // [[\\n c: 2}')
    3
    """
    depth = deepest = 0
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        if ch in "\"'":
            i += 1
            while i < n and text[i] != ch:
                i += 2 if text[i] == "\\" else 1
        elif text.startswith("//", i):
            i = text.find("\n", i)
            i = n if i < 0 else i
        elif text.startswith("/*", i):
            i = text.find("*/", i + 2)
            i = n if i < 0 else i + 1
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
        i += 1
    return deepest


def value_depth(value: object) -> int:
    """How deeply tables and arrays nest in parsed TOML (dotted keys `a.b.c = 1` nest too).

    Counted without recursion: repr() or a walk of 5000 levels would end in RecursionError.

    >>> value_depth({"a": {"b": [1, {"c": 2}]}}), value_depth(3)
    (4, 0)
    """
    deepest = 0
    stack: list[tuple[object, int]] = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        children: Iterable[object]
        if isinstance(item, dict):
            children = item.values()
        elif isinstance(item, list):
            children = item
        else:
            continue
        deepest = max(deepest, depth)
        stack.extend((child, depth + 1) for child in children)
    return deepest


def toml_string(text: str) -> str:
    r"""`text` as a TOML basic string that `parse_toml` reads back as the same text: quotes,
    backslashes and every control character (DEL too) escaped, the rest kept as it is.

    >>> print(toml_string('say "hi"'), toml_string("esc\x1b é"))
    "say \"hi\"" "esc\u001b é"
    >>> parse_toml("name = " + toml_string("a\tb\x7f\\[/]"), "x", "a name", ValueError)["name"]
    'a\tb\x7f\\[/]'
    """
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch < " " or ch == "\x7f":
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def parse_toml(text: str, source: str, expected: str, error: type[Exception]) -> dict:
    """The one TOML parser: `text` as a table, or `error` naming `source`, what was wrong
    and what was `expected`. A leading byte-order mark is dropped.

    Nesting deeper than TOML_MAX_DEPTH is refused before tomllib sees it.

    >>> parse_toml("x = [1, 2]", "a.toml", "a robot config", ValueError)
    {'x': [1, 2]}
    >>> parse_toml("x = " + "[" * 5000 + "]" * 5000, "a.toml", "a robot config", ValueError)
    Traceback (most recent call last):
    ValueError: a.toml: nested 5000 levels deep, deeper than 32; expected a robot config
    >>> parse_toml("x = [", "a.toml", "a robot config", ValueError)
    Traceback (most recent call last):
    ValueError: a.toml: not valid TOML (Invalid value (at end of document)); expected a robot config
    """
    text = text.removeprefix("\ufeff")

    def too_deep(depth: int) -> Exception:
        return error(f"{source}: nested {depth} levels deep, deeper than {TOML_MAX_DEPTH}; expected {expected}")

    depth = toml_bracket_depth(text)
    if depth > TOML_MAX_DEPTH:
        raise too_deep(depth)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{source}: not valid TOML ({exc}); expected {expected}") from None
    except RecursionError:  # the scan above should make this unreachable
        raise too_deep(depth) from None
    depth = value_depth(data) - 1  # the document's own table is no level of nesting
    if depth > TOML_MAX_DEPTH:
        raise too_deep(depth)
    return data
