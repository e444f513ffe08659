"""The typed messages that travel on the topic bus, in the lab's units.

Every message is a frozen dataclass with unit-named fields (cm, deg, counts,
pixels as row/col). None carries a timestamp: the bus stamps each publication
with `log_time_ns`. The conversion to Foxglove's conventions (metres, radians,
quaternions, `{sec, nsec}`, base64) happens in `recordings/`, never here.

>>> m = MotorStatus("F", counts=120, moving=True)
>>> state = EncoderState(motors=(m,))
>>> state.motor("F").counts
120
>>> JointStates.from_angles_deg([0, 90, -90, 0, 0]).angles_deg
(0.0, 90.0, -90.0, 0.0, 0.0)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rhino.config.motors import MOTOR_LETTERS
from rhino.numbers import xyz_floats

JOINT_NAMES = ("joint1", "joint2", "joint3", "joint4", "joint5")


# ------------------------------------------------------------------ controller
@dataclass(frozen=True)
class MotorStatus:
    """One controller motor (A-F): encoder counts and what the controller reports.

    `limit_switch_closed` is True when the motor's hard-home switch is pressed;
    `error` is the controller's error text for this motor, "" when none.
    """

    letter: str
    counts: int
    moving: bool = False
    stalled: bool = False
    limit_switch_closed: bool = False
    error: str = ""
    target_counts: int | None = None  # where the host last sent it (None: not known)


@dataclass(frozen=True)
class EncoderState:
    """`/rhino/encoders`: counts and status of every motor, as the host knows them.

    `error` is the controller's own error report ("" for none); a motor's
    `error` is one that the controller pins on that motor. `estopped` and
    `busy` (what the host is doing, "" when idle) are the host's, so a replay
    shows the e-stop banner and the pendant's "doing: ..." as the session did.
    """

    motors: tuple[MotorStatus, ...]
    error: str = ""
    estopped: bool = False
    busy: str = ""

    def motor(self, letter: str) -> MotorStatus:
        for m in self.motors:
            if m.letter == letter:
                return m
        raise KeyError(f"no motor {letter!r} in this state (have {[m.letter for m in self.motors]})")

    @classmethod
    def from_status(cls, status: Any, letters: Sequence[str] = MOTOR_LETTERS,
                    targets: Any = None, estopped: bool = False, busy: str | None = None) -> EncoderState:
        """From a controller status: `counts` (dict), `moving` and `stalled` (letters),
        `limit_switches` (dict letter -> closed) and `error` (text or None) for all motors;
        `targets` (dict letter -> counts), where the host sent each motor, when known.

        >>> from types import SimpleNamespace as NS
        >>> s = NS(counts={"A": 0, "F": 12}, moving=("F",), stalled=(), limit_switches={"A": True}, error=None)
        >>> [(m.letter, m.counts, m.moving, m.limit_switch_closed) for m in EncoderState.from_status(s, "AF").motors]
        [('A', 0, False, True), ('F', 12, True, False)]
        """
        return cls(
            tuple(
                MotorStatus(
                    letter,
                    int(status.counts.get(letter, 0)),
                    moving=letter in status.moving,
                    stalled=letter in status.stalled,
                    limit_switch_closed=bool(status.limit_switches.get(letter, False)),
                    target_counts=None if targets is None or letter not in targets else int(targets[letter]),
                )
                for letter in letters
            ),
            error=status.error or "",
            estopped=bool(estopped),
            busy=busy or "",
        )


@dataclass(frozen=True)
class ControllerCommand:
    """`/rhino/command`: one command line sent to the controller and its answer.

    `text` is the command without the trailing CR (`"F+95"`, `"PD,3,120"`);
    `reply` is what the controller answered ("" for none); `source` says who
    sent it (pendant, program, hanoi, pick_place, cli, ...).
    """

    text: str
    reply: str = ""
    source: str = ""
    protocol: str = ""

    @classmethod
    def from_exchange(cls, command: bytes, reply: bytes, source: str, protocol: str) -> ControllerCommand:
        """From the bytes on the line, without their CR.

        >>> ControllerCommand.from_exchange(b"PA,6\\r", b"120\\r", "cli", "mark4").text
        'PA,6'
        """
        def text(raw: bytes) -> str:
            return raw.decode("ascii", "backslashreplace").rstrip("\r")

        return cls(text(command), text(reply), source, protocol)


@dataclass(frozen=True)
class PendantEvent:
    """`/rhino/pendant`: a teach-pendant key: `action` is "press", "release" or "repeat".

    `command` names what the key does (`"jog F+"`, `"grip close"`, `"soft home"`).
    """

    key: str
    action: str = "press"
    command: str = ""


@dataclass(frozen=True)
class ProgramRun:
    """`/rhino/program`: a program's progress: `event` is start, step, end, abort or error."""

    program: str
    event: str
    step_index: int = 0
    step_count: int = 0
    detail: str = ""


