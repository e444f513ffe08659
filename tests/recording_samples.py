"""One realistic message for every topic of the catalog, and helpers to compare them."""

from __future__ import annotations

import math

import numpy as np

from rhino.config import load_default_config
from rhino.model.frames import link_frames, tool_pose
from rhino.topics.bus import (
    CAMERA_CALIBRATION,
    CAMERA_IMAGE,
    COMMAND,
    ENCODERS,
    JOINT_STATES,
    LOG,
    PANE_STATE,
    PENDANT,
    PICK_PLACE_OUTCOME,
    PICK_PLACE_REQUEST,
    PROGRAM,
    RUN_LISTING,
    SIM_SCENE,
    SIM_WORLD,
    TABLE_CALIBRATION,
    TABLE_HOMOGRAPHY,
    TF,
    TOOL_POSE,
    VISION_OBJECTS,
)
from rhino.topics.messages import (
    ControllerCommand,
    EncoderState,
    JointState,
    JointStates,
    LogLine,
    MotorStatus,
    PaneState,
    PendantEvent,
    PickPlaceOutcome,
    PickPlaceRequest,
    ProgramRun,
    RunListing,
    SimBlock,
    SimWorld,
    as_plain,
)
from rhino.topics.robot_state import sim_scene
from rhino.topics.vision_messages import (
    CameraFrame,
    CameraIntrinsics,
    DetectedObject,
    TableCalibration,
    TableHomography,
    VisionObjects,
)

ANGLES_DEG = [10.0, 90.0, -90.0, 30.0, 45.0]


def scene_image(rows: int = 480, cols: int = 640, seed: int = 0, noise: float = 4.0) -> np.ndarray:
    """A table-top camera view: grey table, three coloured blocks, a little sensor noise."""
    rng = np.random.default_rng(seed)
    img = np.full((rows, cols, 3), (150, 160, 165), np.float32)
    row_grad = np.linspace(-12, 12, rows, dtype=np.float32)[:, None, None]
    img += row_grad
    for (r, c), colour in zip([(120, 150), (260, 380), (330, 200)], [(40, 40, 200), (50, 170, 60), (190, 90, 40)], strict=True):
        img[r : r + 60, c : c + 60] = colour
        img[r + 26 : r + 34, c + 26 : c + 34] = (90, 70, 50)  # the peg
    img += rng.normal(0, noise, img.shape).astype(np.float32)
    return np.clip(img, 0, 255).astype(np.uint8)


WORLD = SimWorld(
    tuple(ANGLES_DEG), (30.5, 11.0, 4.2), 30.0, 45.0, 2.5, "b1",
    (SimBlock("b1", (30.0, 10.0, 2.5), "red", 5.0, held=True), SimBlock("b2", (20.0, -5.0, 2.5), "green", 5.0)),
    ("motor D hit table",), ("rule 2: a larger disk on a smaller one",),
)


