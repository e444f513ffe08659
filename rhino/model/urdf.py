"""A URDF of the configured arm: its DH table, joint limits and simple link shapes.

URDF speaks metres and radians (so do Foxglove and ROS); the config's cm and
deg are converted here, and only here, for this file. Each DH row
A_i = Rz(q_i) C_i, with the constant part C_i = Rz(theta_offset) Tz(d) Tx(a) Rx(alpha),
so URDF joint i turns about the z axis of its parent link and joint i+1's
origin is C_i. The URDF links are therefore the DH frames before their own
rotation is added: `xr4_link<i>` = frame i-1 turned by q_i, and `xr4_tool`
(fixed, origin C_5) is DH frame 5, the tool point that `rhino-lab fk` computes.
They carry an `xr4_` prefix so that no name collides with the `/tf` frames
(`base`, `link1`..`link5` are the DH frames themselves); only `world` is
shared, so the model stands where `/tf` puts the arm.

Joint names are those of `/robot/joint_states` (`rhino.topics.messages.JOINT_NAMES`),
so a viewer that loads the URDF animates it from the joint states.

>>> from rhino.config import load_default_config
>>> text = urdf_text(load_default_config())
>>> import xml.etree.ElementTree as ET
>>> robot = ET.fromstring(text)
>>> [j.get("name") for j in robot.iter("joint") if j.get("type") != "fixed"]
['joint1', 'joint2', 'joint3', 'joint4', 'joint5']
>>> robot.find("joint[@name='joint2']/limit").get("upper")   # 135 deg
'2.356194490192'
>>> robot.find("joint[@name='joint3']/origin").get("xyz")    # a2 = 22.86 cm along x
'0.2286 0 0'
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from rhino.config import RobotConfig
from rhino.model.dh import DHRow
from rhino.model.frames import WORLD_FRAME
from rhino.numbers import CM_PER_M
from rhino.topics.messages import JOINT_NAMES

URDF_PREFIX = "xr4_"
BASE_LINK = URDF_PREFIX + "base"
TOOL_LINK = URDF_PREFIX + "tool"
URDF_MEDIA_TYPE = "application/xml"
URDF_FILE_NAME = "robot.urdf"
# A prismatic joint from a --dh table has no limits in the config: the longest length a
# config may give (rhino.numbers' +-1000 cm) bounds it.
_PRISMATIC_TRAVEL_M = 10.0


@dataclass(frozen=True)
class LinkShapes:
    """Sizes (cm) of the simple shapes drawn for the arm: close to a real XR-4, not a CAD model.

    The base is a box of `base_side_cm` square (the world origin of the lab sits
    at its corner, 11 cm from the waist axis each way, xr4.toml [world]); each
    link is a box of `link_width_cm` x `link_height_cm` from one joint to the next
    (a cylinder of `column_radius_cm` for a segment along its own joint's axis, like
    the waist column); the gripper is a palm and two fingers that end at the tool point.
    """

    # The base and the waist column.
    base_side_cm: float = 22.0
    base_height_cm: float = 8.0
    column_radius_cm: float = 5.5
    # The arm's links, joint to joint.
    link_width_cm: float = 5.0
    link_height_cm: float = 3.5
    # The gripper: a palm and two fingers.
    palm_radius_cm: float = 2.5
    finger_length_cm: float = 5.0
    finger_width_cm: float = 1.5
    finger_thickness_cm: float = 0.8
    finger_gap_cm: float = 2.5


def _num(v: float) -> str:
    """Shortest form to 1e-12 (a picometre, a picoradian): no "-0", no "1e-17" from cos(90 deg)."""
    v = round(float(v), 12) + 0.0
    return repr(v + 0.0).removesuffix(".0") if v == int(v) and abs(v) < 1e15 else repr(v)


def _nums(*vs: float) -> str:
    return " ".join(_num(v) for v in vs)


def _constant_part(row: DHRow) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """C_i = Rz(off) Tz(d) Tx(a) Rx(alpha) as (xyz in m, rpy in rad); URDF rpy is Rz(y) Ry(p) Rx(r)."""
    off_rad = math.radians(row.theta_offset_deg)
    a_m, d_m = row.a_cm / CM_PER_M, row.d_cm / CM_PER_M
    return (a_m * math.cos(off_rad), a_m * math.sin(off_rad), d_m), (math.radians(row.alpha_deg), 0.0, off_rad)


def _origin(parent: ET.Element, xyz: tuple[float, ...], rpy: tuple[float, ...] = (0.0, 0.0, 0.0)) -> None:
    ET.SubElement(parent, "origin", xyz=_nums(*xyz), rpy=_nums(*rpy))


def _visual(link: ET.Element, name: str, xyz: tuple[float, ...], rpy: tuple[float, ...],
            shape: str, colour: str, **size_m: float) -> None:
    visual = ET.SubElement(link, "visual", name=name)
    _origin(visual, xyz, rpy)
    geometry = ET.SubElement(visual, "geometry")
    if shape == "box":
        ET.SubElement(geometry, "box", size=_nums(size_m["x"], size_m["y"], size_m["z"]))
    else:
        ET.SubElement(geometry, "cylinder", radius=_num(size_m["radius"]), length=_num(size_m["length"]))
    ET.SubElement(visual, "material", name=colour)


def _segment(link: ET.Element, name: str, to_m: tuple[float, float, float], shapes: LinkShapes) -> None:
    """A box (or a cylinder along z) from the link's origin to the next joint's origin."""
    x, y, z = to_m
    length = math.sqrt(x * x + y * y + z * z)
    if length < 1e-4:
        return
    middle = (x / 2, y / 2, z / 2)
    across = math.hypot(x, y)
    if across < 1e-9:  # along the joint's own axis: a column
        r = shapes.column_radius_cm / CM_PER_M
        _visual(link, name, middle, (0.0, 0.0, 0.0), "cylinder", "rhino_grey", radius=r, length=length)
        return
    # The box's x axis along the segment: Rz(yaw) Ry(pitch) takes x to (x, y, z) / length.
    rpy = (0.0, math.atan2(-z, across), math.atan2(y, x))
    _visual(link, name, middle, rpy, "box", "rhino_orange", x=length,
            y=shapes.link_width_cm / CM_PER_M, z=shapes.link_height_cm / CM_PER_M)


def _gripper(link: ET.Element, tool_m: tuple[float, float, float], shapes: LinkShapes) -> None:
    """Palm from the wrist to the fingers, two fingers ending at the tool point (in xr4_link5)."""
    x, y, z = tool_m
    finger_m = shapes.finger_length_cm / CM_PER_M
    palm_m = max(z - finger_m, 0.0)
    if palm_m > 1e-4:
        _visual(link, "palm", (x, y, palm_m / 2), (0.0, 0.0, 0.0), "cylinder", "rhino_grey",
                radius=shapes.palm_radius_cm / CM_PER_M, length=palm_m)
    half_gap_m = (shapes.finger_gap_cm + shapes.finger_thickness_cm) / 2 / CM_PER_M
    for side, sign in (("finger_left", 1.0), ("finger_right", -1.0)):
        _visual(link, side, (x + sign * half_gap_m, y, z - finger_m / 2), (0.0, 0.0, 0.0), "box", "rhino_black",
                x=shapes.finger_thickness_cm / CM_PER_M, y=shapes.finger_width_cm / CM_PER_M, z=finger_m)


def _joint_velocity_rad_s(config: RobotConfig, joint: int) -> float:
    """The speed of the motor that turns `joint` last in its encoder sum (C: 2+3+4 is joint 4's)."""
    for m in config.motors.values():
        if m.follows and max(m.follows) == joint and m.counts_per_deg:
            return math.radians(m.speed_counts_per_s / abs(m.counts_per_deg))
    return 1.0


def _fixed_joint(robot: ET.Element, name: str, parent: str, child: str,
                 xyz: tuple[float, ...], rpy: tuple[float, ...] = (0.0, 0.0, 0.0)) -> None:
    joint = ET.SubElement(robot, "joint", name=name, type="fixed")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    _origin(joint, xyz, rpy)


def urdf_text(config: RobotConfig, shapes: LinkShapes = LinkShapes()) -> str:
    """The URDF (XML text) of `config`'s arm on the lab table, rooted at the `world` frame."""
    rows = config.dh.rows
    robot = ET.Element("robot", name=config.name)
    robot.append(ET.Comment(f" generated by rhino-lab from {config.source}; metres, radians "))
    for name, rgba in (("rhino_orange", "0.93 0.55 0.15 1"), ("rhino_grey", "0.55 0.55 0.58 1"),
                       ("rhino_black", "0.12 0.12 0.12 1")):
        ET.SubElement(ET.SubElement(robot, "material", name=name), "color", rgba=rgba)

    ET.SubElement(robot, "link", name=WORLD_FRAME)
    base = ET.SubElement(robot, "link", name=BASE_LINK)
    side_m, height_m = shapes.base_side_cm / CM_PER_M, shapes.base_height_cm / CM_PER_M
    _visual(base, "base", (0.0, 0.0, height_m / 2), (0.0, 0.0, 0.0), "box", "rhino_grey",
            x=side_m, y=side_m, z=height_m)
    _fixed_joint(robot, "world_to_base", WORLD_FRAME, BASE_LINK,
                 tuple(v / CM_PER_M for v in config.base_origin_cm))

    parent, parent_origin = BASE_LINK, ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    for i, (row, joint_name) in enumerate(zip(rows, JOINT_NAMES, strict=True), start=1):
        link_name = f"{URDF_PREFIX}link{i}"
        link = ET.SubElement(robot, "link", name=link_name)
        to_next, _ = _constant_part(row)
        if i < len(rows):
            _segment(link, f"link{i}", to_next, shapes)
        else:
            _gripper(link, to_next, shapes)
        limits = config.limits_deg[i - 1] if config.limits_deg is not None else None
        if row.joint_type == "prismatic":
            kind, low, high = "prismatic", -_PRISMATIC_TRAVEL_M, _PRISMATIC_TRAVEL_M
        elif limits is None:
            kind, low, high = "continuous", None, None
        else:
            kind, low, high = "revolute", math.radians(limits[0]), math.radians(limits[1])
        joint = ET.SubElement(robot, "joint", name=joint_name, type=kind)
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=link_name)
        _origin(joint, *parent_origin)
        ET.SubElement(joint, "axis", xyz="0 0 1")
        # No torque figures for the Rhino's motors: effort 0 means "not given".
        limit = {"effort": "0", "velocity": _num(_joint_velocity_rad_s(config, i))}
        if low is not None and high is not None:
            limit |= {"lower": _num(low), "upper": _num(high)}
        ET.SubElement(joint, "limit", limit)
        parent, parent_origin = link_name, _constant_part(row)
    _fixed_joint(robot, "tool", parent, TOOL_LINK, *parent_origin)
    ET.SubElement(robot, "link", name=TOOL_LINK)

    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"
