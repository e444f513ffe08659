"""The Kinematics pane (labs 3 and 4): FK from five angles, IK from a point.

Nothing here moves the arm itself: Move posts `MoveToAngles` up to the app,
which sends it through the controller layer (where joint limits are enforced).
The FK panel and the angle fields are in app/panes/kinematics_fk.py.
"""

from __future__ import annotations

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.widgets import Button, DataTable, Input, Label, Static

from app.panes.base import Pane
from app.panes.kinematics_fk import (
    FK_DEFAULTS,
    AngleInput,
    FKMatrices,
    FKPanel,
    MoveToAngles,
    parse_number,
    report_rows,
    report_text,
)
from app.safe_text import recorded_line, shown
from rhino.errors import RhinoError
from rhino.model.arm import Arm
from rhino.topics.messages import PaneState

IK_FIELDS = (("x", "x (cm)", "30"), ("y", "y (cm)", "11"), ("z", "z (cm)", "5"),
             ("pitch", "pitch (deg)", "0"), ("roll", "roll (deg)", "0"))
# What the pane records of its own (`/app/pane_state`), so a replay shows it: every field as
# typed (with its default), and the texts that the fields alone do not give (what Move,
# Add and Export said).
STATE_KEY = "kinematics"
STATE_INPUTS = (
    *((f"fk-t{i}", d) for i, d in enumerate(FK_DEFAULTS, start=1)),
    ("fk-rx", ""), ("fk-ry", ""), ("fk-rz", ""), ("fk-csv-path", "lab3-report.csv"),
    *((f"ik-{key}", d) for key, _, d in IK_FIELDS),
)
STATE_TEXTS = ("fk-error", "fk-report-error", "ik-error")


class IKPanel(Vertical):
    """A world point with pitch and roll in; every solution out, front elbow-up marked.

    Any row can be chosen (arrows or a click); Move sends the chosen one, and
    its encoder counts are shown under the table. Move is disabled while there
    is no solution.
    """

    PREFERRED = "front elbow-up"

    def __init__(self, arm: Arm, **kwargs) -> None:
        super().__init__(**kwargs)
        self.arm = arm
        self.solutions: list[tuple[float, ...]] = []
        self.labels: list[str] = []
        # The solution the student chose (its label): kept while the target is edited.
        self.chosen_label = self.PREFERRED

    def compose(self) -> ComposeResult:
        yield Label("Inverse kinematics: world x, y, z (cm), pitch, roll (deg)", classes="section-title")
        with Horizontal(classes="inputs"):
            for key, name, default in IK_FIELDS:
                yield AngleInput(default, placeholder=name, id=f"ik-{key}", classes="angle")
            yield Button("Move", id="ik-move", variant="primary")
        yield Static("", id="ik-error", classes="error")
        # No cell padding: each cell brings its own leading space, so the table fits 76 columns.
        yield DataTable(id="ik-solutions", cursor_type="row", cell_padding=0)
        yield Static("", id="ik-counts")

    def on_mount(self) -> None:
        table = self.query_one("#ik-solutions", DataTable)
        table.add_columns("  ", " solution", *(f" {'θ' + str(i):>7}" for i in range(1, 6)), " limits")
        self.recompute()

    @on(Input.Changed, ".angle")
    def _changed(self, event: Input.Changed) -> None:
        if event.input.id and event.input.id.startswith("ik-"):
            self.recompute()

    def read_target(self) -> tuple[float, ...]:
        values = []
        for key, name, _ in IK_FIELDS:
            bounds = (-90.0, 270.0) if key == "pitch" else None
            values.append(parse_number(self.query_one(f"#ik-{key}", Input).value, name.split()[0], bounds))
        return tuple(values)

    def recompute(self) -> None:
        error = self.query_one("#ik-error", Static)
        table = self.query_one("#ik-solutions", DataTable)
        table.clear()
        self.solutions, self.labels = [], []
        try:
            target = self.read_target()
            solutions = self.arm.ik_all(*target)
        except (ValueError, RhinoError) as exc:
            error.update(shown(exc))  # it quotes what was typed
            self._show_chosen(None)
            return
        for s in solutions:
            problems = self.arm.limit_problems(s.angles_deg)
            table.add_row(
                " ★" if s.label == self.PREFERRED else "",
                f" {s.label}",
                *(f" {a:7.2f}" for a in s.angles_deg),
                " ok" if not problems else " beyond " + " ".join(
                    p.split(" = ")[0].replace("theta", "θ") for p in problems),
            )
            self.solutions.append(s.angles_deg)
            self.labels.append(s.label)
        if not self.solutions:
            error.update("no solution for this point: the arm cannot reach it at this pitch")
            self._show_chosen(None)
            return
        for wanted in (self.chosen_label, self.PREFERRED):
            if wanted in self.labels:
                row = self.labels.index(wanted)
                break
        else:
            row = 0
        table.move_cursor(row=row, animate=False)
        self._show_chosen(row)

    def chosen_row(self) -> int | None:
        """The row the cursor is on, or None when there is no solution."""
        if not self.solutions:
            return None
        return min(max(0, self.query_one("#ik-solutions", DataTable).cursor_row), len(self.solutions) - 1)

    def _show_chosen(self, row: int | None) -> None:
        """Move enabled only with a solution; the chosen one's counts and limit problems shown."""
        self.query_one("#ik-move", Button).disabled = row is None
        counts = self.query_one("#ik-counts", Static)
        if row is None:
            counts.update("")
            return
        angles, label = self.solutions[row], self.labels[row]
        problems = self.arm.limit_problems(angles)
        counts.update(f"{label}: encoders " + "  ".join(f"{m}={n}" for m, n in self.arm.counts(angles).items()))
        self.query_one("#ik-error", Static).update(
            f"{label} is outside the joint limits: " + "; ".join(problems) if problems else "")

    @on(DataTable.RowHighlighted, "#ik-solutions")
    def _highlighted(self, event: DataTable.RowHighlighted) -> None:
        if 0 <= event.cursor_row < len(self.labels):
            self.chosen_label = self.labels[event.cursor_row]
            self._show_chosen(event.cursor_row)

    @on(Button.Pressed, "#ik-move")
    def _move(self) -> None:
        row = self.chosen_row()
        if row is None:
            self.app.bell()
            return
        angles = self.solutions[row]
        problems = self.arm.limit_problems(angles)
        if problems:
            self.query_one("#ik-error", Static).update("not sent: " + "; ".join(problems))
            return
        self.post_message(MoveToAngles(angles, "ik"))
        self.query_one("#ik-error", Static).update(
            f"sent: move to {self.labels[row]} θ = (" + ", ".join(f"{a:.2f}" for a in angles) + ")"
        )


