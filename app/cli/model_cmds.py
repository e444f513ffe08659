"""`rhino-lab config show`, `rhino-lab dh show|export` and `rhino-lab urdf`: the robot model."""

from __future__ import annotations

import argparse
from pathlib import Path

from app.cli.context import CliContext, CliError, printable, refuse_output_conflict
from rhino.config import default_config_text
from rhino.errors import RhinoError
from rhino.files import save_text_file, write_text_atomically


def register(subparsers: argparse._SubParsersAction) -> None:
    config = subparsers.add_parser("config", help="the active robot config")
    config_sub = config.add_subparsers(dest="config_command", metavar="ACTION", required=True)
    show = config_sub.add_parser("show", help="print the active config (TOML)")
    show.set_defaults(handler=run_config_show)

    dh = subparsers.add_parser("dh", help="the DH table: show it or export it for Robotica")
    dh_sub = dh.add_subparsers(dest="dh_command", metavar="ACTION", required=True)
    dh_show = dh_sub.add_parser("show", help="print the active DH table")
    dh_show.add_argument("--json", action="store_true", help="print one JSON object")
    dh_show.set_defaults(handler=run_dh_show)
    export = dh_sub.add_parser("export", help="write the active table as a Robotica file")
    export.add_argument("FILE", help="where to write (replaced atomically)")
    export.set_defaults(handler=run_dh_export)

    urdf = subparsers.add_parser(
        "urdf", help="the active robot as a URDF (metres, radians), for Foxglove, RViz and URDF tools",
        description="Print (or write with --out) a URDF of the active robot: its DH table, joint limits "
        "and simple link shapes. Joint names are those of /robot/joint_states.")
    urdf.add_argument("--out", metavar="FILE", help="write the URDF there (atomically) instead of printing it")
    urdf.add_argument("--force", action="store_true", help="let --out replace a file that exists")
    urdf.set_defaults(handler=run_urdf)


def run_config_show(args: argparse.Namespace, ctx: CliContext) -> int:
    cfg = ctx.config
    text = cfg.raw_text or default_config_text()
    header = f"# active robot: {cfg.name} (from {cfg.source})"
    if args.dh:
        header += f"\n# DH table replaced by {args.dh}; joint limits off"
    print(header)
    print(text.rstrip())
    return 0


def run_dh_show(args: argparse.Namespace, ctx: CliContext) -> int:
    path = args.dh
    if path:
        # Only shown, not used as the robot's: a table of any DOF will do.
        from rhino.model.robotica import load_robotica, to_dh_table

        try:
            table = to_dh_table(load_robotica(path))
        except RhinoError as exc:
            raise CliError(str(exc)) from None
    else:
        table = ctx.config.dh
    rows = [
        {
            "joint": i,
            "type": r.joint_type,
            "a_cm": r.a_cm,
            "alpha_deg": r.alpha_deg,
            "d_cm": r.d_cm,
            "theta_offset_deg": r.theta_offset_deg,
        }
        for i, r in enumerate(table.rows, start=1)
    ]
    lines = [f"DH table ({table.source}); A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)",
             "joint  type        a (cm)   alpha (deg)   d (cm)   theta (deg)"]
    for i, r in enumerate(table.rows, start=1):
        theta = f"q{i}" if r.joint_type == "revolute" else f"{r.theta_offset_deg:g}"
        if r.joint_type == "revolute" and r.theta_offset_deg:
            theta += f" {r.theta_offset_deg:+g}"
        d = f"{r.d_cm:8.3f}" if r.joint_type == "revolute" else f"q{i} {r.d_cm:+g}"
        lines.append(f"{i:5}  {r.joint_type:10} {r.a_cm:7.3f}   {r.alpha_deg:11.3f}   {d}   {theta}")
    return ctx.emit({"source": table.source, "rows": rows}, "\n".join(lines))


def run_dh_export(args: argparse.Namespace, ctx: CliContext) -> int:
    from rhino.model.robotica import from_dh_table, write_robotica

    target = Path(args.FILE)
    if not target.resolve().parent.is_dir():
        raise CliError(f"{target}: the folder {target.parent} does not exist")
    try:
        text = write_robotica(from_dh_table(ctx.config.dh))
        write_text_atomically(target, text)
    except RhinoError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(f"{target}: cannot write: {exc.strerror or exc}") from None
    print(f"wrote {printable(target)} ({ctx.config.dh.dof} joints)")
    return 0


def run_urdf(args: argparse.Namespace, ctx: CliContext) -> int:
    from rhino.model.urdf import urdf_text

    target = Path(args.out) if args.out else None
    if target is not None:
        refuse_output_conflict(target, args.force, "the URDF")
    text = urdf_text(ctx.config)
    if target is None:
        print(text, end="")
        return 0
    save_text_file(target, text, "the URDF", CliError)
    print(f"wrote {printable(target)} ({printable(ctx.config.name)}, {ctx.config.dh.dof} joints; metres, radians)")
    return 0
