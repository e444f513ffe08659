"""The Pendant pane (lab 1): readouts, keyboard jogging, learn mode and programs.

The pane holds no robot: it posts requests up (`PendantRequest`) and the main
screen sends them to the robot service. Snapshots come down as the `snapshot`
attribute; each readout widget shows one piece of it.
"""

from __future__ import annotations

from dataclasses import dataclass

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.reactive import reactive
from textual.widgets import DataTable, Static

from app import keymap
from app.panes.base import Pane
from app.safe_text import recorded_line, shown, shown_name, shown_text
from app.widgets.arm_view import ArmScene, ArmView, BlockDrawing
from app.widgets.progress import SteadyProgressBar
from app.widgets.step_window import StepWindowTable
from rhino.config import MOTOR_LETTERS
from rhino.model.arm import Arm, WorldPose
from rhino.tasks.player import PlayerState
from rhino.tasks.program import Program
from rhino.tasks.service import RobotSnapshot
from rhino.text import NAME_MAX_CHARS
from rhino.topics.messages import PaneState

NORMAL_JOG_COUNTS = 10
SLOW_JOG_COUNTS = 1
CARTESIAN_STEP_CM = (1.0, 0.2)  # normal, slow
PITCH_STEP_DEG = (5.0, 1.0)
STATE_KEY = "pendant"  # its `/app/pane_state`: the jog step, learn mode, the Cartesian jog's message


@dataclass
class PendantRequest(Message):
    """Something the user asked of the robot: `action` and its arguments."""

    action: str  # jog | grip | ungrip | hard_home | soft_home | cartesian | store | play | ...
    motor: str = ""
    counts: int = 0
    axis: str = ""
    amount: float = 0.0

    def describe(self) -> str:
        """In words, for the recording.

        >>> PendantRequest("jog", motor="F", counts=-10).describe(), PendantRequest("soft_home").describe()
        ('jog F -10', 'soft home')
        """
        if self.action == "jog":
            return f"jog {self.motor} {self.counts:+d}"
        if self.action == "cartesian":
            return f"cartesian {self.axis} {self.amount:+g}"
        return self.action.replace("_", " ")


class MotorTable(DataTable):
    """Motors A-F: counts, target, state, limit switch."""

    snapshot: reactive[RobotSnapshot | None] = reactive(None, always_update=True)

    def __init__(self, arm: Arm, **kwargs) -> None:
        super().__init__(cursor_type="none", zebra_stripes=True, **kwargs)
        self.arm = arm
        self.can_focus = False
        self._shown: dict[str, tuple[str, ...]] = {}

    def on_mount(self) -> None:
        self.add_column("motor", key="motor")
        self.add_column("drives", key="drives")
        self.add_column("counts", key="counts", width=7)
        self.add_column("target", key="target", width=7)
        self.add_column("state", key="state", width=8)
        self.add_column("home sw", key="limit", width=8)
        cfg = self.arm.config
        for m in MOTOR_LETTERS:
            drives = "gripper" if m == cfg.gripper.motor else cfg.motors[m].drives if m in cfg.motors else ""
            self.add_row(m, shown_text(drives, NAME_MAX_CHARS), "-", "-", "-", "-", key=m)  # from --robot FILE

    def watch_snapshot(self, snap: RobotSnapshot | None) -> None:
        if snap is None or not self.is_mounted:
            return
        s = snap.status
        g = self.arm.config.gripper
        for m in MOTOR_LETTERS:
            state = "stalled" if m in s.stalled else "moving" if m in s.moving else "idle"
            if m == g.motor and state == "idle":
                state = gripper_state(s.counts[m], g.open_counts, g.closed_counts)
            switch = s.limit_switches.get(m)
            row = (
                str(s.counts[m]),
                str(snap.targets.get(m, s.counts[m])),
                state,
                "-" if switch is None else ("pressed" if switch else "free"),
            )
            if self._shown.get(m) == row:
                continue  # redraw only what changed
            self._shown[m] = row
            for key, value in zip(("counts", "target", "state", "limit"), row, strict=True):
                self.update_cell(m, key, value)


