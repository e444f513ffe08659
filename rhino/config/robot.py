"""The robot's configuration: DH table, motors, encoders, limits, world offset.

A `RobotConfig` is loaded from TOML; the XR-4 file ships with the package.

>>> cfg = load_default_config()
>>> cfg.name
'Rhino XR-4'
>>> cfg.dh.rows[1].a_cm
22.86
>>> cfg.motors["E"].follows
(2,)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import numpy.typing as npt

from rhino.config.motors import GRIPPER_MOTORS, JOINT_COUNT, JOINT_MOTORS
from rhino.config.reader import TomlReader
from rhino.config.sections import CameraConfig, ControllerConfig, SceneConfig, SimConfig
from rhino.errors import ConfigError
from rhino.files import parse_toml, read_text_file
from rhino.model.dh import DHRow, DHTable
from rhino.numbers import (
    ANGLE_DEG,
    COUNTS,
    COUNTS_PER_DEG,
    LENGTH_CM,
    MAX_FILE_CHARS,
    SPEED_COUNTS_PER_S,
    short,
)


@dataclass(frozen=True)
class MotorConfig:
    """One joint motor: what it drives and how its encoder counts.

    `follows` lists the joints (1-based) whose angle sum the encoder tracks.
    """

    letter: str
    drives: str
    follows: tuple[int, ...]
    counts_per_deg: float
    speed_counts_per_s: float


def coupling_matrix(motors: Mapping[str, MotorConfig]) -> npt.NDArray[np.float64]:
    """Rows B..F, columns joints 1..5: 1 where the encoder follows that joint (lab 3, step 6).

    The encoder model (rhino.model.encoders) solves counts back to angles through it; a
    config whose `follows` lists leave it singular is refused when it loads.

    Raises ValueError if the encoders cannot be solved back into joint angles.
    """
    m = np.zeros((5, 5))
    for row, letter in enumerate(JOINT_MOTORS):
        for joint in motors[letter].follows:
            m[row, joint - 1] = 1.0
    if abs(np.linalg.det(m)) < 1e-9:
        raise ValueError(
            "the `follows` lists do not determine every joint angle "
            "(each joint must be recoverable from the five encoders)"
        )
    return m


@dataclass(frozen=True)
class GripperConfig:
    motor: str
    open_counts: int
    closed_counts: int
    speed_counts_per_s: float


@dataclass(frozen=True, eq=False)
class RobotConfig:
    """Everything the model, the drivers and the simulator need to know.

    Compared and hashed by identity, so derived models can be cached per config.
    """

    name: str
    source: str
    dh: DHTable
    home_deg: tuple[float, ...]
    limits_deg: tuple[tuple[float, float], ...] | None
    motors: dict[str, MotorConfig]
    gripper: GripperConfig
    base_origin_cm: tuple[float, float, float]
    raw_text: str = field(default="", repr=False, compare=False)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)

    def with_dh(self, table: DHTable) -> RobotConfig:
        """The same robot with another DH table and no joint limits.

        A Robotica file carries no limits, so only the lab's input ranges apply.
        The motors follow joints 1..5, so the table must have 5 joints.
        """
        if table.dof != self.dh.dof:
            raise ConfigError(
                f"{table.source}: DOF={table.dof}, but {self.name} has {self.dh.dof} joints "
                f"(motors {', '.join(self.motors)}); a DH table that replaces its own needs "
                f"DOF={self.dh.dof}"
            )
        return RobotConfig(
            name=self.name,
            source=f"{self.source} + {table.source}",
            dh=table,
            home_deg=self.home_deg,
            limits_deg=None,
            motors=self.motors,
            gripper=self.gripper,
            base_origin_cm=self.base_origin_cm,
            raw_text=self.raw_text,
            controller=self.controller,
            sim=self.sim,
            scene=self.scene,
            camera=self.camera,
        )


_TOP_KEYS = ("name", "dh", "joints", "motors", "gripper", "world", "controller", "sim", "scene", "camera")
_DH_KEYS = ("a_cm", "alpha_deg", "d_cm", "theta_offset_deg")
_MOTOR_KEYS = ("drives", "follows", "counts_per_deg", "speed_counts_per_s")
_GRIPPER_KEYS = ("motor", "open_counts", "closed_counts", "speed_counts_per_s")


def _parse_dh(r: TomlReader, data: dict, file_name: str) -> DHTable:
    rows_raw = r.get(data, "dh", "dh")
    if not isinstance(rows_raw, list) or len(rows_raw) != JOINT_COUNT:
        shown = f"{len(rows_raw)} rows" if isinstance(rows_raw, list) else rows_raw
        raise r.fail("dh", f"{JOINT_COUNT} [[dh]] rows (one a joint)", shown)
    rows = []
    for index, row in enumerate(rows_raw):
        path = f"dh[{index}]"
        r.only(row, path, _DH_KEYS)
        offset = 0.0
        if "theta_offset_deg" in row:
            offset = r.number(row, "theta_offset_deg", f"{path}.theta_offset_deg", ANGLE_DEG)
        rows.append(
            DHRow(
                a_cm=r.number(row, "a_cm", f"{path}.a_cm", LENGTH_CM),
                alpha_deg=r.number(row, "alpha_deg", f"{path}.alpha_deg", ANGLE_DEG),
                d_cm=r.number(row, "d_cm", f"{path}.d_cm", LENGTH_CM),
                theta_offset_deg=offset,
            )
        )
    return DHTable(rows=tuple(rows), source=file_name)


def _parse_joints(r: TomlReader, data: dict):
    joints = r.get(data, "joints", "joints")
    r.only(joints, "joints", ("home_deg", "limits_deg"))
    home_deg = r.numbers(joints, "home_deg", "joints.home_deg", JOINT_COUNT, ANGLE_DEG)
    if "limits_deg" not in joints:
        return home_deg, None
    limits_raw = joints["limits_deg"]
    expected = f"{JOINT_COUNT} pairs [low, high] of numbers with low < high"
    if not isinstance(limits_raw, list) or len(limits_raw) != JOINT_COUNT:
        raise r.fail("joints.limits_deg", expected, limits_raw)
    limits = []
    for i, pair in enumerate(limits_raw):
        path = f"joints.limits_deg[{i}]"
        if not isinstance(pair, list) or len(pair) != 2:
            raise r.fail(path, "a pair [low, high] of numbers", pair)
        low = r.number(dict(enumerate(pair)), 0, f"{path}[0]", ANGLE_DEG)
        high = r.number(dict(enumerate(pair)), 1, f"{path}[1]", ANGLE_DEG)
        if not low < high:
            raise r.fail(path, "a pair [low, high] with low < high", pair)
        limits.append((low, high))
    for i, (home, (low, high)) in enumerate(zip(home_deg, limits, strict=True)):
        if not low <= home <= high:
            raise ConfigError(
                f"{r.file_name}: joints.home_deg[{i}] = {short(home)} deg is outside "
                f"joints.limits_deg[{i}] = [{short(low)}, {short(high)}] deg; the hard home "
                "must be a pose the arm can be in"
            )
    return home_deg, tuple(limits)


def _parse_motors(r: TomlReader, data: dict) -> dict[str, MotorConfig]:
    motors_raw = r.get(data, "motors", "motors")
    if not isinstance(motors_raw, dict):
        raise r.fail("motors", "a table", motors_raw)
    for letter in motors_raw:
        if letter not in JOINT_MOTORS:
            role = " (it drives the gripper: see [gripper])" if letter in GRIPPER_MOTORS else ""
            raise ConfigError(
                f"{r.file_name}: motors.{letter}: not a joint motor{role}; "
                f"expected [motors.X] for X in {', '.join(JOINT_MOTORS)}, each once"
            )
    motors = {}
    drives_seen: dict[str, str] = {}
    for letter in JOINT_MOTORS:
        path = f"motors.{letter}"
        m = r.get(motors_raw, letter, path)
        r.only(m, path, _MOTOR_KEYS)
        follows_raw = r.get(m, "follows", f"{path}.follows")
        valid = (
            isinstance(follows_raw, list)
            and follows_raw
            and all(isinstance(j, int) and not isinstance(j, bool) and 1 <= j <= 5 for j in follows_raw)
            and len(set(follows_raw)) == len(follows_raw)
        )
        if not valid:
            raise r.fail(f"{path}.follows", "a list of different joint numbers 1-5", follows_raw)
        drives = r.text(m, "drives", f"{path}.drives")
        if not drives.strip():
            raise r.fail(f"{path}.drives", "the name of the joint it drives", drives)
        if drives.strip().lower() in drives_seen:
            other = drives_seen[drives.strip().lower()]
            raise ConfigError(
                f'{r.file_name}: motors.{other}.drives and {path}.drives are both "{drives}"; '
                "each motor drives its own joint"
            )
        drives_seen[drives.strip().lower()] = letter
        motors[letter] = MotorConfig(
            letter=letter,
            drives=drives,
            follows=tuple(follows_raw),
            counts_per_deg=r.number(m, "counts_per_deg", f"{path}.counts_per_deg", COUNTS_PER_DEG),
            speed_counts_per_s=r.number(
                m, "speed_counts_per_s", f"{path}.speed_counts_per_s", SPEED_COUNTS_PER_S
            ),
        )
    return motors


def _parse_gripper(r: TomlReader, data: dict, motors: dict[str, MotorConfig]) -> GripperConfig:
    g = r.get(data, "gripper", "gripper")
    r.only(g, "gripper", _GRIPPER_KEYS)
    motor = r.text(g, "motor", "gripper.motor")
    if motor in motors:
        raise ConfigError(
            f'{r.file_name}: gripper.motor = "{motor}" is a joint motor (motors.{motor}.drives = '
            f'"{motors[motor].drives}"); a motor has one role: expected '
            + " or ".join(f'"{m}"' for m in GRIPPER_MOTORS)
        )
    if motor not in GRIPPER_MOTORS:
        raise r.fail("gripper.motor", "the gripper's motor letter " + " or ".join(f'"{m}"' for m in GRIPPER_MOTORS), motor)
    gripper = GripperConfig(
        motor=motor,
        open_counts=r.integer(g, "open_counts", "gripper.open_counts", COUNTS),
        closed_counts=r.integer(g, "closed_counts", "gripper.closed_counts", COUNTS),
        speed_counts_per_s=r.number(g, "speed_counts_per_s", "gripper.speed_counts_per_s", SPEED_COUNTS_PER_S),
    )
    if gripper.open_counts == gripper.closed_counts:
        raise ConfigError(
            f"{r.file_name}: gripper.open_counts and gripper.closed_counts are both "
            f"{gripper.open_counts}; expected two different positions"
        )
    return gripper


def parse_config(text: str, file_name: str = "<config>") -> RobotConfig:
    """Parse a robot config from TOML text; errors name the file and key.

    Every number must be finite and within the ranges of `rhino.numbers`:

    >>> bad = default_config_text().replace("d_cm = 26.04", "d_cm = inf")
    >>> parse_config(bad, "bad.toml")
    Traceback (most recent call last):
    rhino.errors.ConfigError: bad.toml: dh[0].d_cm: expected a length from -1000 to 1000 cm, got inf
    """
    if len(text) > MAX_FILE_CHARS:
        raise ConfigError(
            f"{file_name}: {len(text)} characters is too large for a robot config "
            f"(at most {MAX_FILE_CHARS}; the XR-4's is about 4000)"
        )
    data = parse_toml(text, file_name, "a robot config (rhino/data/xr4.toml is one)", ConfigError)
    r = TomlReader(file_name)
    r.only(data, "(top level)", _TOP_KEYS)

    name = r.text(data, "name", "name")
    dh = _parse_dh(r, data, file_name)
    home_deg, limits_deg = _parse_joints(r, data)
    motors = _parse_motors(r, data)

    from rhino.config.sections import parse_camera, parse_controller, parse_scene, parse_sim

    try:
        coupling_matrix(motors)
    except ValueError as exc:
        raise ConfigError(f"{file_name}: motors: {exc}") from None

    gripper = _parse_gripper(r, data, motors)

    world = r.get(data, "world", "world")
    r.only(world, "world", ("base_origin_cm",))
    base_origin = r.numbers(world, "base_origin_cm", "world.base_origin_cm", 3, LENGTH_CM)

    return RobotConfig(
        name=name,
        source=file_name,
        dh=dh,
        home_deg=home_deg,
        limits_deg=limits_deg,
        motors=motors,
        gripper=gripper,
        base_origin_cm=(base_origin[0], base_origin[1], base_origin[2]),
        raw_text=text,
        controller=parse_controller(r, data),
        sim=parse_sim(r, data),
        scene=parse_scene(r, data),
        camera=parse_camera(r, data),
    )


def load_config(path: str | Path) -> RobotConfig:
    """Load a robot config file; a missing or bad file raises ConfigError."""
    text = read_text_file(path, "the robot config", "a TOML robot config", ConfigError)
    return parse_config(text, Path(path).name)


def default_config_text() -> str:
    return resources.files("rhino").joinpath("data/xr4.toml").read_text(encoding="utf-8")


def load_default_config() -> RobotConfig:
    """The XR-4 shipped with the package."""
    return parse_config(default_config_text(), "xr4.toml")
