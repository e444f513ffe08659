"""A fixed camera frame for the wizards' tests: blocks at known world points, seen by the sim's camera.

Deterministic (no sensor noise), so the Pilot tests and the snapshots see the
same picture every run; the objects are where the true camera puts the blocks.
"""

from __future__ import annotations

from rhino.config import load_default_config
from rhino.topics.vision_messages import DetectedObject
from vision.scene import Block, Scene
from vision.sim_view import table_board, table_camera
from vision.synthetic import render_scene

# The robot thread's status poll for the wizards' apps. Pilot's press and pause wait until the
# process is idle (under 1 ms of CPU in a 20 ms window, else up to 1 s): polling at 50 Hz keeps
# it about 8% busy, so each press waited about 0.3 s twice; at 10 Hz it is idle at once.
POLL_S = 0.1

# Blocks 1 and 2 on a line parallel to the world y axis (lab 6.4.2 step 5), 18 cm apart.
BLOCKS_WORLD_CM = ((30.0, -8.0), (30.0, 10.0), (42.0, 2.0), (36.0, 20.0), (26.0, 4.0))
COLOURS_BGR = ((35, 30, 160), (120, 40, 15), (30, 90, 15), (45, 45, 45), (110, 35, 100))


def true_camera():
    return table_camera(load_default_config().scene)


def fixed_frame():
    """(image, objects): the blocks of BLOCKS_WORLD_CM rendered without noise, and their centroids."""
    from app.screens.wizard_common import HeldFrame

    config = load_default_config()
    camera = true_camera()
    scene = Scene(camera=camera, board=table_board(config.scene), noise_sigma=0.0,
                  blocks=tuple(Block(x, y, c, size_cm=config.scene.block_size_cm)
                               for (x, y), c in zip(BLOCKS_WORLD_CM, COLOURS_BGR, strict=True)))
    image = render_scene(scene)
    objects = []
    for label, (x, y) in enumerate(BLOCKS_WORLD_CM, start=1):
        row, col = camera.world_to_image(x, y)
        objects.append(DetectedObject(label, float(row), float(col), 1400))
    return HeldFrame(image, tuple(objects))