class ModelSummary(Static):
    """The active robot model: DH table, limits, encoders."""

    def __init__(self, arm: Arm, **kwargs) -> None:
        super().__init__(**kwargs)
        self.arm = arm

    def render(self) -> str:
        cfg = self.arm.config
        lines = [f"{cfg.name} ({cfg.source})", "DH: A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)",
                 " i    a cm  alpha    d cm  limits deg"]
        limits = cfg.limits_deg or [None] * cfg.dh.dof
        for i, (row, lim) in enumerate(zip(cfg.dh.rows, limits, strict=True), start=1):
            lim_text = f"[{lim[0]:g}, {lim[1]:g}]" if lim else "lab ranges"
            lines.append(f"{i:2} {row.a_cm:7.2f} {row.alpha_deg:6.0f} {row.d_cm:7.2f}  {lim_text}")
        lines.append("motor  drives        counts/deg")
        for m in cfg.motors.values():
            lines.append(f"  {m.letter}    {m.drives:13} {m.counts_per_deg:g}")
        lines.append("hard home theta = (" + ", ".join(f"{a:g}" for a in cfg.home_deg) + ") deg")
        lines.append("base at world (" + ", ".join(f"{v:g}" for v in cfg.base_origin_cm) + ") cm")
        # Names from --robot FILE, and the limits' brackets: nothing here is markup.
        return "\n".join(shown(line) for line in lines)


class KinematicsPane(Vertical, Pane):
    # Priority: the focus moves when the app reads the tab, not when the field it leaves has
    # worked through its queue, so a burst of keys (typed ahead, or a paste that arrives as
    # keys) lands each number in its own field.
    BINDINGS = [
        Binding("tab", "app.focus_next", "Next field", show=False, priority=True),
        Binding("shift+tab", "app.focus_previous", "Previous field", show=False, priority=True),
    ]

    def __init__(self, arm: Arm, **kwargs) -> None:
        super().__init__(**kwargs)
        self.arm = arm

    def compose(self) -> ComposeResult:
        with Horizontal(id="kinematics-columns"):
            with VerticalScroll(id="kinematics-left"):
                yield FKPanel(self.arm, id="fk-panel")
                yield IKPanel(self.arm, id="ik-panel")
            with VerticalScroll(id="kinematics-right"):
                yield Static("", id="fk-matrices", classes="matrices")
                yield ModelSummary(self.arm, id="model-summary")

    def on_fkmatrices(self, message: FKMatrices) -> None:
        self.query_one("#fk-matrices", Static).update(message.text)

    # -------------------------------------------------- its state, recorded and restored (issue 15)
    # After the panels' own handlers (the messages bubble up from them): the state as shown.
    @on(Input.Changed)
    @on(Button.Pressed)
    @on(DataTable.RowHighlighted, "#ik-solutions")
    def _shown_state_changed(self) -> None:
        self.state_changed()

    def shown_states(self) -> tuple[PaneState, ...]:
        fields = [(wid, self.query_one(f"#{wid}", Input).value) for wid, _ in STATE_INPUTS]
        fields.append(("ik-chosen", self.query_one(IKPanel).chosen_label))
        fields += [(wid, str(self.query_one(f"#{wid}", Static).content)) for wid in STATE_TEXTS]
        fields.append(("fk-report", report_text(self.query_one(FKPanel).report_rows)))
        return (PaneState(STATE_KEY, tuple(fields)),)

    def restore_state(self, state: PaneState) -> None:
        """The fields as recorded (empty: the defaults), the results from them, then the
        recorded texts over the computed ones."""
        if state.pane != STATE_KEY:
            return
        fk, ik = self.query_one(FKPanel), self.query_one(IKPanel)
        with self.prevent(Input.Changed, DataTable.RowHighlighted):
            for wid, default in STATE_INPUTS:
                self.query_one(f"#{wid}", Input).value = state.get(wid, default)
            ik.chosen_label = state.get("ik-chosen", IKPanel.PREFERRED)
            fk.recompute()
            ik.recompute()
            fk.show_report(report_rows(state.get("fk-report"), self.arm))
        for wid in STATE_TEXTS:
            if wid in state:
                self.query_one(f"#{wid}", Static).update(recorded_line(state.get(wid)))
            elif wid == "fk-report-error":
                self.query_one(f"#{wid}", Static).update("")
