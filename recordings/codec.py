"""Bus messages <-> JSON message bytes, in Foxglove's conventions.

`encode` turns a `rhino.topics.messages` value into the JSON that a recording
stores (metres, radians, quaternions, `{sec, nsec}`, base64 bytes for the
`foxglove.*` schemas; the lab's unit-named fields for `rhino.*`); `decode`
is its inverse, so replay publishes the same types the live app does.

>>> from rhino.topics.messages import JointStates
>>> data = encode("foxglove.JointStates", JointStates.from_angles_deg([0, 90, 0, 0, 0]), 1_500_000_000)
>>> json.loads(data)["joints"][1]["position"] == math.pi / 2
True
>>> decode("foxglove.JointStates", data).angles_deg
(0.0, 90.0, 0.0, 0.0, 0.0)
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from recordings.errors import RecordingError
from recordings.finite_json import NOT_FINITE, loads_finite
from recordings.foxglove_values import floats, int_or_none, quat, rgba, stamp, unquat, vec_cm, vec_m
from recordings.images import RecentFrames, decode_image, encode_image
from rhino.topics.messages import (
    LOG_LEVELS,
    ControllerCommand,
    EncoderState,
    FrameTransform,
    FrameTransforms,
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
    SceneBlock,
    SimBlock,
    SimScene,
    SimWorld,
    ToolPose,
)
from rhino.topics.station_status import StationStatus
from rhino.topics.vision_messages import (
    CameraFrame,
    CameraIntrinsics,
    DetectedObject,
    TableCalibration,
    TableHomography,
    VisionObjects,
)
from vision.scene import Pegboard
from vision.sim_view import colour_bgr


class DecodeError(RecordingError):
    """A message's bytes do not match its schema (another writer's file, or damage)."""


@dataclass(frozen=True)
class ImageOptions:
    """How camera frames are stored: JPEG at `jpeg_quality` (1-100), PNG when captured."""

    jpeg_quality: int = 75
    png_compression: int = 3


DEFAULT_IMAGES = ImageOptions()


# --------------------------------------------------------------- per schema
def _joint_states(m: JointStates, t: dict) -> dict:
    joints = []
    for j in m.joints:
        d: dict[str, Any] = {"name": j.name, "position": math.radians(j.angle_deg)}
        if j.velocity_deg_s is not None:
            d["velocity"] = math.radians(j.velocity_deg_s)
        joints.append(d)
    return {"timestamp": t, "joints": joints}


def _joint_states_back(d: dict) -> JointStates:
    return JointStates(
        tuple(
            JointState(
                str(j["name"]),
                math.degrees(float(j.get("position", 0.0))),
                math.degrees(float(j["velocity"])) if "velocity" in j else None,
            )
            for j in d["joints"]
        )
    )


def _tf(m: FrameTransforms, t: dict) -> dict:
    return {
        "transforms": [
            {
                "timestamp": t,
                "parent_frame_id": f.parent_frame,
                "child_frame_id": f.child_frame,
                "translation": vec_m(f.translation_cm),
                "rotation": quat(f.rotation_xyzw),
            }
            for f in m.transforms
        ]
    }


def _tf_back(d: dict) -> FrameTransforms:
    return FrameTransforms(
        tuple(
            FrameTransform(
                str(f["parent_frame_id"]), str(f["child_frame_id"]), vec_cm(f["translation"]), unquat(f["rotation"])
            )
            for f in d["transforms"]
        )
    )


def _pose(m: ToolPose, t: dict) -> dict:
    return {
        "timestamp": t,
        "frame_id": m.frame,
        "pose": {"position": vec_m(m.position_cm), "orientation": quat(m.rotation_xyzw)},
        "pitch_rad": math.radians(m.pitch_deg),
        "roll_rad": math.radians(m.roll_deg),
    }


def _pose_back(d: dict) -> ToolPose:
    return ToolPose(
        vec_cm(d["pose"]["position"]),
        unquat(d["pose"]["orientation"]),
        math.degrees(float(d.get("pitch_rad", 0.0))),
        math.degrees(float(d.get("roll_rad", 0.0))),
        str(d.get("frame_id", "")),
    )


def _log(m: LogLine, t: dict) -> dict:
    level = LOG_LEVELS.index(m.level) if m.level in LOG_LEVELS else 0
    return {"timestamp": t, "level": level, "message": m.text, "name": m.name, "file": m.file, "line": m.line}


def _log_back(d: dict) -> LogLine:
    level = int(d.get("level", 0))
    return LogLine(
        str(d["message"]),
        LOG_LEVELS[level] if 0 <= level < len(LOG_LEVELS) else "unknown",
        str(d.get("name", "")),
        str(d.get("file", "")),
        int(d.get("line", 0)),
    )


def _intrinsics(m: CameraIntrinsics, t: dict) -> dict:
    p = list(m.p) if m.p else [*m.k[0:3], 0.0, *m.k[3:6], 0.0, *m.k[6:9], 0.0]
    return {
        "timestamp": t, "frame_id": m.frame_id, "width": m.width, "height": m.height,
        "distortion_model": m.distortion_model, "D": list(m.d), "K": list(m.k), "R": list(m.r), "P": p,
    }


def _intrinsics_back(d: dict) -> CameraIntrinsics:
    return CameraIntrinsics(
        int(d["width"]), int(d["height"]), floats(d["K"]), floats(d.get("D", ())),
        str(d.get("distortion_model", "")), floats(d.get("R", ())), floats(d.get("P", ())),
        str(d.get("frame_id", "")),
    )


def _homography(m: TableHomography, t: dict) -> dict:
    return {"timestamp": t, "h": list(m.h), "rms_cm": m.rms_cm, "block_top_cm": m.block_top_cm}


def _homography_back(d: dict) -> TableHomography:
    return TableHomography(floats(d["h"]), float(d.get("rms_cm", 0.0)), float(d.get("block_top_cm", 0.0)))


def _encoders(m: EncoderState, t: dict) -> dict:
    return {"timestamp": t, "error": m.error, "estopped": m.estopped, "busy": m.busy,
            "motors": [vars(mm).copy() for mm in m.motors]}


def _encoders_back(d: dict) -> EncoderState:
    return EncoderState(tuple(MotorStatus(**mm) for mm in d["motors"]), str(d.get("error", "")),
                        bool(d.get("estopped", False)), str(d.get("busy", "")))


def _pane_state_back(d: dict) -> PaneState:
    fields = d.get("fields", {})
    if not isinstance(fields, dict):
        raise TypeError(f"fields is a {type(fields).__name__}, not an object")
    return PaneState(str(d["pane"]), tuple((str(k), str(v)) for k, v in fields.items()))


def _sim(m: SimWorld, t: dict) -> dict:
    return {
        "timestamp": t,
        "true_angles_deg": list(m.true_angles_deg),
        "tool_position_cm": list(m.tool_position_cm),
        "tool_pitch_deg": m.tool_pitch_deg,
        "tool_roll_deg": m.tool_roll_deg,
        "gripper_opening_cm": m.gripper_opening_cm,
        "held_block": m.held_block,
        "blocks": [
            {"block_id": b.block_id, "position_cm": list(b.position_cm), "colour": b.colour,
             "size_cm": b.size_cm, "held": b.held}
            for b in m.blocks
        ],
        "collisions": list(m.collisions),
        "violations": list(m.violations),
    }


def _sim_back(d: dict) -> SimWorld:
    return SimWorld(
        floats(d["true_angles_deg"]),
        floats(d["tool_position_cm"]),  # type: ignore[arg-type]  # the recorder wrote 3 numbers; the length goes unchecked, as before
        float(d["tool_pitch_deg"]),
        float(d["tool_roll_deg"]),
        float(d["gripper_opening_cm"]),
        str(d["held_block"]),
        tuple(
            SimBlock(str(b["block_id"]), floats(b["position_cm"]), str(b["colour"]),  # type: ignore[arg-type]  # 3 numbers, length unchecked
                     float(b["size_cm"]), bool(b["held"]))
            for b in d["blocks"]
        ),
        tuple(str(c) for c in d["collisions"]),
        tuple(str(v) for v in d["violations"]),
    )


def _vision(m: VisionObjects, t: dict) -> dict:
    objs = []
    for o in m.objects:
        od = vars(o).copy()
        od["world_xy_cm"] = list(o.world_xy_cm) if o.world_xy_cm is not None else None
        objs.append(od)
    settings = {k: v for k, v in vars(m).items() if k not in ("objects", "threshold")}
    settings["roi_rc"] = None if m.roi_rc is None else list(m.roi_rc)
    settings["histogram"] = list(m.histogram)
    return {"timestamp": t, "threshold": m.threshold, "objects": objs, **settings}


def _vision_back(d: dict) -> VisionObjects:
    objs = []
    for o in d["objects"]:
        xy = o.get("world_xy_cm")
        objs.append(
            DetectedObject(
                int(o["label"]), float(o["centroid_row"]), float(o["centroid_col"]), int(o["area_px"]),
                str(o.get("colour", "")), floats(xy) if xy is not None else None,  # type: ignore[arg-type]  # 2 numbers, length unchecked
            )
        )
    roi = d.get("roi_rc")
    # The pane's settings (issue 15); an older recording has none: the defaults.
    return VisionObjects(
        tuple(objs), d.get("threshold"),
        source=str(d.get("source", "")),
        min_area_px=int_or_none(d.get("min_area_px")),
        min_area_auto=bool(d.get("min_area_auto", True)),
        noise_count=int_or_none(d.get("noise_count")),
        threshold_mode=str(d.get("threshold_mode", "otsu")),
        objects_filter=str(d.get("objects_filter", "any")),
        color_mode=bool(d.get("color_mode", False)),
        roi_rc=None if roi is None else tuple(int(v) for v in roi),  # type: ignore[arg-type]  # 4 numbers, length unchecked
        undistort=bool(d.get("undistort", False)),
        fixed_threshold=int_or_none(d.get("fixed_threshold")),
        max_area_px=int_or_none(d.get("max_area_px")),
        block_edge_px=None if d.get("block_edge_px") is None else float(d["block_edge_px"]),
        histogram=tuple(int(v) for v in d.get("histogram", ())),
    )


def _pick_place(m: PickPlaceRequest, t: dict) -> dict:
    return {"timestamp": t, **vars(m), "occupied_world_cm": [list(p) for p in m.occupied_world_cm]}


def _pick_place_back(d: dict) -> PickPlaceRequest:
    oid = d.get("object_id")
    return PickPlaceRequest(
        str(d["kind"]), float(d["x_cm"]), float(d["y_cm"]), float(d["row"]), float(d["col"]),
        None if oid is None else int(oid),
        tuple(floats(p) for p in d.get("occupied_world_cm", ())),  # type: ignore[misc]  # pairs, length unchecked
        int(d.get("level", 1)),
    )


def _outcome(m: PickPlaceOutcome, t: dict) -> dict:
    final = list(m.final_world_cm) if m.final_world_cm is not None else None
    return {"timestamp": t, **vars(m), "final_world_cm": final}


def _outcome_back(d: dict) -> PickPlaceOutcome:
    final = d.get("final_world_cm")
    return PickPlaceOutcome(str(d["kind"]), bool(d["accepted"]), str(d["message"]),
                            floats(final) if final is not None else None,  # type: ignore[arg-type]  # 3 numbers, length unchecked
                            str(d.get("state", "")))


def _run_listing_back(d: dict) -> RunListing:
    return RunListing(str(d["kind"]), str(d["name"]), tuple(str(s) for s in d.get("steps", ())),
                   int(d.get("block_count", 0)), int(d.get("start_base", 0)), int(d.get("destination_base", 0)))


# The table in the 3D view: the pegboard the simulated camera sees, as a thin slab under z = 0.
_TABLE_ID = "table"
_TABLE_THICKNESS_CM = 1.0
_ZERO_TIME = {"sec": 0, "nsec": 0}  # a lifetime of 0: the entity stays until deleted


def _station_status_back(d: dict[str, Any]) -> StationStatus:
    fields: dict[str, Any] = {k: v for k, v in d.items() if k != "timestamp"}
    fields["joint_names"] = tuple(str(n) for n in d["joint_names"])
    fields["angles_deg"] = floats(d["angles_deg"])
    return StationStatus(**fields)


def _entity(t: dict, entity_id: str, frame: str, centre_cm, rotation, size_cm, bgr, colour: str) -> dict:
    return {
        "timestamp": t, "frame_id": frame, "id": entity_id, "lifetime": _ZERO_TIME,
        "frame_locked": frame != "world",  # a held block rides with the tool frame
        "metadata": [{"key": "colour", "value": colour}],
        "arrows": [], "cubes": [{"pose": {"position": vec_m(centre_cm), "orientation": quat(rotation)},
                                 "size": vec_m(size_cm), "color": rgba(bgr)}],
        "spheres": [], "cylinders": [], "lines": [], "triangles": [], "texts": [], "models": [],
    }


def _scene(m: SimScene, t: dict) -> dict:
    """One update that replaces the whole scene: delete all, then the table and every block."""
    board = Pegboard()
    table = _entity(
        t, _TABLE_ID, "world",
        ((board.x_min_cm + board.x_max_cm) / 2, (board.y_min_cm + board.y_max_cm) / 2, -_TABLE_THICKNESS_CM / 2),
        (0.0, 0.0, 0.0, 1.0),
        (board.x_max_cm - board.x_min_cm, board.y_max_cm - board.y_min_cm, _TABLE_THICKNESS_CM),
        board.color_bgr, "pegboard",
    )
    blocks = [_entity(t, b.block_id, b.frame, b.centre_cm, b.rotation_xyzw, (b.size_cm,) * 3,
                      colour_bgr(b.colour), b.colour) for b in m.blocks]
    return {"deletions": [{"timestamp": t, "type": 1, "id": ""}], "entities": [table, *blocks]}


def _scene_back(d: dict) -> SimScene:
    blocks = []
    for e in d["entities"]:
        if e["id"] == _TABLE_ID or not e.get("cubes"):
            continue
        cube = e["cubes"][0]
        colour = next((kv["value"] for kv in e.get("metadata", ()) if kv["key"] == "colour"), "")
        blocks.append(SceneBlock(str(e["id"]), str(e["frame_id"]), vec_cm(cube["pose"]["position"]),
                                 unquat(cube["pose"]["orientation"]), vec_cm(cube["size"])[0], str(colour)))
    return SimScene(tuple(blocks))


def _flat(cls: type) -> tuple[Callable[[Any, dict], dict], Callable[[dict], Any]]:
    """For flat dataclasses of strings and numbers: the fields as they are."""

    def to_json(m: Any, t: dict) -> dict:
        return {"timestamp": t, **vars(m)}

    def from_json(d: dict) -> Any:
        return cls(**{k: v for k, v in d.items() if k != "timestamp"})

    return to_json, from_json


_CODECS: dict[str, tuple[Callable[[Any, dict], dict], Callable[[dict], Any]]] = {
    "foxglove.JointStates": (_joint_states, _joint_states_back),
    "foxglove.FrameTransforms": (_tf, _tf_back),
    "foxglove.PoseInFrame": (_pose, _pose_back),
    "foxglove.Log": (_log, _log_back),
    "foxglove.CameraCalibration": (_intrinsics, _intrinsics_back),
    "rhino.EncoderState": (_encoders, _encoders_back),
    "rhino.SimWorld": (_sim, _sim_back),
    "foxglove.SceneUpdate": (_scene, _scene_back),
    "rhino.VisionObjects": (_vision, _vision_back),
    "rhino.ControllerCommand": _flat(ControllerCommand),
    "rhino.PendantEvent": _flat(PendantEvent),
    "rhino.ProgramRun": _flat(ProgramRun),
    "rhino.RunListing": (lambda m, t: {"timestamp": t, **vars(m), "steps": list(m.steps)}, _run_listing_back),
    "rhino.TableCalibration": _flat(TableCalibration),
    "rhino.TableHomography": (_homography, _homography_back),
    "rhino.PickPlaceRequest": (_pick_place, _pick_place_back),
    "rhino.PickPlaceOutcome": (_outcome, _outcome_back),
    "rhino.PaneState": (lambda m, t: {"timestamp": t, "pane": m.pane, "fields": dict(m.fields)}, _pane_state_back),
    "rhino.StationStatus": (lambda m, t: {"timestamp": t, **vars(m), "joint_names": list(m.joint_names),
                                          "angles_deg": list(m.angles_deg)}, _station_status_back),
}

IMAGE_SCHEMA = "foxglove.CompressedImage"


def known_schema(name: str) -> bool:
    return name in _CODECS or name == IMAGE_SCHEMA


def to_json(schema_name: str, message: Any, log_time_ns: int, images: ImageOptions = DEFAULT_IMAGES) -> dict:
    """The JSON object stored for `message` (before serialisation)."""
    t = stamp(log_time_ns)
    if schema_name == IMAGE_SCHEMA:
        frame: CameraFrame = message
        fmt = "png" if frame.captured else "jpeg"
        data = encode_image(frame.image_bgr, fmt, images.jpeg_quality, images.png_compression)
        return {"timestamp": t, "frame_id": frame.frame_id, "format": fmt,
                "data": base64.b64encode(data).decode("ascii")}
    return _CODECS[schema_name][0](message, t)


def encode(schema_name: str, message: Any, log_time_ns: int, images: ImageOptions = DEFAULT_IMAGES) -> bytes:
    """The message bytes (compact JSON, UTF-8).

    A camera frame is encoded once for the recorder and the live server together
    (`_recent_images`): the JPEG is most of what either spends on it.
    """
    if schema_name == IMAGE_SCHEMA:
        return _recent_images.bytes_of(message, (int(log_time_ns), images),
                                       lambda: _dumps(to_json(schema_name, message, log_time_ns, images)))
    return _dumps(to_json(schema_name, message, log_time_ns, images))


def _dumps(d: dict) -> bytes:
    return json.dumps(d, separators=(",", ":")).encode()


_recent_images = RecentFrames()


def decode(schema_name: str, data: bytes) -> Any:
    """The bus message back from its bytes; raises DecodeError if they do not fit.

    A message holding NaN or Infinity is refused (the views draw these numbers,
    re-enactment compares them): DecodeError saying `NOT_FINITE`.

    >>> decode("rhino.SimWorld", b'{"true_angles_deg": [NaN]}')
    Traceback (most recent call last):
    recordings.codec.DecodeError: a rhino.SimWorld message holds 1 number that is not finite (NaN or Infinity): not finite values in this message
    """
    try:
        d, not_finite = loads_finite(data)
        if not_finite:
            raise DecodeError(f"a {schema_name} message holds {not_finite} number{'s' if not_finite > 1 else ''} "
                              f"that {'are' if not_finite > 1 else 'is'} not finite (NaN or Infinity): {NOT_FINITE}")
        if schema_name == IMAGE_SCHEMA:
            return CameraFrame(
                decode_image(base64.b64decode(d["data"], validate=True)),
                str(d.get("frame_id", "")),
                captured=d.get("format") == "png",
            )
        return _CODECS[schema_name][1](d)
    except RecordingError:
        raise
    except (ValueError, KeyError, TypeError, IndexError, AttributeError) as exc:
        raise DecodeError(f"a {schema_name} message does not match its schema: {exc!r}") from None
