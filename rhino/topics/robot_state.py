"""Publishing one robot state on the bus: encoders, joint states, /tf, tool pose, sim truth.

`publish_robot_state` takes any snapshot-like object with
`status` (`counts`, `moving`, `stalled`, `limit_switches`, `error`),
`angles_deg` (five joint angles), `pose` (None, or `pitch_deg` and `roll_deg`)
and `truth` (None, or the simulator's ground truth, see `SimWorld.from_truth`),
so the controller side needs no bus code of its own.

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

from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.model.frames import link_frames, tool_pose
from rhino.topics.bus import ENCODERS, JOINT_STATES, SIM_WORLD, TF, TOOL_POSE, Bus, Envelope
from rhino.topics.messages import EncoderState, JointStates, SimWorld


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
        out.append(bus.publish(SIM_WORLD, SimWorld.from_truth(snapshot.truth), t))
    return out
