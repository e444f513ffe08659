"""Lab 6's blocks set out on the simulator, as the world calibration's steps need them (lab 6.4.2).

Step 5 (theta in the manual, step 3 in the wizard) needs two blocks on a line
parallel to the world y axis: the same x_w. The default scene's single blocks,
at (30, -8) and (28, 30) cm, are not (their x differ by 2 cm over 38 cm of y,
which turns the line, and theta, by 3 deg). The set-out keeps the first single
block and moves the second onto its line at its own y, so the two blocks serve
every step: beta (their distance is |dy|), theta (the line) and T (their world
points are known). The tower stays where the scene stacks it.

>>> from rhino.config import load_default_config
>>> lab6_single_blocks(load_default_config().scene)
((30.0, -8.0), (30.0, 30.0))
"""

from __future__ import annotations

import math

from rhino.config.sections import SceneConfig


def lab6_single_blocks(scene: SceneConfig) -> tuple[tuple[float, float], ...] | str:
    """The single blocks' (x, y) world cm with the second on the first's line parallel to y;
    or why the scene cannot be set out so (fewer than two single blocks, or the spot is taken).

    >>> from dataclasses import replace
    >>> lab6_single_blocks(replace(SceneConfig(), single_blocks_world_cm=((30.0, -8.0),)))
    'the scene has 1 single block; the set-out needs two (scene.single_blocks_world_cm)'
    """
    singles = tuple((float(x), float(y)) for x, y in scene.single_blocks_world_cm)
    if len(singles) < 2:
        return (f"the scene has {len(singles)} single block{'s' if len(singles) != 1 else ''}; "
                "the set-out needs two (scene.single_blocks_world_cm)")
    (x1, _), (_, y2) = singles[0], singles[1]
    spot = (x1, y2)
    # The moved block must not stand on a tower base or another block (a block size apart).
    others = list(scene.tower_bases_world_cm) + [singles[0], *singles[2:]]
    for ox, oy in others:
        if math.dist(spot, (ox, oy)) < 1.5 * scene.block_size_cm:
            return (f"the second single block would stand at ({x1:.2f}, {y2:.2f}) cm, too near "
                    f"({ox:.2f}, {oy:.2f}) cm; set the blocks out by hand")
    return (singles[0], spot, *singles[2:])
