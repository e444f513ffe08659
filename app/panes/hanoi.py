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

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.widgets import Button, DataTable, Input, Label, Select, Static

from app import keymap
from app.panes.base import Pane, PaneLog
from app.panes.hanoi_art import TowersArt, describe_towers, move_text
from app.panes.pendant import PendantRequest
from app.safe_text import recorded_line, shown
from app.widgets.field import Field
from app.widgets.progress import SteadyProgressBar
from rhino.config import RobotConfig
from rhino.errors import RhinoError
from rhino.model.encoders import JOINT_MOTORS
from rhino.tasks.hanoi import (
    HanoiMove,
    Towers,
    check_request,
    initial_towers,
    solve,
    solve_from,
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
from rhino.text import visible
from rhino.topics.messages import PaneState

BASE_OPTIONS = [(f"base {n}", n) for n in (1, 2, 3)]
PANE_MAX_BLOCKS = 10
RUN_IS_ON = "a run is on: stop it (or let it finish) first"
STATE_KEY = "hanoi"  # its `/app/pane_state`: the message under the buttons


class HanoiPane(Vertical, Pane):
    """Start/destination, blocks, Run/Pause/Resume/Stop, progress, towers, moves, bases."""

    # H hard homes here as on the pendant (a student re-zeroes before a run), or says why not.
    BINDINGS = [Binding(keymap.HARD_HOME_KEY, "hard_home", "Hard home")]

    @dataclass
    class Run(Message):
        """Start a run: `blocks` from base `start` to base `dest`, at these arm positions."""

        positions: HanoiPositions
        blocks: int
        start: int
        dest: int
        towers: Towers | None = None  # start from the blocks as they stand (the simulator's)

    @dataclass
    class ResetScene(Message):
        """Restack the simulator's tower: `blocks` blocks at base `start` (simulator only)."""

        start: int
        blocks: int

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
        self.astray: tuple[int, ...] = ()  # tower blocks at no base (held, or set down astray)
        self._run_note = ""  # how the run about to start begins, shown once it has
        self._marked: int | None = None
        self._path_message = False  # the message is Load's or Save's, about the file name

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
            yield Field(str(self.config.scene.tower_block_count), id="hanoi-blocks", classes="angle")
            yield Button("Run", id="hanoi-run", variant="primary")
            yield Button("Pause", id="hanoi-pause")
            yield Button("Resume", id="hanoi-resume")
            yield Button("Stop", id="hanoi-stop", variant="error")
            yield Button("Reset scene", id="hanoi-reset")
        yield Static("", id="hanoi-message", classes="error")
        yield Static("idle", id="hanoi-status")
        yield SteadyProgressBar(total=1, id="hanoi-progress", show_eta=False)  # determinate: no idle animation
        with Horizontal(id="hanoi-body"):
            yield TowersArt(id="hanoi-towers")
            yield DataTable(id="hanoi-moves", cursor_type="row", zebra_stripes=True)
        with Horizontal(id="hanoi-bases-row", classes="inputs"):
            yield Label("bases", classes="field-label")
            yield Field("", placeholder="bases file (TOML)", id="hanoi-bases-path", classes="path")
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
                self.astray = ()
                self._show_towers()
            return
        scene = self.config.scene
        towers, self.astray = towers_from_blocks(truth.blocks, scene.tower_bases_world_cm, scene.base_tolerance_cm)
        held = next((b.lab_number for b in truth.blocks if b.held), None)
        if (towers, held) != (self.sim_towers, self.held_block):
            self.sim_towers, self.held_block = towers, held
            self._show_towers()

    def show_run(self, plan: tuple[HanoiMove, ...], state: HanoiRunState) -> None:
        """A run has started: its moves and first state."""
        self.show_message(self._run_note)
        self._run_note = ""
        self.plan = plan
        self.run_state = state
        self._show_plan()

    def show_state(self, state: HanoiRunState) -> None:
        """A runner state, on the UI thread."""
        if not self.is_mounted:
            return
        self.run_state = state
        prefix = "" if state.message.startswith(state.state) else f"{state.state}: "
        # A failure quotes the controller; a replay's state comes from the file.
        self.query_one("#hanoi-status", Static).update(shown(prefix + state.message))
        self.query_one("#hanoi-progress", SteadyProgressBar).update(total=state.total, progress=state.moves_done)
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
        self.query_one("#hanoi-progress", SteadyProgressBar).update(total=1, progress=0)
        with self.prevent(Select.Changed, Input.Changed):
            self.query_one("#hanoi-from", Select).value = self.config.scene.tower_start_base
            self.query_one("#hanoi-to", Select).value = 3 if self.config.scene.tower_start_base != 3 else 1
            self.query_one("#hanoi-blocks", Input).value = str(self.config.scene.tower_block_count)
        self._preview()

    def show_message(self, text: str, about_path: bool = False) -> None:
        """Plain text under the buttons (a file's reason may hold "[/]": shown, never read as markup)."""
        self._path_message = about_path
        self.query_one("#hanoi-message", Static).update(shown(text))
        self.state_changed()  # recorded (`/app/pane_state`): a refusal is shown only here

    def _choice(self) -> tuple[tuple[str, str], ...]:
        """The from / to / blocks fields as shown (text)."""
        return (("from", str(self.query_one("#hanoi-from", Select).value)),
                ("to", str(self.query_one("#hanoi-to", Select).value)),
                ("blocks", self.query_one("#hanoi-blocks", Input).value))

    def shown_states(self) -> tuple[PaneState, ...]:
        message = str(self.query_one("#hanoi-message", Static).content)
        return (PaneState(STATE_KEY, (*self._choice(), ("message", message))),)

    def restore_state(self, state: PaneState) -> None:
        if state.pane != STATE_KEY:
            return
        choice = tuple((key, state.get(key)) for key, _ in self._choice())
        if all(value for _, value in choice) and choice != self._choice():
            # The fields as the session had them; idle, the plan they gave (as their edit did live).
            values = dict(choice)
            with self.prevent(Select.Changed, Input.Changed):
                for key in ("from", "to"):
                    if values[key].isdigit():
                        self.query_one(f"#hanoi-{key}", Select).value = int(values[key])
                self.query_one("#hanoi-blocks", Input).value = values["blocks"]
            if not self.running:
                self._preview()
        self.query_one("#hanoi-message", Static).update(recorded_line(state.get("message")))

    def refuse(self, text: str, about_path: bool = False) -> None:
        """A refusal: shown (wrapped) under the buttons and written to the Log pane."""
        self.show_message(text, about_path)
        self.post_message(PaneLog(f"[yellow]hanoi: {shown(text)}[/]"))

    def _show_towers(self) -> None:
        if self.sim_towers is not None:
            towers, source = self.sim_towers, "as the simulator's world has them"
        elif self.run_state is not None:
            towers, source = self.run_state.towers, "from the plan (moves made so far)"
        else:
            start, n = self._choice_or_default()
            towers, source = initial_towers(n, start), "from the plan (before the first move)"
        self.query_one("#hanoi-towers", TowersArt).show(towers, self.held_block, source)

    def _show_plan(self) -> None:
        table = self.query_one("#hanoi-moves", DataTable)
        table.clear()
        self._marked = None
        for move in self.plan:
            table.add_row(str(move.number), move_text(move), key=str(move.number))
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
        return f"tower bases ({shown(self.bases.source)}): {kinds}"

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
        if event.select.id in ("hanoi-from", "hanoi-to"):
            if self.run_state is None or self.run_state.finished:
                self._preview()
            self.state_changed()  # recorded: a replay shows the fields as they were

    @on(Input.Changed, "#hanoi-blocks")
    def _blocks_changed(self) -> None:
        if self.run_state is None or self.run_state.finished:
            self._preview()
        self.state_changed()

    @on(Input.Changed, "#hanoi-bases-path")
    def _path_changed(self) -> None:
        """Load's or Save's error is about the file name as it was: gone once it is edited."""
        if self._path_message:
            self.show_message("")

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

    def action_hard_home(self) -> None:
        """H: the pendant's hard home (to the limit switches, counts zeroed); never under a run."""
        if self.running:
            self.refuse(f"hard home: {RUN_IS_ON}")
            return
        self.show_message("hard home: to the limit switches, counts zeroed (the pendant shows it)")
        self.post_message(PendantRequest("hard_home"))

    @on(Button.Pressed, "#hanoi-run")
    def run(self) -> None:
        """Run the chosen tower; on the simulator, from the blocks as they stand when they
        are not that tower (after a stopped run), or say why not and the way out."""
        if self.running:
            self.refuse(RUN_IS_ON)
            return
        towers: Towers | None = None
        try:
            n, start, dest = self.read_request()
            towers = self._sim_start(n, start, dest)
            if towers is not None:
                n = sum(map(len, towers))
            positions = resolve_positions(self.bases, self.config, n)
        except (RhinoError, ValueError) as exc:
            self.refuse(f"not started: {exc}")
            return
        self._run_note = "" if towers is None else (
            f"from the towers as they stand ({describe_towers(towers)}), not a fresh tower at base {start}")
        self.post_message(self.Run(positions, n, start, dest, towers))

    def _sim_start(self, n: int, start: int, dest: int) -> Towers | None:
        """None: the simulator's world is the chosen tower (or there is no simulator). Else the
        towers to start from, or ValueError saying why they cannot be and what to do."""
        if self.sim_towers is None or self.sim_towers == initial_towers(n, start):
            if not self.astray:
                return None
        reset = "press Reset scene to restack the tower (or move the blocks with the pendant)"
        if self.astray:
            where = (f"block {self.held_block} is held by the gripper" if self.astray == (self.held_block,)
                     else f"block{'s' if len(self.astray) > 1 else ''} "
                          f"{', '.join(map(str, self.astray))} at no base")
            raise ValueError(f"{where}, so the run cannot start from the towers as they stand: {reset}")
        try:
            moves = solve_from(self.sim_towers, dest)
        except RhinoError as exc:
            raise ValueError(f"{exc}: {reset}") from None
        if not moves:
            raise ValueError(f"the tower already stands at base {dest}: choose another destination, "
                             f"or {reset}")
        return self.sim_towers

    @on(Button.Pressed, "#hanoi-pause")
    def pause(self) -> None:
        self.post_message(self.Control("pause"))

    @on(Button.Pressed, "#hanoi-resume")
    def resume(self) -> None:
        self.post_message(self.Control("resume"))

    @on(Button.Pressed, "#hanoi-stop")
    def stop(self) -> None:
        self.post_message(self.Control("stop"))

    @on(Button.Pressed, "#hanoi-reset")
    def reset_scene(self) -> None:
        """Restack the simulator's tower at the chosen start base, with the chosen block count."""
        if self.running:
            self.refuse(f"reset scene: {RUN_IS_ON}")
            return
        start, _ = self._choice_or_default()
        text = self.query_one("#hanoi-blocks", Input).value.strip()
        try:
            n = int(text)
            check_request(n, start, 1 + start % 3)
            if n > PANE_MAX_BLOCKS:
                raise ValueError(f"at most {PANE_MAX_BLOCKS} blocks here")
        except (RhinoError, ValueError):
            self.refuse(f"reset scene: blocks '{visible(text, 40)}' is not a block count from 1 to {PANE_MAX_BLOCKS}; "
                        "nothing changed")
            return
        self.post_message(self.ResetScene(start, n))

    def scene_was_reset(self, start: int, blocks: int) -> None:
        """The answer to `ResetScene` when it was done: the plan from the fresh tower."""
        self._preview()
        self.show_message(f"scene reset: {blocks} blocks at base {start}")

    @on(Button.Pressed, "#hanoi-load")
    def load(self) -> None:
        path = Path(self.query_one("#hanoi-bases-path", Input).value.strip()).expanduser()
        try:
            self.bases = load_bases(path)
        except RhinoError as exc:
            self.refuse(f"{exc}. The bases are unchanged.", about_path=True)
            return
        self.show_message("")
        self.query_one("#hanoi-bases", Static).update(self._bases_text())
        self.post_message(PaneLog(f"hanoi: tower bases loaded from {shown(path)}"))

    @on(Button.Pressed, "#hanoi-save")
    def save(self) -> None:
        text = self.query_one("#hanoi-bases-path", Input).value.strip()
        if not text:
            self.refuse("save: type a file name for the bases first", about_path=True)
            return
        try:
            save_bases(self.bases, Path(text).expanduser())
        except RhinoError as exc:
            self.refuse(str(exc), about_path=True)
            return
        self.show_message("")
        self.notify(f"tower bases saved: {shown(text)}")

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
