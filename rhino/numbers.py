"""The ranges a user-given number must lie in, and how messages show numbers.

One place for the bounds that the robot-config reader, the Robotica reader,
the kinematics and the command line check, so a file or an argument that is
not a finite, sensible number is refused when it is read, never computed with.

>>> LENGTH_CM.contains(22.86), LENGTH_CM.contains(float("inf"))
(True, False)
>>> LENGTH_CM.describe()
'a length from -1000 to 1000 cm'
>>> short(1e300), short(22.86), short(-0.0), short(-(10**400) * 3)
('1e+300', '22.86', '0', '-3.00000e+400')
>>> fixed(942.3412), fixed(1e300)
('942.34', '1e+300')
>>> parse_decimal("-12.5", "theta2")
-12.5
>>> parse_decimal("0x10", "theta1")
Traceback (most recent call last):
ValueError: theta1: '0x10' is not a number; expected a decimal number such as 45, -12.5 or 1.5e2
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

# Plain decimal notation only: no "nan", "inf", "1_000", "0x10", or non-ASCII digits
# (Python's float() takes all of those).
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)

CM_PER_M = 100.0  # the lab works in cm, ROS and Foxglove in m; divide by it (22.86 cm is 0.2286 m exactly)

# The most blocks a Tower of Hanoi run takes (2^20 - 1 moves is already days of arm time).
MAX_BLOCKS = 20


def short(value: float) -> str:
    """A number in at most 6 significant digits (`1e+300`, not 301 digits); -0 shows as 0."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return repr(value)
    if isinstance(value, int) and abs(value) < 10**15:
        return str(value)
    if isinstance(value, int) and abs(value) > 10**300:  # beyond a float (a 401-digit integer from a file)
        digits = str(abs(value))
        return f"{'-' if value < 0 else ''}{digits[0]}.{digits[1:6]}e+{len(digits) - 1}"
    return f"{float(value) + 0.0:.6g}"


def fixed(value: float, decimals: int = 2) -> str:
    """`decimals` places for everyday magnitudes, `short` for huge or non-finite ones."""
    if not math.isfinite(value) or abs(value) >= 1e6:
        return short(value)
    return f"{value + 0.0:.{decimals}f}"


def duration_text(seconds: float, decimals: int = 0) -> str:
    """A duration as a clock reads it: `m:ss` (`h:mm:ss` from an hour), never a bare number
    of seconds ("2026.0 s" reads as a year). Truncated, not rounded: a playhead never shows a
    time it has not reached. The one formatter of durations on the screen.

    >>> duration_text(2026.0), duration_text(83.25, 1), duration_text(5.0123, 3)
    ('33:46', '1:23.2', '0:05.012')
    >>> duration_text(3725.0), duration_text(-3.0), duration_text(float("nan"))
    ('1:02:05', '0:00', '-:--')
    """
    if not math.isfinite(seconds):
        return "-:--"
    scale = 10**decimals
    units = int(max(0.0, seconds) * scale + 1e-6)  # + 1e-6: 83.3 s is 833 tenths, not 832
    whole, fraction = divmod(units, scale)
    hours, rest = divmod(whole, 3600)
    minutes, secs = divmod(rest, 60)
    text = f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"
    return f"{text}.{fraction:0{decimals}d}" if decimals else text


_DIGIT_RUN = re.compile(r"\d{13,}")


def clip(text: str, limit: int = 60) -> str:
    """A user's text as a message quotes it: at most `limit` characters, no endless digits.

    A run of digits is cut to its first ten (a number hundreds of digits long
    says nothing more for them).

    >>> clip("1" * 500)
    '1111111111...(500 digits)'
    >>> clip("x" * 80)
    'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx... (80 characters)'
    """
    text = _DIGIT_RUN.sub(lambda m: f"{m.group()[:10]}...({len(m.group())} digits)", text)
    return text if len(text) <= limit else f"{text[:limit - 3]}... ({len(text)} characters)"


