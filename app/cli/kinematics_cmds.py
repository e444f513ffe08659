"""`rhino-lab fk` and `rhino-lab ik`: kinematics from the command line."""

from __future__ import annotations

import argparse
import re

import numpy as np

from app.cli.context import CliContext, CliError
from rhino.errors import RhinoError
from rhino.model.arm import Arm, table_fk
from rhino.model.dh import link_transforms, tool_transform
from rhino.model.encoders import angles_to_counts
from rhino.numbers import parse_decimal, short

_JOINTS = ("T1", "T2", "T3", "T4", "T5")
_TARGET = (("X", "x (cm)"), ("Y", "y (cm)"), ("Z", "z (cm)"), ("PITCH", "pitch (deg)"), ("ROLL", "roll (deg)"))
# How messages name the positionals: as the lab does.
_NAMES = {"T1": "theta1", "T2": "theta2", "T3": "theta3", "T4": "theta4", "T5": "theta5",
          "X": "x", "Y": "y", "Z": "z", "PITCH": "pitch", "ROLL": "roll"}
# Anything that starts like a negative number is a value, not an option, so that
# `-1e5`, `-inf` or `-0x10` reach `parse_decimal` and its message (argparse on
# Python 3.11 knows only -12 and -1.5 as numbers).
_NEGATIVE_VALUE = re.compile(r"^-(?:[0-9.]|inf|nan)", re.IGNORECASE)


def _numbers(args: argparse.Namespace, names: tuple[str, ...]) -> list[float]:
    """The positional numbers, read strictly (plain decimals, finite), or CliError."""
    try:
        return [parse_decimal(getattr(args, name), _NAMES[name]) for name in names]
    except ValueError as exc:
        raise CliError(str(exc)) from None


def register(subparsers: argparse._SubParsersAction) -> None:
    fk = subparsers.add_parser(
        "fk",
        help="forward kinematics: joint angles (deg) to tool position, pitch, roll, counts",
        description="Tool position (cm) in the base and world frames, pitch and roll, and "
        "encoder counts B..F for joint angles theta1..theta5 in degrees. Ranges: theta1..3 in "
        "[-180, 180], theta4 in [-90, 270], theta5 free (within +-3600). Any 5-joint DH table "
        "works; pitch and roll need a Rhino-shaped one.",
    )
    fk._negative_number_matcher = _NEGATIVE_VALUE
    for name in _JOINTS:
        fk.add_argument(name, help=f"theta{name[1]} (deg)")
    fk.add_argument("--matrices", action="store_true", help="also print each A_i and T_0^5")
    fk.add_argument("--symbolic", action="store_true", help="also print d_5^0 as expressions")
    fk.add_argument("--json", action="store_true", help="print one JSON object")
    fk.set_defaults(handler=run_fk)

    ik = subparsers.add_parser(
        "ik",
        help="inverse kinematics: world point, pitch, roll to joint angles and counts",
        description="Joint angles for a tool position (world frame, cm) with pitch and roll "
        "(deg). Pitch: 0 = gripper down, 180 = up, positive = tilted away from the base. "
        "Prints the front elbow-up solution; --all lists every solution.",
    )
    ik._negative_number_matcher = _NEGATIVE_VALUE
    for name, text in _TARGET:
        ik.add_argument(name, help=text)
    ik.add_argument("--all", action="store_true", help="list every solution with its labels")
    ik.add_argument("--json", action="store_true", help="print one JSON object")
    ik.set_defaults(handler=run_ik)


def _fmt3(v) -> str:
    return "(" + ", ".join(f"{x:8.3f}" for x in v) + ")"


def _counts_text(counts: dict[str, int]) -> str:
    return "  ".join(f"{k}={v}" for k, v in counts.items())


def _matrix_text(m: np.ndarray) -> str:
    return "\n".join("  [" + " ".join(f"{v:9.4f}" for v in row) + "]" for row in m)


