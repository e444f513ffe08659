"""Correspondences in a CSV file: `row,col,x_cm,y_cm`, one block centre a line.

The file `rhino-lab calibrate world --pairs` reads (and a wizard may write):
a header naming the four columns (any order), then one line per point. Blank
lines and lines starting with `#` are skipped. A malformed file says which line
and which column is wrong.

>>> pairs = parse_pairs_csv("row,col,x_cm,y_cm\\n240,320,30,0\\n# a comment\\n240,460,30,10\\n", "p.csv")
>>> pairs.pixels_rc, pairs.world_cm, pairs.labels
(((240.0, 320.0), (240.0, 460.0)), ((30.0, 0.0), (30.0, 10.0)), ('line 2', 'line 4'))
>>> parse_pairs_csv("row,col,x_cm,y_cm\\n240,320,3O,0\\n", "p.csv")
Traceback (most recent call last):
...
vision.calibration.errors.CalibrationError: p.csv: line 2, column x_cm: '3O' is not a number; expected a decimal number such as 45, -12.5 or 1.5e2
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from rhino.files import read_text_file
from rhino.numbers import clip, parse_decimal
from vision.calibration.errors import CalibrationError

COLUMNS = ("row", "col", "x_cm", "y_cm")
HEADER = ",".join(COLUMNS)
# A calibration is a few dozen points; a million lines is no pairs file.
MAX_POINTS = 100_000


@dataclass(frozen=True)
class Pairs:
    """Pixels (row, col) and their world points (x_cm, y_cm); `labels` say where each came from."""

    pixels_rc: tuple[tuple[float, float], ...]
    world_cm: tuple[tuple[float, float], ...]
    labels: tuple[str, ...]


def read_pairs_csv(path: str | Path) -> Pairs:
    """The pairs in a CSV file, or CalibrationError naming the file, line and column."""
    p = Path(path)
    text = read_text_file(p, "the pairs file", f"a CSV file with the header {HEADER}", CalibrationError)
    return parse_pairs_csv(text, p.name)


def parse_pairs_csv(text: str, file_name: str) -> Pairs:
    """The pairs in `text` (see the module's doc)."""
    pixels, world, labels = [], [], []
    order: list[int] | None = None
    for line_no, line in enumerate(text.split("\n"), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            fields = next(csv.reader([line]))
        except csv.Error as exc:
            raise CalibrationError(f"{file_name}: line {line_no}: not CSV ({exc})") from None
        fields = [f.strip() for f in fields]
        if order is None:
            order = _header(fields, file_name, line_no)
            continue
        if len(fields) != len(COLUMNS):
            raise CalibrationError(
                f"{file_name}: line {line_no}: {len(fields)} value{'s' if len(fields) != 1 else ''}, "
                f"expected {len(COLUMNS)} ({HEADER})"
            )
        values = []
        for name, index in zip(COLUMNS, order, strict=True):
            try:
                values.append(parse_decimal(fields[index], f"{file_name}: line {line_no}, column {name}"))
            except ValueError as exc:
                raise CalibrationError(str(exc)) from None
        pixels.append((values[0], values[1]))
        world.append((values[2], values[3]))
        labels.append(f"line {line_no}")
        if len(pixels) > MAX_POINTS:
            raise CalibrationError(f"{file_name}: more than {MAX_POINTS} points; a calibration needs a few dozen")
    if order is None:
        raise CalibrationError(f"{file_name}: empty; expected the header {HEADER} and one line per point")
    return Pairs(tuple(pixels), tuple(world), tuple(labels))


def _header(fields: list[str], file_name: str, line_no: int) -> list[int]:
    names = [f.lower() for f in fields]
    for name in names:
        if name not in COLUMNS:
            raise CalibrationError(
                f"{file_name}: line {line_no}: unknown column '{clip(name)}'; expected the header {HEADER}"
            )
    for name in COLUMNS:
        if name not in names:
            raise CalibrationError(
                f"{file_name}: line {line_no}: the column {name} is missing; expected the header {HEADER}"
            )
    if len(set(names)) != len(names):
        raise CalibrationError(f"{file_name}: line {line_no}: a column is named twice; expected the header {HEADER}")
    return [names.index(name) for name in COLUMNS]


def pairs_to_csv(pixels_rc: Sequence[Sequence[float]], world_cm: Sequence[Sequence[float]]) -> str:
    """The CSV text of the pairs, with the header: what `parse_pairs_csv` reads back.

    >>> print(pairs_to_csv([(240.5, 320.0)], [(30.0, -1.25)]), end="")
    row,col,x_cm,y_cm
    240.5,320.0,30.0,-1.25
    """
    lines = [HEADER]
    for (r, c), (x, y) in zip(pixels_rc, world_cm, strict=True):
        lines.append(",".join(repr(float(v) + 0.0) for v in (r, c, x, y)))
    return "\n".join(lines) + "\n"
