"""The robot config: what a Rhino is (DH table, motors, gripper, world frame) and how it is read.

`load_default_config()` gives the shipped XR-4 (`rhino/data/xr4.toml`);
`load_config(path)` reads a robot file, refusing a bad value with a message
that names the file, the key and the expected form. `motors` has the motor
letters and their roles, `reader` the typed TOML reader every section uses,
`sections` the optional [controller], [sim] and [scene] tables, and `robot`
the `RobotConfig` itself.

>>> cfg = load_default_config()
>>> cfg.name, cfg.gripper.motor, JOINT_MOTORS
('Rhino XR-4', 'A', ('B', 'C', 'D', 'E', 'F'))
"""

from rhino.config.motors import GRIPPER_MOTORS, JOINT_COUNT, JOINT_MOTORS, MOTOR_LETTERS
from rhino.config.reader import TomlReader
from rhino.config.robot import (
    GripperConfig,
    MotorConfig,
    RobotConfig,
    default_config_text,
    load_config,
    load_default_config,
    parse_config,
)
from rhino.config.sections import PROTOCOLS, CameraConfig, ControllerConfig, SceneConfig, SimConfig

__all__ = [
    "GRIPPER_MOTORS", "JOINT_COUNT", "JOINT_MOTORS", "MOTOR_LETTERS", "PROTOCOLS", "CameraConfig",
    "ControllerConfig",
    "GripperConfig", "MotorConfig", "RobotConfig", "SceneConfig", "SimConfig", "TomlReader",
    "default_config_text", "load_config", "load_default_config", "parse_config",
]