@dataclass(frozen=True)
class RunListing:
    """`/rhino/run_listing`: what is taught or about to run, so a replay lists what the session listed.

    kind "program": the program being taught or played, its `steps` as the pendant
    lists them ("move B=0 C=10", "close gripper"), published whenever they change.
    kind "hanoi": a Tower of Hanoi run of `block_count` blocks from `start_base` to
    `destination_base` (its moves follow from `rhino.tasks.hanoi.solve`), published
    when the run starts. Progress follows on `/rhino/program`.
    """

    kind: str
    name: str
    steps: tuple[str, ...] = ()
    block_count: int = 0
    start_base: int = 0
    destination_base: int = 0


# ---------------------------------------------------------------- kinematics
@dataclass(frozen=True)
class JointState:
    name: str
    angle_deg: float
    velocity_deg_s: float | None = None


def joint_label(name: str) -> str:
    """The lab's name of a recorded joint: "joint2" is θ2.

    >>> joint_label("joint2"), joint_label("gripper")
    ('θ2', 'gripper')
    """
    return f"θ{name[5:]}" if name.startswith("joint") and name[5:].isdigit() else name


@dataclass(frozen=True)
class JointStates:
    """`/robot/joint_states`: joint angles (deg) of the five revolute joints."""

    joints: tuple[JointState, ...]

    @classmethod
    def from_angles_deg(
        cls, angles_deg: Sequence[float], names: Sequence[str] = JOINT_NAMES
    ) -> JointStates:
        return cls(tuple(JointState(n, float(a)) for n, a in zip(names, angles_deg, strict=True)))

    @property
    def angles_deg(self) -> tuple[float, ...]:
        return tuple(j.angle_deg for j in self.joints)


@dataclass(frozen=True)
class FrameTransform:
    """The pose of `child_frame` in `parent_frame`: translation (cm) and unit quaternion."""

    parent_frame: str
    child_frame: str
    translation_cm: tuple[float, float, float]
    rotation_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class FrameTransforms:
    """`/tf`: the chain world -> base -> link1 ... link5 (see `rhino.model.frames`)."""

    transforms: tuple[FrameTransform, ...]


@dataclass(frozen=True)
class ToolPose:
    """`/robot/tool_pose`: where the gripper is, in `frame` (normally "world")."""

    position_cm: tuple[float, float, float]
    rotation_xyzw: tuple[float, float, float, float]
    pitch_deg: float
    roll_deg: float
    frame: str = "world"


# ----------------------------------------------------------------- simulator
@dataclass(frozen=True)
class SimBlock:
    """A block on the simulated table: centre (cm, world frame), colour name, size, held or not."""

    block_id: str
    position_cm: tuple[float, float, float]
    colour: str
    size_cm: float = 0.0
    held: bool = False


@dataclass(frozen=True)
class SimWorld:
    """`/sim/world`: the simulator's ground truth, which no controller can read.

    `true_angles_deg` differ from what the encoders imply after a stall (lab 1);
    `collisions` and `violations` describe what happened, one sentence each.
    """

    true_angles_deg: tuple[float, ...]
    tool_position_cm: tuple[float, float, float]
    tool_pitch_deg: float
    tool_roll_deg: float
    gripper_opening_cm: float = 0.0
    held_block: str = ""
    blocks: tuple[SimBlock, ...] = ()
    collisions: tuple[str, ...] = ()
    violations: tuple[str, ...] = ()

    @classmethod
    def from_truth(cls, truth: Any) -> SimWorld:
        """From the simulator's ground truth object (attributes as named below).

        Reads `true_angles_deg`, `tool_position_world_cm`, `pitch_deg`, `roll_deg`,
        `gripper_opening_cm`, `held_block`, `blocks` (each with `block_id`,
        `position_world_cm`, `colour`, `size_cm`, `held`), `collisions` (each
        with `motor`, `obstacle`) and `violations` (each with `message`).
        """
        return cls(
            tuple(float(a) for a in truth.true_angles_deg),
            xyz_floats(truth.tool_position_world_cm),
            float(truth.pitch_deg),
            float(truth.roll_deg),
            float(truth.gripper_opening_cm),
            truth.held_block or "",
            tuple(
                SimBlock(b.block_id, xyz_floats(b.position_world_cm), b.colour,
                         float(b.size_cm), bool(b.held))
                for b in truth.blocks
            ),
            tuple(f"motor {c.motor} hit {c.obstacle}" for c in truth.collisions),
            tuple(str(v.message) for v in truth.violations),
        )