def sample_messages() -> dict[str, object]:
    cfg = load_default_config()
    return {
        ENCODERS: EncoderState(
            tuple(
                MotorStatus(letter, counts, moving=(letter == "F"), stalled=(letter == "D"),
                            limit_switch_closed=(letter == "B"), error=("E7" if letter == "C" else ""))
                for letter, counts in zip("ABCDEF", (0, -12, 340, -870, 1200, 44), strict=True)
            ),
            error="motor D stalled",
            estopped=True,
            busy="move",
        ),
        JOINT_STATES: JointStates(
            tuple(JointState(f"joint{i}", a, velocity_deg_s=(5.0 if i == 2 else None))
                  for i, a in enumerate(ANGLES_DEG, start=1))
        ),
        TF: link_frames(cfg, ANGLES_DEG),
        TOOL_POSE: tool_pose(cfg, ANGLES_DEG, pitch_deg=30.0, roll_deg=45.0),
        COMMAND: ControllerCommand("F+95", reply="", source="pendant", protocol="mark3"),
        PENDANT: PendantEvent("f", "press", "jog F+"),
        PROGRAM: ProgramRun("hanoi", "step", 3, 7, "disk 1 from A to C"),
        RUN_LISTING: RunListing("program", "lab1", ("move B=0 C=10", "close gripper")),
        SIM_WORLD: WORLD,
        SIM_SCENE: sim_scene(cfg, WORLD),
        CAMERA_IMAGE: CameraFrame(scene_image(120, 160), "camera", captured=True),
        CAMERA_CALIBRATION: CameraIntrinsics(
            640, 480, (600.0, 0.0, 320.0, 0.0, 600.0, 240.0, 0.0, 0.0, 1.0), (0.01, -0.02, 0.0, 0.0, 0.0),
            p=(600.0, 0.0, 320.0, 0.0, 0.0, 600.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0),
        ),
        VISION_OBJECTS: VisionObjects(
            (DetectedObject(1, 150.5, 180.25, 3600, "red", (30.1, 9.8)), DetectedObject(2, 290.0, 410.0, 3500)),
            threshold=97,
        ),
        TABLE_CALIBRATION: TableCalibration(240.0, 320.0, 7.5, 1.5, 12.0, -4.0),
        TABLE_HOMOGRAPHY: TableHomography((0.07, 0.004, -14.2, -0.004, 0.07, -21.9, 1e-5, -2e-6, 1.0), 0.12, 3.8),
        PICK_PLACE_REQUEST: PickPlaceRequest("place", 35.5, 12.25, 300.0, 410.5, None,
                                             ((30.0, -8.0), (41.0, -4.0)), 1),
        PICK_PLACE_OUTCOME: PickPlaceOutcome("place", True, "placed at (35.5, 12.25) cm", (35.48, 12.3, 0.0),
                                             "done"),
        PANE_STATE: PaneState("kinematics", (("fk-t1", "45"), ("fk-error", "sent: move to θ = (45, 90)"))),
        LOG: LogLine("soft home reached", "warning", "controller", "rhino/controller/mark3.py", 120),
    }


def assert_same(a: object, b: object, path: str = "message") -> None:
    """Equal, with floats compared to 1e-9 (degrees become radians and back)."""
    if isinstance(a, CameraFrame) or isinstance(b, CameraFrame):
        assert a == b, path
        return
    pa, pb = as_plain(a), as_plain(b)
    _compare(pa, pb, path)
    assert type(a) is type(b), path


def _compare(a: object, b: object, path: str) -> None:
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), f"{path}: {a} != {b}"
        for k in a:
            _compare(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{path}: {a} != {b}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _compare(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and not isinstance(b, bool):
        assert isinstance(b, int | float) and math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9), f"{path}: {a} != {b}"
    else:
        assert a == b and type(a) is type(b), f"{path}: {a!r} != {b!r}"


def record_messages(path, messages) -> None:
    """`messages` (topic, message, log_time_ns) recorded into `path` by the project's own recorder."""
    from recordings.recorder import Recorder
    from rhino.topics.bus import Envelope

    rec = Recorder(path)
    rec.start(None)
    for topic, message, t in messages:
        rec.put(Envelope(topic, message, t))
    rec.stop()
    assert rec.failed_encodes == 0 and rec.written == len(messages)


NAN_WORLD = SimWorld((float("nan"), 90.0, -90.0, 0.0, 0.0), (30.0, 0.0, float("inf")), 0.0, 0.0,
                     blocks=(SimBlock("b1", (float("nan"), 10.0, 2.5), "red", 5.0),))


def nan_world_session(path, start_ns: int = 1_000_000_000) -> None:
    """A short simulator session whose second `/sim/world` holds NaN and Infinity (a hostile file):
    encoders, commands and good worlds around it."""
    from rhino.config import MOTOR_LETTERS

    good = sample_messages()[SIM_WORLD]
    encoders = EncoderState(tuple(MotorStatus(m, 0) for m in MOTOR_LETTERS))
    step = 100_000_000
    messages = []
    for i, world in enumerate((good, NAN_WORLD, good)):
        t = start_ns + i * 3 * step
        messages += [(COMMAND, ControllerCommand("SA", reply="0", source="cli", protocol="mark3"), t),
                     (ENCODERS, encoders, t + step), (SIM_WORLD, world, t + 2 * step)]
    record_messages(path, messages)


def camera_session(path, frames: int = 3, start_ns: int = 1_000_000_000) -> None:
    """Log lines and camera frames, 0.1 s apart (export cases)."""
    messages = []
    for i in range(frames):
        t = start_ns + i * 100_000_000
        messages += [(LOG, LogLine(f"line {i}"), t), (CAMERA_IMAGE, CameraFrame(scene_image(60, 80), "camera"), t + 1)]
    record_messages(path, messages)