def gripper_state(counts: int, open_counts: int, closed_counts: int) -> str:
    """The gripper in words: "open", "closed" (or on a peg), or "part open".

    >>> gripper_state(0, 0, -120), gripper_state(-120, 0, -120), gripper_state(-60, 0, -120)
    ('open', 'closed', 'part open')
    """
    span = abs(closed_counts - open_counts) or 1
    if abs(counts - open_counts) <= 0.1 * span:
        return "open"
    if abs(counts - closed_counts) <= 0.1 * span:
        return "closed"
    return "part open"


class JointReadout(Static):
    """theta1..theta5 from the reported counts."""

    angles_deg: reactive[tuple[float, ...] | None] = reactive(None)

    def render(self) -> str:
        if self.angles_deg is None:
            return "joints   waiting for the controller..."
        return "joints  " + " ".join(
            f"θ{i} {a:.2f}" for i, a in enumerate(self.angles_deg, start=1)
        ) + " deg"


class ToolReadout(Static):
    """Tool position (world cm), pitch and roll."""

    pose: reactive[WorldPose | None] = reactive(None)

    def render(self) -> str:
        pose = self.pose
        if pose is None:
            return "tool     -"
        x, y, z = pose.position_world_cm
        return (f"tool    x {x:.2f} y {y:.2f} z {z:.2f} cm  "
                f"pitch {pose.pitch_deg:.2f} roll {pose.roll_deg:.2f} deg")


class ModeLine(Static):
    """Jog step, learn mode, what the robot is doing."""

    slow = reactive(False)
    learning = reactive(False)
    busy: reactive[str | None] = reactive(None)

    def render(self) -> str:
        step = SLOW_JOG_COUNTS if self.slow else NORMAL_JOG_COUNTS
        mode = "[b reverse] SLOW [/]" if self.slow else "normal"
        learn = "[b reverse] LEARN [/]" if self.learning else "learn off"
        doing = f"doing: {self.busy}" if self.busy else "idle"
        return f"jog {step}/press {mode}  {learn}  {doing}"


class KeyHints(Static):
    """The jog key pairs, as on the pendant."""

    def render(self) -> str:
        pairs = "  ".join(f"{m}: {p}/{n}" for m, (p, n) in keymap.JOG_KEYS.items())
        return (
            f"jog +/-  {pairs}  open {keymap.GRIP_OPEN_KEY} / close {keymap.GRIP_CLOSE_KEY}\n"
            f"slow {keymap.SLOW_KEY}  hard/soft home H/S  learn l  store enter  play p\n"
            "pause space  step .  stop esc  xyz arrows pgup/pgdn  pitch [ ]  help ?"
        )


class CartesianMessage(Static):
    """The last Cartesian jog's reach error, inline."""


class SlipWarning(Static):
    """A motor slipped (its counts no longer match the arm): shown until a hard home or `K`."""


class ProgramList(StepWindowTable):
    """The program's steps (a window of them: app/widgets/step_window.py); editing keys
    act on the selected step."""

    BINDINGS = [
        Binding("delete", "delete_step", "Delete step"),
        Binding("ctrl+up", "move_step(-1)", "Step up", show=False),
        Binding("ctrl+down", "move_step(1)", "Step down", show=False),
        Binding("r", "reteach", "Re-teach"),
        Binding("i", "insert", "Insert", show=False),
        Binding("home", "first_row", "First", show=False),
        Binding("end", "last_row", "Last", show=False),
        # Enter stores a step here too, as it does on the pane (a DataTable would select).
        Binding("enter", "store", "Store step", show=False),
    ]

    @dataclass
    class Edit(Message):
        action: str  # delete | move | reteach | insert
        index: int
        offset: int = 0

    def _edit(self, action: str, offset: int = 0) -> None:
        if self.row_count:
            self.post_message(self.Edit(action, self.selected_step, offset))

    def action_delete_step(self) -> None:
        self._edit("delete")

    def action_move_step(self, offset: int) -> None:
        self._edit("move", offset)
        # The selection follows the step it moved.
        self.follow_row = max(0, min(self.step_count - 1, self.selected_step + offset))

    def action_store(self) -> None:
        self.post_message(PendantRequest("store"))

    def action_reteach(self) -> None:
        self._edit("reteach")

    def action_insert(self) -> None:
        if self.row_count:
            self._edit("insert")
        else:
            self.post_message(self.Edit("insert", 0))


