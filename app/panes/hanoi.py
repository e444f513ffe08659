"""The Hanoi pane (lab 2): choose the start and destination, run, watch the towers.

The lab's prompt is the two base selectors (the same base twice is refused,
inline). The towers are drawn as they stand: from the simulator's world, or,
on a real robot, from the plan (the moves made so far). The move list marks
the current move. Tower bases are the scene's (computed through IK) until a
file is loaded or a level is taught here at the arm's current counts.

The pane runs nothing itself: Run, Pause, Resume, Stop and Teach post
messages up (`HanoiPane.Run`, ...), and the main screen does the work through
the robot link. The run's states come back down through `show_state()`, on
the UI thread.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from rich.text import Text
from textual import on
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.widgets import Button, DataTable, Input, Label, ProgressBar, Select, Static

from app.panes.base import Pane, PaneLog
from rhino.config import RobotConfig
from rhino.errors import RhinoError
from rhino.model.encoders import JOINT_MOTORS
from rhino.tasks.hanoi import (
    HanoiMove,
    Towers,
    check_request,
    initial_towers,
    solve,
    towers_from_blocks,
)
from rhino.tasks.hanoi_bases import (
    LEVEL_NAMES,
    HanoiPositions,
    TowerBases,
    default_bases,
    load_bases,
    resolve_positions,
    save_bases,
)
from rhino.tasks.hanoi_runner import HanoiRunState

BASE_OPTIONS = [(f"base {n}", n) for n in (1, 2, 3)]
COLUMN_WIDTH = 24
PANE_MAX_BLOCKS = 10
RUN_IS_ON = "a run is on: stop it (or let it finish) first"


def draw_towers(towers: Towers, held: int | None = None, height: int | None = None) -> str:
    """The three towers as text, bottom row on the table.

    >>> print(draw_towers(((2, 1), (), ()), height=2))
          [ 1 ]
         [  2  ]
    ======base 1============base 2============base 3======
    """
    rows = max(height or 0, *(len(t) for t in towers), 1)
    lines = []
    for level in range(rows, 0, -1):
        cells = []
        for tower in towers:
            if len(tower) >= level:
                n = tower[level - 1]
                pad = " " * min(n, 9)
                cells.append(f"[{pad}{n}{pad}]".center(COLUMN_WIDTH - 6))
            else:
                cells.append(" " * (COLUMN_WIDTH - 6))
        lines.append("".join(cells).rstrip())
    lines.append("".join(f"base {i}".center(COLUMN_WIDTH - 6, "=") for i in (1, 2, 3)))
    if held is not None:
        lines.append(f"held by the gripper: block {held}")
    return "\n".join(lines)


class HanoiPane(Vertical, Pane):
    """Start/destination, blocks, Run/Pause/Resume/Stop, progress, towers, moves, bases."""

    @dataclass
    class Run(Message):
        """Start a run: `blocks` from base `start` to base `dest`, at these arm positions."""

        positions: HanoiPositions
        blocks: int
        start: int
        dest: int

    @dataclass
    class Control(Message):
        """Pause, resume or stop the run."""

        action: str  # pause | resume | stop

    @dataclass
    class Teach(Message):
        """Teach the arm's current counts as this base's level (lab 2 step 4)."""

        base: int
        level: int

    def __init__(self, config: RobotConfig, **kwargs) -> None:
        super().__init__(**kwargs)
        self.config = config
        self.bases: TowerBases = default_bases(config.scene)
        self.run_state: HanoiRunState | None = None
        self.plan: tuple[HanoiMove, ...] = ()
        self.sim_towers: Towers | None = None
        self.held_block: int | None = None
        self._marked: int | None = None

    def compose(self) -> ComposeResult:
        yield Label("Tower of Hanoi (lab 2): move the tower from one base to another", classes="section-title")
        with Horizontal(id="hanoi-run-row", classes="inputs"):
            yield Label("from", classes="field-label")
            yield Select(BASE_OPTIONS, value=self.config.scene.tower_start_base, allow_blank=False,
                         id="hanoi-from", classes="base-select")
            yield Label("to", classes="field-label")
            yield Select(BASE_OPTIONS, value=3 if self.config.scene.tower_start_base != 3 else 1,
                         allow_blank=False, id="hanoi-to", classes="base-select")
            yield Label("blocks", classes="field-label")
            yield Input(str(self.config.scene.tower_block_count), id="hanoi-blocks", classes="angle")
            yield Button("Run", id="hanoi-run", variant="primary")
            yield Button("Pause", id="hanoi-pause")
            yield Button("Resume", id="hanoi-resume")
            yield Button("Stop", id="hanoi-stop", variant="error")
        yield Static("", id="hanoi-message", classes="error")
        yield Static("idle", id="hanoi-status")
        yield ProgressBar(total=1, id="hanoi-progress", show_eta=False)  # determinate: no idle animation
        with Horizontal(id="hanoi-body"):
            yield Static("", id="hanoi-towers", markup=False)
            yield DataTable(id="hanoi-moves", cursor_type="row", zebra_stripes=True)
        with Horizontal(id="hanoi-bases-row", classes="inputs"):
            yield Label("bases", classes="field-label")
            yield Input("", placeholder="bases file (TOML)", id="hanoi-bases-path", classes="path")
            yield Button("Load", id="hanoi-load")
            yield Button("Save", id="hanoi-save")
            yield Select(BASE_OPTIONS, value=1, allow_blank=False, id="hanoi-teach-base", classes="base-select")
            yield Select([(name, i) for i, name in enumerate(LEVEL_NAMES, start=1)], value=1,
                         allow_blank=False, id="hanoi-teach-level", classes="base-select")
            yield Button("Teach here", id="hanoi-teach")
        yield Static(self._bases_text(), id="hanoi-bases")

    def on_mount(self) -> None:
        table = self.query_one("#hanoi-moves", DataTable)
        table.add_column("#", key="n", width=5)
        table.add_column("move", key="move")
        self._preview()

    # -------------------------------------------------- attributes down
    def show_snapshot(self, snap) -> None:
        truth = snap.truth
        if truth is None:
            if self.sim_towers is not None:  # now on a real robot: the plan shows the towers
                self.sim_towers = self.held_block = None
                self._show_towers()
            return
        scene = self.config.scene
        towers, _ = towers_from_blocks(truth.blocks, scene.tower_bases_world_cm, scene.base_tolerance_cm)
        held = next((b.lab_number for b in truth.blocks if b.held), None)
        if (towers, held) != (self.sim_towers, self.held_block):
            self.sim_towers, self.held_block = towers, held
            self._show_towers()

    def show_run(self, plan: tuple[HanoiMove, ...], state: HanoiRunState) -> None:
        """A run has started: its moves and first state."""
        self.show_message("")
        self.plan = plan
        self.run_state = state
        self._show_plan()

    def show_state(self, state: HanoiRunState) -> None:
        """A runner state, on the UI thread."""
        if not self.is_mounted:
            return
        self.run_state = state
        prefix = "" if state.message.startswith(state.state) else f"{state.state}: "
        self.query_one("#hanoi-status", Static).update(prefix + state.message)
        self.query_one("#hanoi-progress", ProgressBar).update(total=state.total, progress=state.moves_done)
        self._mark_current()
        self._show_towers()
        if state.state == "failed":
            self.show_message(state.message)

    # -------------------------------------------------- replay (issue 15): the recorded runs
    def show_recorded_run(self, listing, state: HanoiRunState) -> None:
        """A recorded run (`/rhino/run_listing`): the choice it was started with, its moves."""
        with self.prevent(Select.Changed, Input.Changed):  # no preview over the recorded run
            self.query_one("#hanoi-from", Select).value = listing.start_base
            self.query_one("#hanoi-to", Select).value = listing.destination_base
            self.query_one("#hanoi-blocks", Input).value = str(listing.block_count)
        self.show_run(solve(listing.block_count, listing.start_base, listing.destination_base), state)

    def reset_recorded_run(self) -> None:
        """A replay went back before any run: the pane as it opened."""
        self.query_one("#hanoi-status", Static).update("idle")
        self.query_one("#hanoi-progress", ProgressBar).update(total=1, progress=0)
        with self.prevent(Select.Changed, Input.Changed):
            self.query_one("#hanoi-from", Select).value = self.config.scene.tower_start_base
            self.query_one("#hanoi-to", Select).value = 3 if self.config.scene.tower_start_base != 3 else 1
            self.query_one("#hanoi-blocks", Input).value = str(self.config.scene.tower_block_count)
        self._preview()

    def show_message(self, text: str) -> None:
        self.query_one("#hanoi-message", Static).update(text)

    def _show_towers(self) -> None:
        if self.sim_towers is not None:
            towers, source = self.sim_towers, "as the simulator's world has them"
        elif self.run_state is not None:
            towers, source = self.run_state.towers, "from the plan (moves made so far)"
        else:
            start, n = self._choice_or_default()
            towers, source = initial_towers(n, start), "from the plan (before the first move)"
        n = sum(map(len, towers)) + (self.held_block is not None)
        text = draw_towers(towers, self.held_block, height=n) + f"\n({source})"
        # A rich Text keeps the leading spaces that place each block over its base.
        self.query_one("#hanoi-towers", Static).update(Text(text, no_wrap=True))

    def _show_plan(self) -> None:
        table = self.query_one("#hanoi-moves", DataTable)
        table.clear()
        self._marked = None
        for move in self.plan:
            table.add_row(str(move.number), move.describe().split(": ", 1)[1], key=str(move.number))
        self._mark_current()
        self._show_towers()

    def _mark_current(self) -> None:
        """▶ on the move running (or next, when paused); only the rows that change are touched."""
        table = self.query_one("#hanoi-moves", DataTable)
        state = self.run_state
        current = state.moves_done + 1 if state is not None and not state.finished else None
        if current is not None and current > len(self.plan):
            current = None  # all moves made: soft home
        if current == self._marked:
            return
        if self._marked is not None and self._marked <= table.row_count:
            table.update_cell(str(self._marked), "n", str(self._marked))
        if current is not None:
            table.update_cell(str(current), "n", f"▶{current}")
            table.move_cursor(row=current - 1)
        self._marked = current

    def _bases_text(self) -> str:
        kinds = ", ".join(
            f"base {i}: {'taught' if hasattr(b, 'levels') else f'({b.x_cm:g}, {b.y_cm:g}) cm'}"
            for i, b in enumerate(self.bases.bases, start=1))
        return f"tower bases ({self.bases.source}): {kinds}"

    # -------------------------------------------------- the lab's prompt
    def _choice_or_default(self) -> tuple[int, int]:
        try:
            n = int(self.query_one("#hanoi-blocks", Input).value)
        except ValueError:
            n = 3
        return int(self.query_one("#hanoi-from", Select).value), max(1, min(n, 20))

    def read_request(self) -> tuple[int, int, int]:
        """(blocks, start, destination), or RhinoError/ValueError with what is wrong."""
        start = self.query_one("#hanoi-from", Select).value
        dest = self.query_one("#hanoi-to", Select).value
        text = self.query_one("#hanoi-blocks", Input).value.strip()
        try:
            n = int(text)
        except ValueError:
            raise ValueError(f"blocks: '{text}' is not a whole number (expected 1 or more, e.g. 3)") from None
        check_request(n, int(start), int(dest))
        if n > PANE_MAX_BLOCKS:
            raise ValueError(f"blocks: the pane lists at most {PANE_MAX_BLOCKS} blocks' moves "
                             f"({2**PANE_MAX_BLOCKS - 1}); for {n} use `rhino-lab hanoi --blocks {n}`")
        return n, int(start), int(dest)

    @on(Select.Changed)
    def _choice_changed(self, event: Select.Changed) -> None:
        if event.select.id in ("hanoi-from", "hanoi-to") and (self.run_state is None or self.run_state.finished):
            self._preview()

    @on(Input.Changed, "#hanoi-blocks")
    def _blocks_changed(self) -> None:
        if self.run_state is None or self.run_state.finished:
            self._preview()

    def _preview(self) -> None:
        """The plan for the current choice, or the reason there is none (inline)."""
        try:
            n, start, dest = self.read_request()
        except (RhinoError, ValueError) as exc:
            self.show_message(str(exc))
            self.plan = ()
        else:
            self.show_message("")
            self.plan = solve(n, start, dest)
        self.run_state = None
        self._show_plan()

    # -------------------------------------------------- buttons
    @property
    def running(self) -> bool:
        return self.run_state is not None and not self.run_state.finished

    @on(Button.Pressed, "#hanoi-run")
    def run(self) -> None:
        if self.running:
            self.show_message(RUN_IS_ON)
            return
        try:
            n, start, dest = self.read_request()
            problem = self._sim_tower_problem(n, start)
            if problem:
                raise ValueError(problem)
            positions = resolve_positions(self.bases, self.config, n)
        except (RhinoError, ValueError) as exc:
            self.show_message(f"not started: {exc}")
            return
        self.post_message(self.Run(positions, n, start, dest))

    def _sim_tower_problem(self, n: int, start: int) -> str:
        if self.sim_towers is None:
            return ""
        where = [i for i, t in enumerate(self.sim_towers, start=1) if t]
        if self.sim_towers[start - 1] == tuple(range(n, 0, -1)) and where == [start]:
            return ""
        stands = "; ".join(f"base {i}: {len(self.sim_towers[i - 1])} blocks" for i in where) or "nowhere"
        return (f"the simulator's tower is not {n} blocks at base {start} (it stands at {stands}): "
                "choose the base and block count it has")

    @on(Button.Pressed, "#hanoi-pause")
    def pause(self) -> None:
        self.post_message(self.Control("pause"))

    @on(Button.Pressed, "#hanoi-resume")
    def resume(self) -> None:
        self.post_message(self.Control("resume"))

    @on(Button.Pressed, "#hanoi-stop")
    def stop(self) -> None:
        self.post_message(self.Control("stop"))

    @on(Button.Pressed, "#hanoi-load")
    def load(self) -> None:
        path = Path(self.query_one("#hanoi-bases-path", Input).value.strip()).expanduser()
        try:
            self.bases = load_bases(path)
        except RhinoError as exc:
            self.show_message(f"{exc}. The bases are unchanged.")
            return
        self.show_message("")
        self.query_one("#hanoi-bases", Static).update(self._bases_text())
        self.post_message(PaneLog(f"hanoi: tower bases loaded from {path}"))

    @on(Button.Pressed, "#hanoi-save")
    def save(self) -> None:
        text = self.query_one("#hanoi-bases-path", Input).value.strip()
        if not text:
            self.show_message("save: type a file name for the bases first")
            return
        try:
            save_bases(self.bases, Path(text).expanduser())
        except RhinoError as exc:
            self.show_message(str(exc))
            return
        self.show_message("")
        self.notify(f"tower bases saved: {text}")

    @on(Button.Pressed, "#hanoi-teach")
    def teach(self) -> None:
        """Lab 2 step 4: ask for the arm's counts now to become this base's level."""
        base = int(self.query_one("#hanoi-teach-base", Select).value)
        level = int(self.query_one("#hanoi-teach-level", Select).value)
        self.post_message(self.Teach(base, level))

    def teach_at(self, base: int, level: int, arm_counts: dict[str, int]) -> None:
        """The answer to `Teach`: the arm's counts (all motors)."""
        counts = {m: arm_counts[m] for m in JOINT_MOTORS}
        self.bases = self.bases.with_taught(base, level, counts)
        self.bases = TowerBases(self.bases.bases, self.bases.pitch_deg, self.bases.roll_deg, "taught here")
        self.show_message("")
        self.query_one("#hanoi-bases", Static).update(self._bases_text())
        self.post_message(PaneLog(f"hanoi: taught base {base} {LEVEL_NAMES[level - 1]}: "
                                  + " ".join(f"{m}={n}" for m, n in counts.items())))
