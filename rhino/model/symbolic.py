"""Symbolic forward kinematics with sympy, in Robotica's compact notation.

Imported only when asked for (sympy takes a while to load). Non-zero link
lengths become symbols named as Robotica would (d1, a2, ...); `values` maps
them to the table's numbers. Simplification takes a few seconds.

>>> from rhino.model.dh import DHRow, DHTable
>>> planar = DHTable(rows=(DHRow(2.0, 0.0, 0.0), DHRow(1.0, 0.0, 0.0)))
>>> fk = symbolic_fk(planar)
>>> fk.position_text()
['a1 c1 + a2 c12', 'a1 s1 + a2 s12', '0']
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

import sympy as sp

from rhino.model.dh import DHTable


@dataclass(frozen=True)
class SymbolicFK:
    """T_0^n and d_n^0, simplified, with the numeric value of each length symbol.

    d_n^0 is simplified at once; the whole T_0^n only when asked for (its twelve
    other entries take most of sympy's seconds, and the Kinematics pane shows d_n^0).
    """

    product: sp.Matrix  # T_0^n as multiplied, not simplified
    position: sp.Matrix
    values: dict[str, float]
    joint_symbols: tuple[sp.Symbol, ...]

    @cached_property
    def transform(self) -> sp.Matrix:
        return self.product.applyfunc(_simplified)

    def position_text(self) -> list[str]:
        return [compact_text(e, self.joint_symbols) for e in self.position]

    def position_latex(self) -> list[str]:
        return [compact_latex(e, self.joint_symbols) for e in self.position]

    def transform_text(self) -> list[list[str]]:
        return [[compact_text(self.transform[r, c], self.joint_symbols) for c in range(4)] for r in range(4)]

    def transform_latex(self) -> str:
        rows = [
            " & ".join(compact_latex(self.transform[r, c], self.joint_symbols) for c in range(4))
            for r in range(4)
        ]
        return "\\begin{bmatrix}" + " \\\\ ".join(rows) + "\\end{bmatrix}"


def _exact_angle(deg: float) -> sp.Expr:
    """An exact multiple of pi where the degrees are a simple fraction."""
    frac = Fraction(deg).limit_denominator(720)
    if abs(float(frac) - deg) < 1e-12:
        return sp.pi * sp.Rational(frac.numerator, frac.denominator) / 180
    return sp.Float(deg) * sp.pi / 180


def _link(a, alpha, d, theta) -> sp.Matrix:
    ct, st = sp.cos(theta), sp.sin(theta)
    ca, sa = sp.cos(alpha), sp.sin(alpha)
    return sp.Matrix(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0, sa, ca, d],
            [0, 0, 0, 1],
        ]
    )


def symbolic_fk(table: DHTable) -> SymbolicFK:
    """Multiply the A_i symbolically and simplify d_n^0's entries (sympy trigsimp)."""
    n = table.dof
    q = sp.symbols(f"q1:{n + 1}", real=True)
    values: dict[str, float] = {}
    transform = sp.eye(4)
    def length(name: str, value: float) -> sp.Expr:
        if value == 0:
            return sp.Integer(0)
        values[name] = value
        return sp.Symbol(name, real=True)

    for i, row in enumerate(table.rows, start=1):
        a = length(f"a{i}", row.a_cm)
        if row.joint_type == "prismatic":
            d = length(f"d{i}", row.d_cm) + q[i - 1]
            theta = _exact_angle(row.theta_offset_deg)
        else:
            d = length(f"d{i}", row.d_cm)
            theta = q[i - 1] + _exact_angle(row.theta_offset_deg)
        transform = transform * _link(a, _exact_angle(row.alpha_deg), d, theta)
    return SymbolicFK(
        product=transform,
        position=transform[:3, 3].applyfunc(_simplified),
        values=values,
        joint_symbols=tuple(q),
    )


def _simplified(entry: sp.Expr) -> sp.Expr:
    return sp.trigsimp(sp.expand(entry))


def _compact(expr: sp.Expr, joints: tuple[sp.Symbol, ...], latex: bool) -> sp.Expr:
    index = {s: str(k) for k, s in enumerate(joints, start=1)}

    def name_for(func: str, arg: sp.Expr) -> sp.Symbol | None:
        terms = sp.Add.make_args(arg)
        if not all(t in index for t in terms):
            return None
        digits = "".join(sorted((index[t] for t in terms), key=int))
        return sp.Symbol(f"{func}_{{{digits}}}" if latex else f"{func}{digits}")

    replacements = {}
    for f in expr.atoms(sp.sin, sp.cos):
        sym = name_for("s" if isinstance(f, sp.sin) else "c", f.args[0])
        if sym is not None:
            replacements[f] = sym
    return expr.xreplace(replacements)


def compact_text(expr: sp.Expr, joints: tuple[sp.Symbol, ...]) -> str:
    """`a2*cos(q2)` -> `a2 c2`: Robotica's SimplifyTrigNotation, as plain text."""
    return str(_compact(expr, joints, latex=False)).replace("*", " ")


def compact_latex(expr: sp.Expr, joints: tuple[sp.Symbol, ...]) -> str:
    return sp.latex(_compact(expr, joints, latex=True))
