"""JSON schemas of every recorded topic, keyed by schema name.

`foxglove.*` schemas follow Foxglove's published field definitions (so its
panels recognise them): times as `{sec, nsec}`, lengths in metres, angles in
radians, rotations as quaternions, bytes as base64 strings. `rhino.*`
schemas are ours; their fields keep the lab's units and say so in the name
(`counts`, `angle_deg`, `position_cm`), so a reader needs no conversion table.

Joint states use `foxglove.JointStates` (timestamp + `joints[]` of name,
position, velocity, effort), the schema Foxglove defines for joint
positions, rather than ROS's `sensor_msgs/JointState`, which has no JSON form.

>>> SCHEMAS["foxglove.Log"]["properties"]["level"]["minimum"]
0
>>> sorted(SCHEMAS) == sorted(set(SCHEMAS))
True
"""

from __future__ import annotations

import json
from typing import Any

_TIME: dict[str, Any] = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
    },
    "required": ["sec", "nsec"],
}
_NUMBER = {"type": "number"}
_STRING = {"type": "string"}
_BOOL = {"type": "boolean"}
_INT = {"type": "integer"}
_UINT = {"type": "integer", "minimum": 0}


def _vec(*names: str, title: str) -> dict[str, Any]:
    return {
        "type": "object",
        "title": title,
        "properties": {n: _NUMBER for n in names},
        "required": list(names),
    }


_VECTOR3 = _vec("x", "y", "z", title="foxglove.Vector3")
_QUATERNION = _vec("x", "y", "z", "w", title="foxglove.Quaternion")


def _numbers(length: int | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"type": "array", "items": _NUMBER}
    if length is not None:
        out["minItems"] = out["maxItems"] = length
    return out


def _obj(title: str, description: str, props: dict[str, Any], optional: tuple[str, ...] = ()) -> dict[str, Any]:
    return {
        "title": title,
        "description": description,
        "type": "object",
        "properties": props,
        "required": [k for k in props if k not in optional],
    }


# What the live Vision pane showed with a frame's objects (optional: older recordings lack them).
_OPT_INT = {"type": ["integer", "null"]}
_VISION_SETTINGS: dict[str, Any] = {
    "source": _STRING,
    "min_area_px": _OPT_INT,
    "min_area_auto": _BOOL,
    "noise_count": _OPT_INT,
    "threshold_mode": _STRING,
    "objects_filter": _STRING,
    "color_mode": _BOOL,
    "roi_rc": {"oneOf": [{"type": "array", "items": _INT, "minItems": 4, "maxItems": 4}, {"type": "null"}]},
    "undistort": _BOOL,
    "fixed_threshold": _OPT_INT,
    "max_area_px": _OPT_INT,
    "block_edge_px": {"type": ["number", "null"]},
    "histogram": {"type": "array", "items": _UINT},
}


_FRAME_TRANSFORM = _obj(
    "foxglove.FrameTransform",
    "A transform between two reference frames in 3D space",
    {
        "timestamp": _TIME,
        "parent_frame_id": _STRING,
        "child_frame_id": _STRING,
        "translation": _VECTOR3,
        "rotation": _QUATERNION,
    },
)

_POSE = _obj("foxglove.Pose", "A position and orientation in 3D space", {"position": _VECTOR3, "orientation": _QUATERNION})
_DURATION = {**_TIME, "title": "duration"}
_COLOR = _vec("r", "g", "b", "a", title="foxglove.Color")
_ANY_ITEMS = {"type": "array", "items": {"type": "object"}}  # primitives we never write: left open

# Foxglove's SceneUpdate, in full where we write it (cubes; deletions to clear the last scene).
_SCENE_UPDATE = _obj(
    "foxglove.SceneUpdate",
    "An update to the entities displayed in a 3D scene",
    {
        "deletions": {
            "type": "array",
            "items": _obj(
                "foxglove.SceneEntityDeletion",
                "Command to remove previously published entities",
                {"timestamp": _TIME, "type": {"type": "integer", "enum": [0, 1],
                                              "description": "0 matching id, 1 all"}, "id": _STRING},
            ),
        },
        "entities": {
            "type": "array",
            "items": _obj(
                "foxglove.SceneEntity",
                "A visual element in a 3D scene",
                {
                    "timestamp": _TIME,
                    "frame_id": _STRING,
                    "id": _STRING,
                    "lifetime": _DURATION,
                    "frame_locked": _BOOL,
                    "metadata": {"type": "array", "items": _obj("foxglove.KeyValuePair", "A key with its value",
                                                                 {"key": _STRING, "value": _STRING})},
                    "arrows": _ANY_ITEMS,
                    "cubes": {"type": "array", "items": _obj(
                        "foxglove.CubePrimitive", "A primitive representing a cube or rectangular prism",
                        {"pose": _POSE, "size": _VECTOR3, "color": _COLOR})},
                    "spheres": _ANY_ITEMS,
                    "cylinders": _ANY_ITEMS,
                    "lines": _ANY_ITEMS,
                    "triangles": _ANY_ITEMS,
                    "texts": _ANY_ITEMS,
                    "models": _ANY_ITEMS,
                },
            ),
        },
    },
)

SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.SceneUpdate": _SCENE_UPDATE,
    "foxglove.JointStates": _obj(
        "foxglove.JointStates",
        "The state of a set of joints at a given time (radians)",
        {
            "timestamp": _TIME,
            "joints": {
                "type": "array",
                "items": _obj(
                    "foxglove.JointState",
                    "The state of a single joint",
                    {"name": _STRING, "position": _NUMBER, "velocity": _NUMBER, "effort": _NUMBER},
                    optional=("position", "velocity", "effort"),
                ),
            },
        },
    ),
    "foxglove.FrameTransforms": _obj(
        "foxglove.FrameTransforms",
        "An array of FrameTransform messages",
        {"transforms": {"type": "array", "items": _FRAME_TRANSFORM}},
    ),
    "foxglove.PoseInFrame": _obj(
        "foxglove.PoseInFrame",
        "A timestamped pose in a named frame; pitch_rad and roll_rad are the lab's tool angles",
        {
            "timestamp": _TIME,
            "frame_id": _STRING,
            "pose": _obj(
                "foxglove.Pose",
                "A position and orientation in 3D space",
                {"position": _VECTOR3, "orientation": _QUATERNION},
            ),
            "pitch_rad": _NUMBER,
            "roll_rad": _NUMBER,
        },
        optional=("pitch_rad", "roll_rad"),
    ),
    "foxglove.CompressedImage": _obj(
        "foxglove.CompressedImage",
        "A compressed image",
        {
            "timestamp": _TIME,
            "frame_id": _STRING,
            "data": {"type": "string", "contentEncoding": "base64"},
            "format": {"type": "string", "enum": ["jpeg", "png", "webp", "avif"]},
        },
    ),
    "foxglove.CameraCalibration": _obj(
        "foxglove.CameraCalibration",
        "Camera calibration parameters",
        {
            "timestamp": _TIME,
            "frame_id": _STRING,
            "width": _UINT,
            "height": _UINT,
            "distortion_model": _STRING,
            "D": _numbers(),
            "K": _numbers(9),
            "R": _numbers(9),
            "P": _numbers(12),
        },
    ),
    "foxglove.Log": _obj(
        "foxglove.Log",
        "A log message",
        {
            "timestamp": _TIME,
            "level": {"type": "integer", "minimum": 0, "maximum": 5,
                      "description": "0 unknown, 1 debug, 2 info, 3 warning, 4 error, 5 fatal"},
            "message": _STRING,
            "name": _STRING,
            "file": _STRING,
            "line": _UINT,
        },
    ),
    "rhino.EncoderState": _obj(
        "rhino.EncoderState",
        "Encoder counts and status of the controller's motors A-F",
        {
            "timestamp": _TIME,
            "error": _STRING,
            "estopped": _BOOL,
            "busy": _STRING,
            "motors": {
                "type": "array",
                "items": _obj(
                    "rhino.MotorStatus",
                    "One motor",
                    {
                        "letter": {"type": "string", "pattern": "^[A-H]$"},
                        "counts": _INT,
                        "moving": _BOOL,
                        "stalled": _BOOL,
                        "limit_switch_closed": _BOOL,
                        "error": _STRING,
                        "target_counts": {"type": ["integer", "null"]},
                    },
                    optional=("target_counts",),
                ),
            },
        },
        optional=("estopped", "busy"),  # recordings made before they were recorded
    ),
    "rhino.ControllerCommand": _obj(
        "rhino.ControllerCommand",
        "One command sent to the controller (without its CR) and the reply",
        {"timestamp": _TIME, "text": _STRING, "reply": _STRING, "source": _STRING, "protocol": _STRING},
    ),
    "rhino.PendantEvent": _obj(
        "rhino.PendantEvent",
        "A teach-pendant key event",
        {
            "timestamp": _TIME,
            "key": _STRING,
            "action": {"type": "string", "enum": ["press", "release", "repeat"]},
            "command": _STRING,
        },
    ),
    "rhino.ProgramRun": _obj(
        "rhino.ProgramRun",
        "Progress of a program run",
        {
            "timestamp": _TIME,
            "program": _STRING,
            "event": {"type": "string", "enum": ["start", "step", "pause", "idle", "end", "abort", "error"]},
            "step_index": _UINT,
            "step_count": _UINT,
            "detail": _STRING,
        },
    ),
    "rhino.RunListing": _obj(
        "rhino.RunListing",
        "What is taught or about to run: a program's steps, or a Tower of Hanoi run",
        {
            "timestamp": _TIME,
            "kind": {"type": "string", "enum": ["program", "hanoi"]},
            "name": _STRING,
            "steps": {"type": "array", "items": _STRING},
            "block_count": _UINT,
            "start_base": _UINT,
            "destination_base": _UINT,
        },
    ),
    "rhino.SimWorld": _obj(
        "rhino.SimWorld",
        "The simulator's ground truth (cm, deg, world frame)",
        {
            "timestamp": _TIME,
            "true_angles_deg": _numbers(),
            "tool_position_cm": _numbers(3),
            "tool_pitch_deg": _NUMBER,
            "tool_roll_deg": _NUMBER,
            "gripper_opening_cm": _NUMBER,
            "held_block": _STRING,
            "blocks": {
                "type": "array",
                "items": _obj(
                    "rhino.SimBlock",
                    "A block on the table",
                    {"block_id": _STRING, "position_cm": _numbers(3), "colour": _STRING,
                     "size_cm": _NUMBER, "held": _BOOL},
                ),
            },
            "collisions": {"type": "array", "items": _STRING},
            "violations": {"type": "array", "items": _STRING},
        },
    ),
    "rhino.VisionObjects": _obj(
        "rhino.VisionObjects",
        "Objects found in one frame: centroid (row, col), area (px), world xy (cm) once calibrated",
        {
            "timestamp": _TIME,
            "threshold": {"type": ["integer", "null"]},
            "objects": {
                "type": "array",
                "items": _obj(
                    "rhino.DetectedObject",
                    "One labelled object",
                    {
                        "label": _INT,
                        "centroid_row": _NUMBER,
                        "centroid_col": _NUMBER,
                        "area_px": _UINT,
                        "colour": _STRING,
                        "world_xy_cm": {"oneOf": [_numbers(2), {"type": "null"}]},
                    },
                ),
            },
            **_VISION_SETTINGS,
        },
        optional=tuple(_VISION_SETTINGS),
    ),
    "rhino.TableCalibration": _obj(
        "rhino.TableCalibration",
        "Lab 6 pixel -> table calibration (manual C.3)",
        {
            "timestamp": _TIME,
            "o_row": _NUMBER,
            "o_col": _NUMBER,
            "beta_px_per_cm": _NUMBER,
            "theta_deg": _NUMBER,
            "tx_cm": _NUMBER,
            "ty_cm": _NUMBER,
            "rows_px": _UINT,
            "cols_px": _UINT,
            "block_top_cm": _NUMBER,
            "rms_cm": _NUMBER,
        },
        optional=("rows_px", "cols_px", "block_top_cm", "rms_cm"),
    ),
    "rhino.TableHomography": _obj(
        "rhino.TableHomography",
        "Lab 6 pixel -> table homography: [x_w, y_w, 1] ~ H [row, col, 1], cm on the block-top plane",
        {
            "timestamp": _TIME,
            "h": _numbers(9),
            "rms_cm": _NUMBER,
            "block_top_cm": _NUMBER,
        },
    ),
    "rhino.PickPlaceRequest": _obj(
        "rhino.PickPlaceRequest",
        "A click on the camera view as a world point on the block-top plane: pick or place (lab 6.4.3)",
        {
            "timestamp": _TIME,
            "kind": {"type": "string", "enum": ["pick", "place"]},
            "x_cm": _NUMBER,
            "y_cm": _NUMBER,
            "row": _NUMBER,
            "col": _NUMBER,
            "object_id": {"type": ["integer", "null"]},
            "occupied_world_cm": {"type": "array", "items": _numbers(2)},
            "level": _UINT,
        },
    ),
    "rhino.PickPlaceOutcome": _obj(
        "rhino.PickPlaceOutcome",
        "What became of a pick or place request (world cm)",
        {
            "timestamp": _TIME,
            "kind": {"type": "string", "enum": ["pick", "place"]},
            "accepted": _BOOL,
            "message": _STRING,
            "final_world_cm": {"oneOf": [_numbers(3), {"type": "null"}]},
            "state": {"type": "string", "enum": ["refused", "started", "done", "failed", "stopped"]},
        },
    ),
    "rhino.PaneState": _obj(
        "rhino.PaneState",
        "What a pane shows that no other topic carries, as name -> text (replay restores it)",
        {
            "timestamp": _TIME,
            "pane": _STRING,
            "fields": {"type": "object", "additionalProperties": _STRING},
        },
    ),
    "rhino.StationStatus": _obj(
        "rhino.StationStatus",
        "A lab-room station's state, its heartbeat on the network (8 Hz; not recorded)",
        {
            "timestamp": _TIME,
            "station": _STRING,
            "robot": _STRING,
            "state": _STRING,
            "estopped": _BOOL,
            "last_error": _STRING,
            "recording": _STRING,
            "joint_names": {"type": "array", "items": _STRING},
            "angles_deg": {"type": "array", "items": _NUMBER},
            "estop_by": _STRING,
        },
    ),
}


def schema_bytes(name: str) -> bytes:
    """The schema as stored in the MCAP Schema record (encoding "jsonschema")."""
    return json.dumps(SCHEMAS[name], separators=(",", ":"), sort_keys=True).encode()
