"""The arm's frames for `/tf` and `/robot/tool_pose`: world -> base -> link1 ... link5.

Each transform is A_i (the DH link transform), so a viewer that chains
them (Foxglove's 3D panel) draws the arm; the tool pose is T_world^5.

>>> from rhino.config import load_default_config
>>> cfg = load_default_config()
>>> tf = link_frames(cfg, [0, 90, -90, 0, 0])
>>> [t.child_frame for t in tf.transforms]
['base', 'link1', 'link2', 'link3', 'link4', 'link5']
>>> rotation_to_quaternion_xyzw([[1, 0, 0], [0, 1, 0], [0, 0, 1]])
(0.0, 0.0, 0.0, 1.0)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from rhino.config import RobotConfig
from rhino.model.dh import link_transforms
from rhino.topics.messages import FrameTransform, FrameTransforms, ToolPose

WORLD_FRAME = "world"
BASE_FRAME = "base"


def link_frame(i: int) -> str:
    """The `/tf` name of DH frame i (1..n); frame n is the tool's."""
    return f"link{i}"


def rotation_to_quaternion_xyzw(r: npt.ArrayLike) -> tuple[float, float, float, float]:
    """A 3x3 rotation matrix to a unit quaternion (x, y, z, w) with w >= 0.

    Shepperd's method: pick the largest diagonal term so that no square root
    is taken of a number near zero.
    """
    m = np.asarray(r, dtype=float).tolist()
    trace = m[0][0] + m[1][1] + m[2][2]
    if trace > 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        w, x = 0.25 * s, (m[2][1] - m[1][2]) / s
        y, z = (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s
    elif m[0][0] > m[1][1] and m[0][0] > m[2][2]:
        s = 2.0 * math.sqrt(1.0 + m[0][0] - m[1][1] - m[2][2])
        w, x = (m[2][1] - m[1][2]) / s, 0.25 * s
        y, z = (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s
    elif m[1][1] > m[2][2]:
        s = 2.0 * math.sqrt(1.0 + m[1][1] - m[0][0] - m[2][2])
        w, x = (m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s
        y, z = 0.25 * s, (m[1][2] + m[2][1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m[2][2] - m[0][0] - m[1][1])
        w, x = (m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s
        y, z = (m[1][2] + m[2][1]) / s, 0.25 * s
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    return (x / norm + 0.0, y / norm + 0.0, z / norm + 0.0, w / norm + 0.0)


def _transform(parent: str, child: str, a: npt.NDArray[np.float64]) -> FrameTransform:
    t = a[:3, 3]
    return FrameTransform(
        parent, child, (float(t[0]), float(t[1]), float(t[2])), rotation_to_quaternion_xyzw(a[:3, :3])
    )


def link_frames(config: RobotConfig, angles_deg: Sequence[float]) -> FrameTransforms:
    """The `/tf` message for joint angles (deg): world -> base (offset), then each A_i."""
    base = np.eye(4)
    base[:3, 3] = config.base_origin_cm
    out = [_transform(WORLD_FRAME, BASE_FRAME, base)]
    parent = BASE_FRAME
    for i, a in enumerate(link_transforms(config.dh, angles_deg), start=1):
        child = link_frame(i)
        out.append(_transform(parent, child, a))
        parent = child
    return FrameTransforms(tuple(out))


def tool_pose(config: RobotConfig, angles_deg: Sequence[float], pitch_deg: float, roll_deg: float) -> ToolPose:
    """The `/robot/tool_pose` message: T_world^n as position (cm) and quaternion."""
    t = np.eye(4)
    for a in link_transforms(config.dh, angles_deg):
        t = t @ a
    p = t[:3, 3] + np.asarray(config.base_origin_cm, dtype=float)
    return ToolPose(
        (float(p[0]), float(p[1]), float(p[2])),
        rotation_to_quaternion_xyzw(t[:3, :3]),
        float(pitch_deg),
        float(roll_deg),
    )
