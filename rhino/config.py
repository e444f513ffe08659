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

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from rhino.config_sections import ControllerConfig, SceneConfig, SimConfig
from rhino.dh import DHRow, DHTable
from rhino.errors import ConfigError
from rhino.files import read_text_file

MOTOR_LETTERS = ("A", "B", "C", "D", "E", "F")
JOINT_MOTORS = ("B", "C", "D", "E", "F")
JOINT_COUNT = 5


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

    def with_dh(self, table: DHTable) -> RobotConfig:
        """The same robot with another DH table and no joint limits.

        A Robotica file carries no limits, so only the lab's input ranges apply.
        """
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
        )


class _Reader:
    """Pulls typed values out of parsed TOML, naming file and key on error."""

    def __init__(self, file_name: str) -> None:
        self.file_name = file_name

    def fail(self, key: str, expected: str, got: Any) -> ConfigError:
        shown = f'"{got}"' if isinstance(got, str) else repr(got)
        if got is _MISSING:
            shown = "nothing (the key is missing)"
        return ConfigError(f"{self.file_name}: {key}: expected {expected}, got {shown}")

    def get(self, table: dict, key: str, path: str) -> Any:
        if not isinstance(table, dict):
            raise self.fail(path.rsplit(".", 1)[0], "a table", table)
        if key not in table:
            raise self.fail(path, _EXPECTED.get(key, "a value"), _MISSING)
        return table[key]

    def number(self, table: dict, key: str, path: str) -> float:
        value = self.get(table, key, path)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(path, "a number", value)
        return float(value)

    def integer(self, table: dict, key: str, path: str) -> int:
        value = self.get(table, key, path)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(path, "a whole number", value)
        return value

    def text(self, table: dict, key: str, path: str) -> str:
        value = self.get(table, key, path)
        if not isinstance(value, str):
            raise self.fail(path, "a string", value)
        return value

    def numbers(self, table: dict, key: str, path: str, length: int) -> tuple[float, ...]:
        value = self.get(table, key, path)
        expected = f"a list of {length} numbers"
        if not isinstance(value, list) or len(value) != length:
            raise self.fail(path, expected, value)
        for item in value:
            if isinstance(item, bool) or not isinstance(item, int | float):
                raise self.fail(path, expected, value)
        return tuple(float(v) for v in value)


_MISSING = object()
_EXPECTED = {
    "a_cm": "a number",
    "alpha_deg": "a number",
    "d_cm": "a number",
    "counts_per_deg": "a number",
    "speed_counts_per_s": "a number",
    "follows": "a list of joint numbers 1-5",
    "home_deg": "a list of 5 numbers",
    "base_origin_cm": "a list of 3 numbers",
}


def parse_config(text: str, file_name: str = "<config>") -> RobotConfig:
    """Parse a robot config from TOML text; errors name the file and key."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{file_name}: not valid TOML: {exc}") from None
    r = _Reader(file_name)

    name = r.text(data, "name", "name")

    rows_raw = r.get(data, "dh", "dh")
    if not isinstance(rows_raw, list) or len(rows_raw) != JOINT_COUNT:
        raise r.fail("dh", f"{JOINT_COUNT} [[dh]] rows", rows_raw)
    rows = []
    for index, row in enumerate(rows_raw):
        path = f"dh[{index}]"
        offset = 0.0
        if isinstance(row, dict) and "theta_offset_deg" in row:
            offset = r.number(row, "theta_offset_deg", f"{path}.theta_offset_deg")
        rows.append(
            DHRow(
                a_cm=r.number(row, "a_cm", f"{path}.a_cm"),
                alpha_deg=r.number(row, "alpha_deg", f"{path}.alpha_deg"),
                d_cm=r.number(row, "d_cm", f"{path}.d_cm"),
                theta_offset_deg=offset,
            )
        )
    dh = DHTable(rows=tuple(rows), source=file_name)

    joints = r.get(data, "joints", "joints")
    home_deg = r.numbers(joints, "home_deg", "joints.home_deg", JOINT_COUNT)
    limits_deg = None
    if "limits_deg" in joints:
        limits_raw = joints["limits_deg"]
        expected = "5 pairs [low, high] of numbers with low < high"
        if not isinstance(limits_raw, list) or len(limits_raw) != JOINT_COUNT:
            raise r.fail("joints.limits_deg", expected, limits_raw)
        limits = []
        for pair in limits_raw:
            ok = (
                isinstance(pair, list)
                and len(pair) == 2
                and all(isinstance(v, int | float) and not isinstance(v, bool) for v in pair)
                and pair[0] < pair[1]
            )
            if not ok:
                raise r.fail("joints.limits_deg", expected, pair)
            limits.append((float(pair[0]), float(pair[1])))
        limits_deg = tuple(limits)

    motors_raw = r.get(data, "motors", "motors")
    motors = {}
    for letter in JOINT_MOTORS:
        path = f"motors.{letter}"
        m = r.get(motors_raw, letter, path)
        follows_raw = r.get(m, "follows", f"{path}.follows")
        valid = (
            isinstance(follows_raw, list)
            and follows_raw
            and all(isinstance(j, int) and not isinstance(j, bool) and 1 <= j <= 5 for j in follows_raw)
        )
        if not valid:
            raise r.fail(f"{path}.follows", "a list of joint numbers 1-5", follows_raw)
        motors[letter] = MotorConfig(
            letter=letter,
            drives=r.text(m, "drives", f"{path}.drives"),
            follows=tuple(follows_raw),
            counts_per_deg=r.number(m, "counts_per_deg", f"{path}.counts_per_deg"),
            speed_counts_per_s=r.number(m, "speed_counts_per_s", f"{path}.speed_counts_per_s"),
        )
        if motors[letter].counts_per_deg == 0:
            raise r.fail(f"{path}.counts_per_deg", "a non-zero number", 0)
        if motors[letter].speed_counts_per_s <= 0:
            raise r.fail(f"{path}.speed_counts_per_s", "a positive number", m["speed_counts_per_s"])

    from rhino.config_sections import parse_controller, parse_scene, parse_sim
    from rhino.encoders import coupling_matrix  # the check lives with the maths

    try:
        coupling_matrix(motors)
    except ValueError as exc:
        raise ConfigError(f"{file_name}: motors: {exc}") from None

    g = r.get(data, "gripper", "gripper")
    gripper = GripperConfig(
        motor=r.text(g, "motor", "gripper.motor"),
        open_counts=r.integer(g, "open_counts", "gripper.open_counts"),
        closed_counts=r.integer(g, "closed_counts", "gripper.closed_counts"),
        speed_counts_per_s=r.number(g, "speed_counts_per_s", "gripper.speed_counts_per_s"),
    )
    if gripper.motor not in MOTOR_LETTERS:
        raise r.fail("gripper.motor", "a motor letter A-F", gripper.motor)

    world = r.get(data, "world", "world")
    base_origin = r.numbers(world, "base_origin_cm", "world.base_origin_cm", 3)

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
