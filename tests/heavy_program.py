"""The heaviest program file the app allows, for issue 25's e-stop tests and benchmark.

Just under the 4 MiB limit (`rhino.files.TEXT_FILE_MAX_BYTES`), in the step form
slowest to parse per byte: an inline table a move step, without spaces
(measured: 4.8 s for 97,539 moves, against 3.0 s for 190,645 `[[step]]` grips,
3.6 s for 299,586 inline grips and 0.7 of the time for spaced-out moves).
"""

from __future__ import annotations

from pathlib import Path

from rhino.files import TEXT_FILE_MAX_BYTES

_HEAD, _TAIL = 'name = "heaviest"\nstep = [\n', "]\n"
_STEP = '{kind="move",counts={B=1,C=2,D=3,E=4,F=5}},'  # no spaces: more steps to the byte, slower


def write_heaviest_program(path: Path, max_bytes: int = TEXT_FILE_MAX_BYTES) -> int:
    """Write it to `path` (`max_bytes`: a lighter one of the same form); returns its number of steps."""
    steps = (min(max_bytes, TEXT_FILE_MAX_BYTES) - len(_HEAD) - len(_TAIL)) // len(_STEP)
    path.write_text(_HEAD + _STEP * steps + _TAIL, encoding="utf-8")
    assert path.stat().st_size <= TEXT_FILE_MAX_BYTES
    return steps
