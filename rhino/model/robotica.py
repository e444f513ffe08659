"""Robotica DH source files (manual appendix A.2 and A.5): read and write.

A file starts with `DOF=n`, then free text (Robotica wants one line there),
then for each joint i: `jointi = revolute|prismatic`, `ai`, `alphai`, `di`,
`thetai`. Values are numbers, `Pi/2`, `90 Degree`, symbols (`q1`, `a1`), or
a symbol plus a constant (`q2 + Pi/2`). Angles are radians unless marked
`Degree`, as in Mathematica.

>>> f = parse_robotica('''DOF=1
... comment line
... joint1 = revolute
... a1 = 3.5
... alpha1 = Pi/2
... d1 = 4
... theta1 = q1''')
>>> f.joints[0].alpha.constant_deg, f.joints[0].theta.symbol
(90.0, 'q1')
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from rhino.errors import RoboticaError
from rhino.files import read_text_file
from rhino.model.dh import DHRow, DHTable
from rhino.numbers import ANGLE_DEG, LENGTH_CM, MAX_FILE_CHARS, clip

_FIELDS = ("joint", "a", "alpha", "d", "theta")
_ANGLE_FIELDS = ("alpha", "theta")
_KEY = re.compile(r"^(joint|alpha|theta|a|d)(\d+)$", re.ASCII)
_TOKEN = re.compile(r"\s*(?:(\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?|([A-Za-z_][A-Za-z_0-9]*)|(.))", re.ASCII)
_NUMBER = re.compile(r"(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?", re.ASCII)
# More joints than any lab arm; also keeps int() away from thousand-digit numbers.
MAX_DOF = 20


@dataclass(frozen=True)
class DHValue:
    """A constant (deg for angles, cm for lengths) plus an optional signed symbol."""

    constant: float = 0.0
    symbol: str | None = None
    symbol_sign: float = 1.0

    @property
    def constant_deg(self) -> float:
        return self.constant

    def text(self, angle: bool) -> str:
        """Robotica notation: `q1`, `Pi/2`, `30 Degree`, `q2 + Pi/2`, `22.86`."""
        parts = []
        if self.symbol is not None:
            parts.append(("-" if self.symbol_sign < 0 else "") + self.symbol)
        if self.constant != 0.0 or not parts:
            c = _angle_text(self.constant) if angle else _number_text(self.constant)
            if parts:
                sign = "-" if c.startswith("-") else "+"
                parts.append(f"{sign} {c.lstrip('-')}")
            else:
                parts.append(c)
        return " ".join(parts)


@dataclass(frozen=True)
class RoboticaJoint:
    joint_type: str
    a: DHValue
    alpha: DHValue
    d: DHValue
    theta: DHValue
    # Where each entry was read ("a" -> line number), for messages; empty if built in code.
    lines: dict[str, int] = field(default_factory=dict, compare=False, repr=False)

    def where(self, name: str, index: int, source: str) -> str:
        line = self.lines.get(name)
        return f"{source}: line {line}: {name}{index}" if line else f"{source}: {name}{index}"


@dataclass(frozen=True)
class RoboticaFile:
    dof: int
    joints: tuple[RoboticaJoint, ...]
    source: str = "<robotica>"


def _number_text(value: float) -> str:
    return f"{value:.10g}"


def _angle_text(value_deg: float) -> str:
    if value_deg == 0.0:
        return "0"
    for num, den in ((1, 1), (1, 2), (1, 3), (1, 4), (1, 6), (2, 3), (3, 4), (3, 2), (2, 1)):
        for sign in (1, -1):
            if abs(value_deg - sign * 180.0 * num / den) < 1e-12:
                s = "-" if sign < 0 else ""
                coeff = "" if num == 1 else f"{num} "
                return f"{s}{coeff}Pi" + ("" if den == 1 else f"/{den}")
    return f"{_number_text(value_deg)} Degree"


class _ValueParser:
    """A tiny grammar: sum of terms; a term is factors joined by `*`, ` ` or `/`."""

    def __init__(self, text: str, where: str, angle: bool) -> None:
        self.where = where
        self.angle = angle
        self.tokens: list[tuple[str, str]] = []
        pos = 0
        stripped = text.strip()
        while pos < len(stripped):
            m = _TOKEN.match(stripped, pos)
            if m is None or m.end() == pos:
                break
            if m.group(1) is not None:
                number = _NUMBER.match(stripped, m.start(1))
                assert number is not None  # _TOKEN's group 1 is a number starting there
                self.tokens.append(("num", number.group(0)))
            elif m.group(2) is not None:
                self.tokens.append(("name", m.group(2)))
            elif m.group(3).strip():
                self.tokens.append(("op", m.group(3)))
            pos = m.end()
        self.pos = 0

    def fail(self, why: str) -> RoboticaError:
        if self.angle:
            expected = "an angle: a number (radians), Pi/2, 90 Degree, a symbol such as q1, or q1 + Pi/2"
        else:
            expected = "a length: a number, a symbol such as a1, or d1 + 2"
        return RoboticaError(f"{self.where}: {why}; expected {expected}")

    def parse(self) -> DHValue:
        value = self._parse()
        bounds = ANGLE_DEG if self.angle else LENGTH_CM
        if why := bounds.reason(value.constant):
            raise RoboticaError(f"{self.where}: {why}; expected {bounds.describe()}")
        return value

    def _parse(self) -> DHValue:
        if not self.tokens:
            raise self.fail("no value after '='")
        constant = 0.0
        symbol: str | None = None
        symbol_sign = 1.0
        sign = 1.0
        first = True
        while self.pos < len(self.tokens):
            kind, tok = self.tokens[self.pos]
            if kind == "op" and tok in "+-":
                sign = sign * (-1.0 if tok == "-" else 1.0)
                self.pos += 1
                continue
            if not first and self.tokens[self.pos - 1] not in (("op", "+"), ("op", "-")):
                raise self.fail(f"unexpected {tok!r}")
            value, name = self._term()
            if name is not None:
                if symbol is not None:
                    raise self.fail(f"two symbols ({symbol} and {name})")
                if value not in (1.0, -1.0):
                    raise self.fail(f"a scaled symbol ({value:g} {name}) is not a DH entry Robotica uses")
                symbol, symbol_sign = name, sign * value
            else:
                constant += sign * value
            sign = 1.0
            first = False
        if self.tokens[-1][0] == "op":
            raise self.fail(f"the value ends with {self.tokens[-1][1]!r}")
        return DHValue(constant=constant, symbol=symbol, symbol_sign=symbol_sign)

    def _term(self) -> tuple[float, str | None]:
        value = 1.0
        name: str | None = None
        dividing = False
        saw_factor = False
        degree = False
        while self.pos < len(self.tokens):
            kind, tok = self.tokens[self.pos]
            if kind == "op" and tok in "+-":
                break
            self.pos += 1
            if kind == "op":
                if tok == "*":
                    continue
                if tok == "/":
                    dividing = True
                    continue
                raise self.fail(f"unexpected {tok!r}")
            if kind == "num":
                factor = float(tok)
            elif tok == "Pi":
                factor = math.pi
            elif tok == "Degree":
                if not self.angle:
                    raise self.fail("Degree marks an angle, not a length")
                degree = True
                factor = math.pi / 180.0
            else:
                if name is not None or dividing:
                    raise self.fail(f"unexpected symbol {tok!r}")
                name = tok
                saw_factor = True
                continue
            if dividing:
                if factor == 0:
                    raise self.fail("division by zero")
                value /= factor
                dividing = False
            else:
                value *= factor
            saw_factor = True
        if not saw_factor or dividing:
            raise self.fail("an incomplete term")
        del degree
        if self.angle and name is None:
            value = math.degrees(value)  # angles are radians unless marked Degree
        return value, name


def parse_robotica(text: str, source: str = "<robotica>") -> RoboticaFile:
    """Parse a Robotica file; errors name the line and what was expected.

    A leading byte-order mark (Notepad writes one) is not part of `DOF=n`.
    """
    if len(text) > MAX_FILE_CHARS:
        raise RoboticaError(
            f"{source}: {len(text)} characters is too large for a DH file (at most {MAX_FILE_CHARS})"
        )
    lines = text.removeprefix("\ufeff").splitlines()
    dof = None
    dof_line = 0
    values: dict[tuple[str, int], tuple[str, int]] = {}
    seen_joint = False
    for number, raw in enumerate(lines, start=1):
        line = raw.strip()
        where = f"{source}: line {number}: {clip(line)!r}"
        if not line:
            continue
        if dof is None:
            m = re.fullmatch(r"DOF\s*=\s*(\S+)", line)
            if not m:
                raise RoboticaError(f"{where}: expected the first line to be DOF=n (n joints)")
            count = m.group(1)
            if not re.fullmatch(r"[0-9]{1,3}", count) or not 1 <= int(count) <= MAX_DOF:
                raise RoboticaError(f"{where}: expected DOF to be a whole number of joints from 1 to {MAX_DOF}")
            dof = int(count)
            dof_line = number
            continue
        if re.match(r"DOF\s*=", line):
            raise RoboticaError(f"{where}: DOF is given twice (first on line {dof_line})")
        key, eq, value = line.partition("=")
        key = key.strip()
        m = _KEY.fullmatch(key)
        if not eq or not m:
            if not seen_joint:
                continue  # free text between DOF and joint1, as Robotica allows
            raise RoboticaError(
                f"{where}: expected `name = value` with name one of jointN, aN, alphaN, dN, thetaN"
            )
        name, digits = m.group(1), m.group(2)
        index = int(digits) if len(digits) <= 3 else MAX_DOF + 1
        seen_joint = True
        if not 1 <= index <= dof:
            shown = digits if len(digits) <= 6 else digits[:6] + "..."
            raise RoboticaError(f"{where}: joint {shown} is outside 1..{dof} (DOF={dof})")
        if (name, index) in values:
            first = values[(name, index)][1]
            raise RoboticaError(f"{where}: {key} is given twice (first on line {first})")
        values[(name, index)] = (value.strip(), number)
    if dof is None:
        raise RoboticaError(f"{source}: empty file; expected DOF=n and a DH table")
    joints = []
    for i in range(1, dof + 1):
        missing = [f"{f}{i}" for f in _FIELDS if (f, i) not in values]
        if missing:
            raise RoboticaError(f"{source}: joint {i}: missing {', '.join(missing)}")
        kind_text, kind_line = values[("joint", i)]
        kind = kind_text.lower()
        if kind not in ("revolute", "prismatic"):
            raise RoboticaError(
                f"{source}: line {kind_line}: joint{i} = {clip(kind_text)!r}: expected revolute or prismatic"
            )
        parsed = {}
        for f in _FIELDS[1:]:
            text_value, line_no = values[(f, i)]
            where = f"{source}: line {line_no}: {f}{i} = {clip(text_value)!r}"
            parsed[f] = _ValueParser(text_value, where, f in _ANGLE_FIELDS).parse()
        line_of = {f: values[(f, i)][1] for f in _FIELDS}
        joints.append(RoboticaJoint(joint_type=kind, **parsed, lines=line_of))
    return RoboticaFile(dof=dof, joints=tuple(joints), source=source)


def load_robotica(path: str | Path) -> RoboticaFile:
    text = read_text_file(path, "the DH file", "a Robotica DH file", RoboticaError)
    return parse_robotica(text, Path(path).name)


def to_dh_table(f: RoboticaFile) -> DHTable:
    """A numeric table: every entry a number except the joint variable.

    A symbol other than the joint variable (`a2 = L2`) has no value: a Robotica
    file cannot define one, so it is refused, naming its line.
    """
    rows = []
    variables: dict[str, str] = {}
    for i, j in enumerate(f.joints, start=1):
        variable = "theta" if j.joint_type == "revolute" else "d"
        for name in ("a", "alpha", "d", "theta"):
            value: DHValue = getattr(j, name)
            where = j.where(name, i, f.source)
            shown = value.text(name in _ANGLE_FIELDS)
            if name == variable:
                if value.symbol is None:
                    raise RoboticaError(
                        f"{where}: joint {i} is {j.joint_type}, so {name}{i} must be its joint "
                        f"variable (such as q{i}), not the constant {shown}"
                    )
                if value.symbol_sign < 0:
                    raise RoboticaError(f"{where} = -{value.symbol}: expected +{value.symbol}")
                if value.symbol in variables:
                    raise RoboticaError(
                        f"{where} = {shown}: {value.symbol} is already the variable of "
                        f"{variables[value.symbol]}; each joint needs its own (such as q{i})"
                    )
                variables[value.symbol] = f"joint {i}"
            elif value.symbol is not None:
                unit = "deg" if name in _ANGLE_FIELDS else "cm"
                raise RoboticaError(
                    f"{where} = {shown}: the symbol {value.symbol} is never given a value "
                    f"(only joint{i}'s variable, {variable}{i}, may be a symbol); give {name}{i} "
                    f"as a number ({unit}) to compute with this table"
                )
        if j.joint_type == "revolute":
            row = DHRow(a_cm=j.a.constant, alpha_deg=j.alpha.constant, d_cm=j.d.constant,
                        theta_offset_deg=j.theta.constant)
        else:
            row = DHRow(a_cm=j.a.constant, alpha_deg=j.alpha.constant, d_cm=j.d.constant,
                        theta_offset_deg=j.theta.constant, joint_type="prismatic")
        rows.append(row)
    return DHTable(rows=tuple(rows), source=f.source)


def from_dh_table(table: DHTable) -> RoboticaFile:
    joints = []
    for i, row in enumerate(table.rows, start=1):
        q = DHValue(symbol=f"q{i}")
        if row.joint_type == "revolute":
            theta = DHValue(constant=row.theta_offset_deg, symbol=f"q{i}")
            d = DHValue(constant=row.d_cm)
        else:
            theta = DHValue(constant=row.theta_offset_deg)
            d = DHValue(constant=row.d_cm, symbol=q.symbol)
        joints.append(RoboticaJoint(row.joint_type, DHValue(row.a_cm), DHValue(row.alpha_deg), d, theta))
    return RoboticaFile(dof=table.dof, joints=tuple(joints), source=table.source)


def write_robotica(f: RoboticaFile) -> str:
    """Robotica source text; `parse_robotica(write_robotica(f))` gives `f` back."""
    out = [f"DOF={f.dof}", "The Denavit-Hartenberg table:"]
    for i, j in enumerate(f.joints, start=1):
        out.append(f"joint{i} = {j.joint_type}")
        out.append(f"a{i} = {j.a.text(False)}")
        out.append(f"alpha{i} = {j.alpha.text(True)}")
        out.append(f"d{i} = {j.d.text(False)}")
        out.append(f"theta{i} = {j.theta.text(True)}")
    return "\n".join(out) + "\n"