@dataclass(frozen=True)
class SceneBlock:
    """A block as the 3D view draws it: a cube of `size_cm` centred at `centre_cm` in `frame`.

    `frame` is "world" for a block on the table, the tool's `/tf` frame for a
    held one (so the viewer carries it with the gripper, no update needed).
    """

    block_id: str
    frame: str
    centre_cm: tuple[float, float, float]
    rotation_xyzw: tuple[float, float, float, float]
    size_cm: float
    colour: str


@dataclass(frozen=True)
class SimScene:
    """`/sim/scene`: the simulator's blocks for a 3D view (the table is added by the recording)."""

    blocks: tuple[SceneBlock, ...]


# ----------------------------------------------------------- pick and place
PICK_PLACE_KINDS = ("pick", "place")
PICK_PLACE_STATES = ("refused", "started", "done", "failed", "stopped")


@dataclass(frozen=True)
class PickPlaceRequest:
    """`/vision/pick_place`: a click on the camera view as a world point (lab 6.4.3 step 1).

    `kind` is "pick" (left click: grip the block there) or "place" (right
    click: set the held block down there). (x_cm, y_cm) is the world point on
    the block-top plane (all blocks have the same height, assumption 2) under
    the clicked pixel (row, col). `object_id` is the vision object clicked
    (None: the click hit no object); `occupied_world_cm` are the world centres
    of the other blocks in view, so a place spot on or beside one is refused.
    `level` is the picked block's level in a stack (1 = on the table), for
    a scene that breaks assumption 2 (the simulator's Hanoi tower).

    >>> PickPlaceRequest("pick", 30.0, -8.0, 250.5, 180.0, object_id=2).level
    1
    """

    kind: str
    x_cm: float
    y_cm: float
    row: float
    col: float
    object_id: int | None = None
    occupied_world_cm: tuple[tuple[float, float], ...] = ()
    level: int = 1


@dataclass(frozen=True)
class PickPlaceOutcome:
    """`/rhino/pick_place`: what became of a request, as the motion side reports it.

    `state`: "refused" (nothing moved; `message` says why), "started", then
    "done", "failed" or "stopped". `accepted` is False only for a refusal.
    `final_world_cm` is where the block ended (the simulator's truth after a
    place or pick; None on a real robot or before the end).

    >>> PickPlaceOutcome("place", False, "a block stands there", state="refused").final_world_cm is None
    True
    """

    kind: str
    accepted: bool
    message: str
    final_world_cm: tuple[float, float, float] | None = None
    state: str = ""


# ----------------------------------------------------------------------- app
@dataclass(frozen=True)
class PaneState:
    """`/app/pane_state`: what a pane shows that no other topic carries (the fields typed,
    a mode, a refusal), as (name, text) pairs, published when it changes; a replay
    restores the newest of each `pane` (a pane's key: "pendant", "kinematics", ...).

    >>> s = PaneState("pendant", (("slow", "1"), ("learning", "")))
    >>> s.get("slow"), s.get("learning"), s.get("busy", "idle"), "busy" in s
    ('1', '', 'idle', False)
    """

    pane: str
    fields: tuple[tuple[str, str], ...] = ()

    def get(self, name: str, default: str = "") -> str:
        return next((value for key, value in self.fields if key == name), default)

    def __contains__(self, name: object) -> bool:
        return any(key == name for key, _ in self.fields)


# ----------------------------------------------------------------------- log
LOG_LEVELS = ("unknown", "debug", "info", "warning", "error", "fatal")


@dataclass(frozen=True)
class LogLine:
    """`/log`: one log line; `level` is one of LOG_LEVELS."""

    text: str
    level: str = "info"
    name: str = "rhino-lab"
    file: str = ""
    line: int = 0


def as_plain(message: Any) -> Any:
    """A message as plain dicts, lists and numbers (for comparing and printing).

    >>> as_plain(JointStates.from_angles_deg([1, 2], names=("a", "b")))["joints"][1]
    {'name': 'b', 'angle_deg': 2.0, 'velocity_deg_s': None}
    """
    from dataclasses import fields, is_dataclass

    if is_dataclass(message) and not isinstance(message, type):
        return {f.name: as_plain(getattr(message, f.name)) for f in fields(message)}
    if isinstance(message, tuple | list):
        return [as_plain(v) for v in message]
    if isinstance(message, np.ndarray):
        return message.tolist()
    return message
