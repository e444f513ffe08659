"""Typed values out of parsed TOML, naming the file and the key on error.

Every robot-config section reads through one `TomlReader`, so every bad value
gets the same kind of message: file, key, what was expected and what was found.

>>> TomlReader("robot.toml").number({"a_cm": "x"}, "a_cm", "dh[0].a_cm")
Traceback (most recent call last):
rhino.errors.ConfigError: robot.toml: dh[0].a_cm: expected a number, got "x"
"""

from __future__ import annotations

import math
from typing import Any

from rhino.errors import ConfigError
from rhino.numbers import Range, clip, short


class TomlReader:
    """Pulls typed values out of parsed TOML, naming file and key on error."""

    def __init__(self, file_name: str) -> None:
        self.file_name = file_name

    def fail(self, key: str, expected: str, got: Any) -> ConfigError:
        if isinstance(got, str):
            shown = f'"{clip(got)}"'
        else:
            shown = short(got) if isinstance(got, int | float) else clip(repr(got))
        if got is MISSING:
            shown = "nothing (the key is missing)"
        return ConfigError(f"{self.file_name}: {key}: expected {expected}, got {shown}")

    def get(self, table: dict, key: str | int, path: str) -> Any:
        """`table[key]`; a list is read as a table of its indices (`dict(enumerate(items))`)."""
        if not isinstance(table, dict):
            raise self.fail(path.rsplit(".", 1)[0], "a table", table)
        if key not in table:
            raise self.fail(path, EXPECTED.get(key, "a value") if isinstance(key, str) else "a value", MISSING)
        return table[key]

    def only(self, table: Any, path: str, allowed: tuple[str, ...]) -> None:
        """Refuse keys the reader does not know: a typo would silently mean a default."""
        if not isinstance(table, dict):
            raise self.fail(path, "a table", table)
        unknown = [k for k in table if k not in allowed]
        if unknown:
            raise ConfigError(
                f"{self.file_name}: {path}.{unknown[0]}: unknown key; expected one of {', '.join(allowed)}"
            )

    def number(self, table: dict, key: str | int, path: str, bounds: Range | None = None) -> float:
        """A finite number (TOML allows nan and inf), within `bounds` if given."""
        value = self.get(table, key, path)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(path, bounds.describe() if bounds else "a number", value)
        if not math.isfinite(value) or (bounds is not None and not bounds.contains(value)):
            raise self.fail(path, bounds.describe() if bounds else "a finite number", value)
        return float(value)

    def integer(self, table: dict, key: str, path: str, bounds: Range | None = None) -> int:
        value = self.get(table, key, path)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(path, "a whole number", value)
        if bounds is not None and not bounds.contains(value):
            unit = f" {bounds.unit}" if bounds.unit else ""
            raise self.fail(path, f"a whole number from {short(bounds.low)} to {short(bounds.high)}{unit}", value)
        return value

    def text(self, table: dict, key: str, path: str) -> str:
        value = self.get(table, key, path)
        if not isinstance(value, str):
            raise self.fail(path, "a string", value)
        return value

    def numbers(self, table: dict, key: str | int, path: str, length: int, bounds: Range) -> tuple[float, ...]:
        value = self.get(table, key, path)
        expected = f"a list of {length} numbers"
        if not isinstance(value, list) or len(value) != length:
            raise self.fail(path, expected, value)
        return tuple(self.number(dict(enumerate(value)), i, f"{path}[{i}]", bounds) for i in range(length))


MISSING = object()
EXPECTED = {
    "a_cm": "a number",
    "alpha_deg": "a number",
    "d_cm": "a number",
    "counts_per_deg": "a number",
    "speed_counts_per_s": "a number",
    "follows": "a list of joint numbers 1-5",
    "home_deg": "a list of 5 numbers",
    "base_origin_cm": "a list of 3 numbers",
}
