"""Images for the Rhino lab (manual labs 5 and 6, appendix C): plain Python, numpy and OpenCV.

Nothing here imports textual or rich; vision may import rhino, never app or
recordings. Image coordinates are (row, col) everywhere.

Modules, in pipeline order:

- threshold: grayscale, 256-bin histogram, Otsu's threshold, object mask, binarize
- color_mode: the colour-aware mask for light-coloured blocks on a white board
- labeling: 4-connected labeling, numpy (the lab's two passes) and OpenCV engines
- teaching: the two raster scans on a small crop, step by step (figures 5.3, 5.4)
- objects: noise elimination (by hand or automatic) and the object table
- colors: a unique colour per object, stable from frame to frame
- render: the associated-objects view, crosshairs, the annotated frame
- pipeline: `analyze` (one frame) and `VisionPipeline` (a live view's state)
- scene, synthetic: what the overhead camera sees, and drawing it
- sim_view: the simulator's ground truth as a scene (the live synthetic camera)
- sources: synthetic camera, real camera, image folder, video file, recording
- camera_model, projection: the overhead camera (lab model, lens) and pixel <-> world maps
- pick_rule: a click's pixel as a pick or place request (the one rule, app and CLI)
- place_view: where the camera sees a placed block
- params, modes: how to process a frame, and each threshold mode's object mask
- background: the empty table's model (shadow rejection, background difference)
- shape, blocks: what a component looks like, and which components are blocks
- clutter: what a real table adds to the synthetic picture (shadow, cable, light, glare)

Example:

>>> import numpy as np
>>> from vision import VisionParams, analyze, default_scene, render_scene
>>> frame = render_scene(default_scene(), np.random.default_rng(0))
>>> analyze(frame).object_count, analyze(frame, VisionParams(color_mode=True)).object_count
(4, 6)
"""

# First, before any module imports cv2: it sets OpenCV's image size limits.
import vision.image_header  # noqa: F401

# The names below load with their module on first use (PEP 562): `import vision.scene` (the
# recordings' codec, at the app's start) then costs the scene alone, not OpenCV and the pipeline.
_MODULE_OF = {
    "ColorMemory": "colors",
    "VisionError": "errors",
    "Components": "labeling", "label_components": "labeling", "same_partition": "labeling",
    "VisionObject": "objects",
    "VisionParams": "pipeline", "VisionPipeline": "pipeline", "VisionResult": "pipeline", "analyze": "pipeline",
    "Block": "scene", "CameraModel": "camera_model", "Gripper": "scene", "Pegboard": "scene", "Scene": "scene",
    "default_scene": "scene",
    "SimulatedView": "sim_view", "board_roi_rc": "sim_view", "scene_from_truth": "sim_view",
    "table_camera": "sim_view",
    "DeviceCamera": "sources", "Frame": "sources", "FrameSource": "sources", "ImageFolderSource": "sources",
    "RecordedFrameSource": "sources", "SyntheticCamera": "sources", "VideoFileSource": "sources",
    "load_image": "sources", "open_source": "sources",
    "render_scene": "synthetic",
    "LabelingTrace": "teaching", "labeling_walkthrough": "teaching",
}


def __getattr__(name: str):
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'vision' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f"vision.{module}"), name)
    globals()[name] = value  # found once: later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "Block",
    "CameraModel",
    "ColorMemory",
    "Components",
    "DeviceCamera",
    "Frame",
    "FrameSource",
    "Gripper",
    "ImageFolderSource",
    "LabelingTrace",
    "Pegboard",
    "RecordedFrameSource",
    "Scene",
    "SimulatedView",
    "SyntheticCamera",
    "VideoFileSource",
    "VisionError",
    "VisionObject",
    "VisionParams",
    "VisionPipeline",
    "VisionResult",
    "analyze",
    "board_roi_rc",
    "default_scene",
    "label_components",
    "labeling_walkthrough",
    "load_image",
    "open_source",
    "render_scene",
    "same_partition",
    "scene_from_truth",
    "table_camera",
]