@dataclass(frozen=True)
class Range:
    """A closed interval of finite numbers, optionally excluding small magnitudes.

    `min_magnitude` > 0 refuses values near zero (a gain of 0 divides by zero);
    `low_open` makes the low end exclusive (positive numbers: low = 0).
    """

    low: float
    high: float
    unit: str = ""
    what: str = "a number"
    low_open: bool = False
    min_magnitude: float = 0.0

    def contains(self, value: float) -> bool:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            return False
        if self.low_open and value <= self.low:
            return False
        return self.low <= value <= self.high and abs(value) >= self.min_magnitude

    def reason(self, value: float) -> str:
        """"" if `value` is in range, else why not, in a few words."""
        if self.contains(value):
            return ""
        if isinstance(value, int | float) and not isinstance(value, bool) and not math.isfinite(value):
            return f"{short(value)} is not a finite number"
        unit = f" {self.unit}" if self.unit else ""
        return f"{short(value)}{unit} is out of range"

    def problem(self, name: str, value: float) -> str:
        """"" if `value` is in range, else a message naming `name`, the value and the range.

        >>> ANGLE_DEG.problem("roll", float("nan"))
        'roll = nan is not a finite number; expected an angle from -3600 to 3600 deg'
        >>> LENGTH_CM.problem("x", 1e300)
        'x = 1e+300 cm is out of range; expected a length from -1000 to 1000 cm'
        """
        why = self.reason(value)
        return f"{name} = {why}; expected {self.describe()}" if why else ""

    def describe(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        if self.min_magnitude > 0:
            return (f"{self.what} with {short(self.min_magnitude)} <= |value| <= "
                    f"{short(max(-self.low, self.high))}{unit}")
        if self.low_open:
            return f"{self.what} greater than {short(self.low)} and at most {short(self.high)}{unit}"
        return f"{self.what} from {short(self.low)} to {short(self.high)}{unit}"


# Lengths: DH a and d, world offsets, scene sizes, IK targets. The Rhino reaches
# about 70 cm; 10 m leaves room for any lab bench and none for a typo of 1e999.
LENGTH_LIMIT_CM = 1000.0
LENGTH_CM = Range(-LENGTH_LIMIT_CM, LENGTH_LIMIT_CM, "cm", "a length")
POSITIVE_LENGTH_CM = Range(0.0, LENGTH_LIMIT_CM, "cm", "a length", low_open=True)
# Angles: DH alpha and theta offsets, joint limits, hard home, theta5, roll: ten turns.
ANGLE_LIMIT_DEG = 3600.0
ANGLE_DEG = Range(-ANGLE_LIMIT_DEG, ANGLE_LIMIT_DEG, "deg", "an angle")
# Encoder gains: the sign is the sense of rotation; zero cannot be inverted.
COUNTS_PER_DEG = Range(-1000.0, 1000.0, "counts/deg", "a non-zero number", min_magnitude=1e-3)
# Motor speeds.
SPEED_COUNTS_PER_S = Range(0.0, 100_000.0, "counts/s", "a speed", low_open=True)
# Encoder positions written in a config (gripper open/closed, home search).
COUNTS = Range(-1_000_000, 1_000_000, "counts", "a count")
# A robot config or a DH table is a few kB; more is not one.
MAX_FILE_CHARS = 1_000_000


def parse_decimal(text: str, name: str) -> float:
    """A finite number written in plain decimal notation, or ValueError naming `name`.

    -0 reads as 0 (so it never shows as "-0.0").

    >>> parse_decimal("1e999", "x")
    Traceback (most recent call last):
    ValueError: x: '1e999' is too large to be a number here; expected a decimal number such as 45, -12.5 or 1.5e2
    """
    stripped = text.strip()
    expected = "expected a decimal number such as 45, -12.5 or 1.5e2"
    if len(stripped) > 40 or not _DECIMAL.fullmatch(stripped):
        finite = stripped.lower().lstrip("+-") not in ("inf", "infinity", "nan")
        raise ValueError(f"{name}: '{clip(stripped)}' is not a {'' if finite else 'finite '}number; {expected}")
    value = float(stripped)
    if not math.isfinite(value):
        raise ValueError(f"{name}: '{stripped}' is too large to be a number here; {expected}")
    return value + 0.0


def xyz_floats(point) -> tuple[float, float, float]:
    """A point of three numbers (a list, a tuple, an array) as three floats; ValueError for
    any other count.

    >>> xyz_floats((30, 0, 3.8))
    (30.0, 0.0, 3.8)
    """
    x, y, z = point
    return float(x), float(y), float(z)