class ProgramStatus(Static):
    """Program name, steps and the player's state."""


def jog_bindings() -> list[Binding]:
    out = []
    for motor, (plus, minus) in keymap.JOG_KEYS.items():
        out.append(Binding(plus, f"jog('{motor}', 1)", f"{motor}+", show=False))
        out.append(Binding(minus, f"jog('{motor}', -1)", f"{motor}-", show=False))
    for key, (axis, sign) in keymap.CARTESIAN_KEYS.items():
        out.append(Binding(key, f"cartesian('{axis}', {sign})", f"{axis}{'+' if sign > 0 else '-'}", show=False))
    return out


class PendantPane(Horizontal, Pane):
    BINDINGS = [
        *jog_bindings(),
        Binding(keymap.GRIP_OPEN_KEY, "request('ungrip')", "Open", show=False),
        Binding(keymap.GRIP_CLOSE_KEY, "request('grip')", "Close", show=False),
        Binding(keymap.SLOW_KEY, "toggle_slow", "Slow", show=False),
        Binding(keymap.HARD_HOME_KEY, "request('hard_home')", "Hard home"),
        Binding(keymap.SLIP_ACK_KEY, "request('acknowledge_slip')", "Ack slip", show=False),
        Binding(keymap.SOFT_HOME_KEY, "request('soft_home')", "Soft home", show=False),
        Binding(keymap.LEARN_KEY, "toggle_learn", "Learn"),
        Binding(keymap.STORE_KEY, "request('store')", "Store step", show=False),
        Binding(keymap.PLAY_KEY, "request('play')", "Play"),
        Binding(keymap.PAUSE_KEY, "request('pause')", "Pause", show=False),
        Binding(keymap.STEP_KEY, "request('step')", "Step", show=False),
        Binding(keymap.STOP_PROGRAM_KEY, "request('stop')", "Stop prog", show=False),
    ]

    slow = reactive(False)
    learning = reactive(False)

    can_focus = True

    def __init__(self, arm: Arm, **kwargs) -> None:
        super().__init__(**kwargs)
        self.arm = arm

    def compose(self) -> ComposeResult:
        with Vertical(id="pendant-left"):
            yield MotorTable(self.arm, id="motor-table")
            yield JointReadout(id="joint-readout")
            yield ToolReadout(id="tool-readout")
            yield ModeLine(id="mode-line")
            yield SlipWarning("", id="slip-warning", classes="error")
            yield CartesianMessage("", id="cartesian-message", classes="error")
            yield KeyHints(id="key-hints")
            yield ProgramStatus("program: (empty)  learn with l, then enter", id="program-status")
            yield SteadyProgressBar(id="program-progress", show_eta=False)
            yield ProgramList(id="program-list")
        with Vertical(id="pendant-right"):
            yield ArmView(self.arm, "side", id="side-view")
            yield ArmView(self.arm, "top", id="top-view")

    # -------------------------------------------------- attributes down
    def show_snapshot(self, snap: RobotSnapshot) -> None:
        self.query_one(MotorTable).snapshot = snap
        self.query_one(JointReadout).angles_deg = snap.angles_deg
        self.query_one(ToolReadout).pose = snap.pose
        self.query_one(ModeLine).busy = snap.busy
        scene = scene_from_snapshot(snap)
        # ArmScene compares by value: an unchanged scene is not redrawn.
        self.query_one("#side-view", ArmView).scene = scene
        self.query_one("#top-view", ArmView).scene = scene

    def show_program(self, program: Program, player: PlayerState | None) -> None:
        current = player.index if player is not None and player.state in ("running", "paused") else None
        self.query_one(ProgramList).show(program, current)
        status = f"program: {shown_name(program.name)}  ({len(program.steps)} steps)"
        status += "\n" + (shown(player.message) if player is not None else "not running: p plays, . steps")
        self.query_one(ProgramStatus).update(status)
        bar = self.query_one(SteadyProgressBar)
        bar.update(total=max(1, len(program.steps)), progress=player.index if player else 0)

    def show_loading(self, text: str) -> None:
        """A program file is being read: said where the program's name and state are."""
        self.query_one(ProgramStatus).update(shown_text(text))

    def show_cartesian_error(self, text: str) -> None:
        self.query_one(CartesianMessage).update(text)
        self.state_changed()

    @property
    def slip_text(self) -> str:
        """The slip's warning shown ("" when none)."""
        widget = self.query_one(SlipWarning)
        return str(widget.content) if widget.display else ""

    def show_slip(self, text: str) -> None:
        """`text`: plain (escaped here). "" clears it (a hard home, or the key)."""
        widget = self.query_one(SlipWarning)
        if text:
            widget.update(f"[b]SLIPPED[/]: {shown(text)}  ({keymap.SLIP_ACK_KEY}: acknowledge)")
        widget.display = bool(text)
        self.state_changed()

    def watch_slow(self, slow: bool) -> None:
        self.query_one(ModeLine).slow = slow
        self.state_changed()

    def watch_learning(self, learning: bool) -> None:
        self.query_one(ModeLine).learning = learning
        self.state_changed()

    # -------------------------------------------------- its state, recorded and restored (issue 15)
    def shown_states(self) -> tuple[PaneState, ...]:
        cartesian = str(self.query_one(CartesianMessage).content)
        flags = (("slow", "1" if self.slow else ""), ("learning", "1" if self.learning else ""))
        return (PaneState(STATE_KEY, (*flags, ("cartesian", cartesian), ("slip", self.slip_text))),)

    def restore_state(self, state: PaneState) -> None:
        """The recorded modes and message (an empty state: as the pane opened). What the
        robot is doing ("doing: ...") comes with the snapshots."""
        if state.pane == STATE_KEY:
            self.slow, self.learning = bool(state.get("slow")), bool(state.get("learning"))
            self.query_one(CartesianMessage).update(recorded_line(state.get("cartesian")))
            slip = self.query_one(SlipWarning)
            slip.update(recorded_line(state.get("slip")))
            slip.display = bool(state.get("slip"))

    # -------------------------------------------------- actions -> messages up
    def action_jog(self, motor: str, sign: int) -> None:
        counts = sign * (SLOW_JOG_COUNTS if self.slow else NORMAL_JOG_COUNTS)
        self.post_message(PendantRequest("jog", motor=motor, counts=counts))

    def action_cartesian(self, axis: str, sign: int) -> None:
        steps = PITCH_STEP_DEG if axis == "pitch" else CARTESIAN_STEP_CM
        amount = sign * steps[1 if self.slow else 0]
        self.post_message(PendantRequest("cartesian", axis=axis, amount=amount))

    def action_request(self, action: str) -> None:
        self.post_message(PendantRequest(action))

    def action_toggle_slow(self) -> None:
        self.slow = not self.slow

    def action_toggle_learn(self) -> None:
        self.learning = not self.learning


def scene_from_snapshot(snap: RobotSnapshot) -> ArmScene:
    truth = snap.truth
    blocks: tuple[BlockDrawing, ...] = ()
    true_angles = None
    closed = False
    if truth is not None:
        blocks = tuple(
            BlockDrawing(*b.position_world_cm, b.size_cm, b.colour,
                         str(b.lab_number) if b.lab_number is not None else "")
            for b in truth.blocks
        )
        if any(abs(a - b) > 0.5 for a, b in zip(truth.true_angles_deg, snap.angles_deg, strict=True)):
            true_angles = tuple(truth.true_angles_deg)
        closed = truth.held_block is not None
    return ArmScene(tuple(snap.angles_deg), true_angles, blocks, closed)