def run_fk(args: argparse.Namespace, ctx: CliContext) -> int:
    angles = _numbers(args, _JOINTS)
    try:
        # Any table: FK is a product of matrices; only pitch and roll need the Rhino's shape.
        pose = table_fk(ctx.config, angles)
        counts = angles_to_counts(ctx.config, angles)
    except RhinoError as exc:
        raise CliError(str(exc)) from None
    payload: dict = {
        "angles_deg": angles,
        "position_cm": {"base": list(pose.position_base_cm), "world": list(pose.position_world_cm)},
        "pitch_deg": pose.pitch_deg,
        "roll_deg": pose.roll_deg,
        "encoders": counts,
        "warnings": list(pose.limit_warnings),
    }
    if pose.note:
        payload["note"] = pose.note
    if pose.pitch_deg is None or pose.roll_deg is None:
        pitch_roll = f"pitch, roll         {pose.note}"
    else:
        pitch_roll = f"pitch, roll         {pose.pitch_deg:.3f}, {pose.roll_deg:.3f} deg"
    lines = [
        f"angles (deg)        {', '.join(short(a) for a in angles)}",
        f"tool, base frame    {_fmt3(pose.position_base_cm)} cm",
        f"tool, world frame   {_fmt3(pose.position_world_cm)} cm",
        pitch_roll,
        f"encoders            {_counts_text(counts)}",
    ]
    lines += [f"warning: {w} (a move there would be refused)" for w in pose.limit_warnings]
    if args.matrices:
        mats = link_transforms(ctx.config.dh, angles)
        payload["A"] = [m.tolist() for m in mats]
        payload["T05"] = tool_transform(ctx.config.dh, angles).tolist()
        for i, m in enumerate(mats, start=1):
            lines += [f"A{i} =", _matrix_text(m)]
        lines += ["T_0^5 =", _matrix_text(tool_transform(ctx.config.dh, angles))]
    if args.symbolic:
        from rhino.model.symbolic import symbolic_fk

        sym = symbolic_fk(ctx.config.dh)
        payload["symbolic"] = {
            "position": sym.position_text(),
            "latex": sym.position_latex(),
            "values": sym.values,
        }
        lines.append("d_5^0 =")
        lines += [f"  {axis} = {e}" for axis, e in zip("xyz", sym.position_text(), strict=True)]
        lines.append("  with " + ", ".join(f"{k} = {v:g} cm" for k, v in sym.values.items()))
        lines.append("d_5^0 in LaTeX:")
        lines += [f"  {axis} = {e}" for axis, e in zip("xyz", sym.position_latex(), strict=True)]
    return ctx.emit(payload, "\n".join(lines))


def run_ik(args: argparse.Namespace, ctx: CliContext) -> int:
    target = tuple(_numbers(args, tuple(name for name, _ in _TARGET)))
    try:
        arm = Arm(ctx.config)
        if args.all:
            solutions = arm.ik_all(*target)
            chosen = next((s for s in solutions if s.label == "front elbow-up"), solutions[0])
        else:
            result = arm.ik(*target)
            solutions, chosen = result.solutions, result.solution
    except RhinoError as exc:
        raise CliError(str(exc)) from None

    def entry(s) -> dict:
        return {
            "angles_deg": list(s.angles_deg),
            "label": s.label,
            "encoders": arm.counts(s.angles_deg),
            "within_limits": arm.within_limits(s.angles_deg),
        }

    payload = {"solution": entry(chosen), "solutions": [entry(s) for s in solutions]}
    angles = ", ".join(f"{a:.3f}" for a in chosen.angles_deg)
    lines = [
        f"target (world)   ({', '.join(short(v) for v in target[:3])}) cm, pitch {short(target[3])}, "
        f"roll {short(target[4])} deg",
        f"{chosen.label:16} theta = ({angles}) deg",
        f"encoders         {_counts_text(arm.counts(chosen.angles_deg))}",
    ]
    if args.all:
        lines.append("all solutions:")
        for s in solutions:
            problems = arm.limit_problems(s.angles_deg)
            mark = "*" if s is chosen else " "
            status = "ok" if not problems else "outside limits: " + "; ".join(problems)
            lines.append(
                f" {mark} {s.label:17} ({', '.join(f'{a:8.3f}' for a in s.angles_deg)})  {status}"
            )
    return ctx.emit(payload, "\n".join(lines))
