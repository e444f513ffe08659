"""The Kinematics pane's FK panel (lab 3) and the angle fields both of its panels use.

Five angles in; A_i, T_0^5, d_5^0 (numeric, and symbolic in Robotica's notation
from a worker process), the encoder counts out; the lab 3 report's measured
points and their CSV. Move posts `MoveToAngles` up; the app sends it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rich.text import Text
from textual import events, on, work
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.widgets import Button, DataTable, Input, Label, Static

from app.safe_text import shown
from app.widgets.field import Field
from rhino.errors import RhinoError
from rhino.files import write_text_atomically
from rhino.model.arm import Arm
from rhino.model.dh import link_transforms, tool_transform
from rhino.model.encoders import LAB_RANGES_DEG
from rhino.model.report import Comparison, compare, comparison_csv
from rhino.numbers import parse_decimal, short
from rhino.text import visible

FK_DEFAULTS = ("0", "90", "-90", "0", "0")
# The symbolic d_5^0 of each DH table (as Robotica text) worked out in this process:
# sympy's seconds are spent once per table, however many times the pane opens.
_SYMBOLIC_TEXTS: dict[str, str] = {}


@dataclass
class FKMatrices(Message):
    """The A_i and T_0^5 of the FK entry, for the matrix column to show."""

    text: str


@dataclass
class MoveToAngles(Message):
    """Ask the app to move the arm to these joint angles."""

    angles_deg: tuple[float, ...]
    source: str


def parse_number(text: str, name: str, bounds: tuple[float, float] | None = None) -> float:
    """A finite number within bounds, or ValueError with a message for the field.

    Read as the command line reads it (`rhino.numbers.parse_decimal`): no nan, inf, 1_000 or hex.
    """
    value = parse_decimal(text, name)
    if bounds is not None and not bounds[0] <= value <= bounds[1]:
        raise ValueError(f"{name} = {short(value)} is outside [{short(bounds[0])}, {short(bounds[1])}]")
    return value


def split_pasted(text: str) -> list[str]:
    r"""The numbers of a paste, in order: tab, comma, semicolon, space or newline separated.

    >>> split_pasted("10\t20\t30"), split_pasted(" 1.5, -2 ;3\n"), split_pasted("45")
    (['10', '20', '30'], ['1.5', '-2', '3'], ['45'])
    """
    return [part for part in re.split(r"[\s,;]+", text) if part]


class AngleInput(Field):
    """One number of a row of fields. A paste of several numbers (as copied from a
    spreadsheet, the lab sheet or the command line) fills this field and the next ones
    of its row, instead of landing in this one as one bad number."""

    def _on_paste(self, event: events.Paste) -> None:
        values = split_pasted(event.text)
        if len(values) <= 1:
            return  # Input's own handler (Textual calls it next, along the classes) inserts it
        event.prevent_default()
        event.stop()
        row = [w for w in self.parent.children if isinstance(w, AngleInput)] if self.parent else [self]
        fields = row[row.index(self):]
        for field, value in zip(fields, values, strict=False):
            field.value = value
        fields[min(len(values), len(fields)) - 1].focus()


def symbolic_text(table) -> str:
    """d_5^0 in Robotica's compact notation (run in a worker process)."""
    from rhino.model.symbolic import symbolic_fk

    sym = symbolic_fk(table)
    lines = ["symbolic d_5^0:"] + [f"  {a} = {e}" for a, e in zip("xyz", sym.position_text(), strict=True)]
    lines.append("  " + ", ".join(f"{k} = {v:g}" for k, v in sym.values.items()))
    return "\n".join(lines)


def matrix_text(m: np.ndarray) -> str:
    # + 0.0 turns -0.0 into 0.0, so rounding noise does not show as "-0.000".
    return "\n".join(" ".join(f"{round(float(v), 3) + 0.0:8.3f}" for v in row) for row in m)


