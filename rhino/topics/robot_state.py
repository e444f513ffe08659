"""Publishing one robot state on the bus: encoders, joint states, /tf, tool pose, sim truth.

`publish_robot_state` takes any snapshot-like object with
`status` (`counts`, `moving`, `stalled`, `limit_switches`, `error`),
`angles_deg` (five joint angles), `pose` (None, or `pitch_deg` and `roll_deg`)
and `truth` (None, or the simulator's ground truth, see `SimWorld.from_truth`),
so the controller side needs no bus code of its own.

With the simulator's truth it also publishes `/sim/scene`, but only when a
block appears, goes, moves on the table, or is picked or set down: about
once per pick or place, so the scene costs a recording almost nothing. A
held block is drawn in the tool's `/tf` frame, so it moves with the arm.

>>> from types import SimpleNamespace as NS
>>> from rhino.topics.bus import Bus
>>> from rhino.config import load_default_config
>>> bus = Bus()
>>> status = NS(counts={m: 0 for m in "ABCDEF"}, moving=(), stalled=(), limit_switches={}, error=None)
>>> snap = NS(status=status, angles_deg=(0, 125, -125, 0, 0), pose=NS(pitch_deg=0.0, roll_deg=0.0), truth=None)
>>> sorted(e.topic for e in publish_robot_state(bus, load_default_config(), snap))
['/rhino/encoders', '/robot/joint_states', '/robot/tool_pose', '/tf']
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.model.dh import tool_transform
from rhino.model.frames import (
    WORLD_FRAME,
    link_frame,
    link_frames,
    rotation_to_quaternion_xyzw,
    tool_pose,
)
from rhino.topics.bus import (
    ENCODERS,
    JOINT_STATES,
    SIM_SCENE,
    SIM_WORLD,
    TF,
    TOOL_POSE,
    Bus,
    Envelope,
)
from rhino.topics.messages import EncoderState, JointStates, SceneBlock, SimScene, SimWorld

# A block that moved less than this on the table is the same scene (cm).
_SCENE_RESOLUTION_CM = 0.05


def publish_robot_state(bus: Bus, config: RobotConfig, snapshot: Any, log_time_ns: int | None = None) -> list[Envelope]:
    """Publish what one snapshot says, all with the same log time; returns the envelopes."""
    t = bus.clock_ns() if log_time_ns is None else log_time_ns
    encoders = EncoderState.from_status(snapshot.status, MOTOR_LETTERS, getattr(snapshot, "targets", None),
                                        getattr(snapshot, "estopped", False), getattr(snapshot, "busy", None))
    out = [bus.publish(ENCODERS, encoders, t)]
    angles = tuple(float(a) for a in snapshot.angles_deg)
    out.append(bus.publish(JOINT_STATES, JointStates.from_angles_deg(angles), t))
    out.append(bus.publish(TF, link_frames(config, angles), t))
    if snapshot.pose is not None:
        out.append(bus.publish(TOOL_POSE, tool_pose(config, angles, snapshot.pose.pitch_deg, snapshot.pose.roll_deg), t))
    if getattr(snapshot, "truth", None) is not None:
        world = SimWorld.from_truth(snapshot.truth)
        out.append(bus.publish(SIM_WORLD, world, t))
        scene, latest = sim_scene(config, world), bus.latest(SIM_SCENE)
        if latest is None or scene_key(latest.message) != scene_key(scene):
            out.append(bus.publish(SIM_SCENE, scene, t))
    return out


def sim_scene(config: RobotConfig, world: SimWorld) -> SimScene:
    """The blocks of `world` as cubes: on the table in the world frame, a held one in the tool's.

    >>> from rhino.config import load_default_config
    >>> from rhino.topics.messages import SimBlock
    >>> w = SimWorld((0, 90, -90, 0, 0), (0, 0, 0), 0, 0, blocks=(SimBlock("b", (30, 0, 0), "red", 4.0),))
    >>> sim_scene(load_default_config(), w).blocks[0].centre_cm
    (30.0, 0.0, 2.0)
    """
    tool = None
    blocks = []
    for b in world.blocks:
        centre = np.array(b.position_cm, dtype=float) + (0.0, 0.0, b.size_cm / 2)  # position: bottom face
        frame, rotation = WORLD_FRAME, (0.0, 0.0, 0.0, 1.0)
        if b.held:
            if tool is None:  # where the true gripper is (the truth's angles, not the encoders')
                tool = tool_transform(config.dh, world.true_angles_deg)
                tool[:3, 3] += config.base_origin_cm
            r = tool[:3, :3].T
            centre = r @ (centre - tool[:3, 3])
            frame, rotation = link_frame(config.dh.dof), rotation_to_quaternion_xyzw(r)
        x, y, z = (float(v) for v in centre)
        blocks.append(SceneBlock(b.block_id, frame, (x, y, z), rotation, float(b.size_cm), b.colour))
    return SimScene(tuple(blocks))


def scene_key(scene: SimScene) -> tuple:
    """What changes the picture: a block on the table by where it is, a held one by its name only."""
    return tuple(
        (b.block_id, b.colour, b.size_cm, b.frame,
         tuple(round(v / _SCENE_RESOLUTION_CM) for v in b.centre_cm) if b.frame == WORLD_FRAME else None)
        for b in scene.blocks
    )