class FKPanel(Vertical):
    """Five angles in; A_i, T_0^5, d_5^0 (numeric and symbolic), counts out."""

    def __init__(self, arm: Arm, **kwargs) -> None:
        super().__init__(**kwargs)
        self.arm = arm
        self.angles_deg: tuple[float, ...] | None = None
        self.report_rows: list[Comparison] = []

    def compose(self) -> ComposeResult:
        yield Label("Forward kinematics: theta1..theta5 (deg)", classes="section-title")
        with Horizontal(classes="inputs"):
            for i, default in enumerate(FK_DEFAULTS, start=1):
                yield AngleInput(default, placeholder=f"theta{i}", id=f"fk-t{i}", classes="angle")
            yield Button("Move", id="fk-move", variant="primary")
        yield Static("", id="fk-error", classes="error")
        yield Static("", id="fk-result")
        yield Static("", id="fk-counts")
        yield Static("symbolic d_5^0: computing...", id="fk-symbolic")
        yield Label("Measured position r (world, cm) for the lab 3 report", classes="section-title")
        with Horizontal(classes="inputs"):
            for axis in "xyz":
                yield AngleInput(placeholder=f"r_{axis}", id=f"fk-r{axis}", classes="angle")
            yield Button("Add", id="fk-add")
            yield Field("lab3-report.csv", id="fk-csv-path", classes="path")
            yield Button("Export CSV", id="fk-export")
        yield Static("", id="fk-report-error", classes="error")
        yield DataTable(id="fk-report", cursor_type="row")

    def on_mount(self) -> None:
        table = self.query_one("#fk-report", DataTable)
        table.add_columns("theta (deg)", "measured r (cm)", "predicted d (cm)", "error (cm)")
        self.recompute()
        self._symbolic_started = False
        self._symbolic_process = None
        self._closing = False

    def on_show(self) -> None:
        # sympy takes seconds: start it the first time the pane is seen, not at start-up.
        if not self._symbolic_started:
            self._symbolic_started = True
            self.compute_symbolic()

    @work(thread=True, exclusive=True, group="symbolic")
    def compute_symbolic(self) -> None:
        """In a separate process, so sympy's seconds of pure Python do not hold the
        GIL against the UI; this thread only waits and posts the result back."""
        import subprocess
        import sys

        from rhino.model.robotica import from_dh_table, write_robotica

        code = (
            "import sys; from app.panes.kinematics_fk import symbolic_text; "
            "from rhino.model.robotica import parse_robotica, to_dh_table; "
            "print(symbolic_text(to_dh_table(parse_robotica(sys.stdin.read()))))"
        )
        if self._closing:
            return
        table_text = write_robotica(from_dh_table(self.arm.config.dh))
        if table_text in _SYMBOLIC_TEXTS:
            self.app.call_from_thread(self.query_one("#fk-symbolic", Static).update, _SYMBOLIC_TEXTS[table_text])
            return
        try:
            proc = subprocess.Popen(
                [sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                stderr=subprocess.PIPE, text=True,
            )
            self._symbolic_process = proc
            out, err = proc.communicate(table_text, timeout=120)
            if proc.returncode == 0:
                text = _SYMBOLIC_TEXTS[table_text] = out.strip()
            else:
                text = "symbolic d_5^0: not available: " + visible((err.strip().splitlines() or ["?"])[-1])
        except (OSError, subprocess.SubprocessError) as exc:
            text = f"symbolic d_5^0: not available ({type(exc).__name__}: {visible(exc)})"
        if self._closing:
            return  # the app is closing: the process was ended, nothing to show
        self.app.call_from_thread(self.query_one("#fk-symbolic", Static).update, Text(text))  # sympy's brackets: no markup

    def on_unmount(self) -> None:
        """Closing the app does not wait for sympy: its process is ended."""
        self._closing = True
        proc = self._symbolic_process
        if proc is not None and proc.poll() is None:
            proc.kill()

    def read_angles(self) -> tuple[float, ...]:
        values = []
        for i in range(1, 6):
            text = self.query_one(f"#fk-t{i}", Input).value
            values.append(parse_number(text, f"theta{i}", LAB_RANGES_DEG[i - 1]))
        return tuple(values)

    @on(Input.Changed)
    def _changed(self, event: Input.Changed) -> None:
        if event.input.id and event.input.id.startswith("fk-t"):
            self.recompute()
        # A message about Add or Export is about the fields as they were: stale once one changes.
        self.query_one("#fk-report-error", Static).update("")

    def recompute(self) -> None:
        error = self.query_one("#fk-error", Static)
        try:
            angles = self.read_angles()
            pose = self.arm.fk(angles)
        except (ValueError, RhinoError) as exc:
            self.angles_deg = None
            error.update(shown(exc))  # it quotes what was typed (or pasted)
            # Old results would look current: say there are none.
            self.query_one("#fk-result", Static).update("(no result: fix the angles above)")
            self.query_one("#fk-counts", Static).update("")
            return
        self.angles_deg = angles
        error.update("; ".join(f"warning: {w}" for w in pose.limit_warnings))
        x, y, z = pose.position_world_cm
        bx, by, bz = pose.position_base_cm
        self.query_one("#fk-result", Static).update(
            f"d_5^0 (base)  ({bx:.3f}, {by:.3f}, {bz:.3f}) cm\n"
            f"tool (world)  ({x:.3f}, {y:.3f}, {z:.3f}) cm  pitch {pose.pitch_deg:.2f}  roll {pose.roll_deg:.2f} deg"
        )
        counts = self.arm.counts(angles)
        self.query_one("#fk-counts", Static).update(
            "encoders      " + "  ".join(f"{m}={n}" for m, n in counts.items())
        )
        mats = link_transforms(self.arm.config.dh, angles)
        blocks = [f"A{i}\n{matrix_text(m)}" for i, m in enumerate(mats, start=1)]
        blocks.append(f"T_0^5\n{matrix_text(tool_transform(self.arm.config.dh, angles))}")
        self.post_message(FKMatrices("\n".join(blocks)))

    @on(Button.Pressed, "#fk-move")
    def _move(self) -> None:
        self.recompute()
        if self.angles_deg is None:
            self.app.bell()
            return
        self.post_message(MoveToAngles(self.angles_deg, "fk"))
        self.query_one("#fk-error", Static).update(
            "sent: move to θ = (" + ", ".join(f"{a:g}" for a in self.angles_deg) + ")"
        )

    @on(Button.Pressed, "#fk-add")
    def _add(self) -> None:
        error = self.query_one("#fk-report-error", Static)
        try:
            angles = self.read_angles()
            measured = tuple(
                parse_number(self.query_one(f"#fk-r{a}", Input).value, f"r_{a}") for a in "xyz"
            )
            predicted = self.arm.fk(angles).position_world_cm
        except (ValueError, RhinoError) as exc:
            error.update(shown(exc))
            return
        error.update("")
        self.show_report([*self.report_rows, compare(angles, measured, predicted)])

    def show_report(self, rows: list[Comparison]) -> None:
        """The lab 3 report's rows, in the table (only the rows not there yet are added)."""
        table = self.query_one("#fk-report", DataTable)
        if rows[: len(self.report_rows)] != self.report_rows:
            table.clear()
            self.report_rows = []
        for row in rows[len(self.report_rows):]:
            table.add_row(
                ", ".join(f"{a:g}" for a in row.angles_deg),
                ", ".join(f"{v:.2f}" for v in row.measured_cm),
                ", ".join(f"{v:.2f}" for v in row.predicted_cm),
                f"{row.error_cm:.3f}",
            )
        self.report_rows = list(rows)

    @on(Button.Pressed, "#fk-export")
    def _export(self) -> None:
        error = self.query_one("#fk-report-error", Static)
        path = Path(self.query_one("#fk-csv-path", Input).value.strip() or "lab3-report.csv")
        if not self.report_rows:
            error.update("nothing to export yet: add a measured position first")
            return
        if not path.expanduser().resolve().parent.is_dir():
            error.update(f"{shown(path)}: the folder {shown(path.parent)} does not exist")
            return
        try:
            write_text_atomically(path.expanduser(), comparison_csv(self.report_rows))
        except OSError as exc:
            error.update(f"{shown(path)}: cannot write: {shown(exc.strerror or exc)}")
            return
        error.update(f"exported {len(self.report_rows)} rows to {shown(path)}")


def report_text(rows: list[Comparison]) -> str:
    """The lab 3 report's rows for the pane's state: angles and measured r, one row a line
    (the prediction follows from the angles).

    >>> from rhino.model.report import compare
    >>> report_text([compare((0, 90, -90, 0, 0), (30.0, 0.5, 12.25), (30.1, 0.0, 12.0))])
    '0.0 90.0 -90.0 0.0 0.0 30.0 0.5 12.25'
    """
    return "\n".join(" ".join(repr(float(v)) for v in (*row.angles_deg, *row.measured_cm)) for row in rows)


def report_rows(text: str, arm: Arm) -> list[Comparison]:
    """`report_text`'s inverse, the predictions computed again with `arm` (a bad line is skipped)."""
    rows = []
    for line in text.splitlines():
        try:
            values = [float(v) for v in line.split()]
            angles, measured = tuple(values[:5]), tuple(values[5:8])
            if len(values) != 8:
                continue
            rows.append(compare(angles, measured, arm.fk(angles).position_world_cm))
        except (ValueError, RhinoError):
            continue
    return rows
