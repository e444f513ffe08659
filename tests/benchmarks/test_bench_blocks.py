"""The blocks preset with colour mode at 640x480, beside bare OpenCV's Otsu + connected components.

Issue 13's goal: `VisionParams(objects="blocks", color_mode=True)` within 1.5x of
bare OpenCV (cvtColor, THRESH_OTSU, connectedComponentsWithStats, area filter) on
the same frame, in the same run, on the synthetic camera's default scene (six
blocks, about 240 pegboard holes). The cluttered scene (the arm's shadow over a
block, a cable, a lamp's uneven light, glare splitting two blocks) is timed and
printed beside it without a goal: there the preset does work bare OpenCV does not
do at all (the glare closed, the shadow's pixels tested and taken out, the pieces
labeled again), about three times bare OpenCV on this 2-core machine.

`make test` runs each once (--benchmark-disable); `make bench` measures and checks.
"""

import cv2
import numpy as np
import pytest
from test_bench_vision import _interleaved_best_s, bare_opencv

from vision.pipeline import VisionParams, analyze
from vision.scene import cluttered_scene, default_scene
from vision.synthetic import render_scene

cv2.setNumThreads(1)

BLOCKS = VisionParams(objects="blocks", color_mode=True)
SCENES = {"default": default_scene, "cluttered": cluttered_scene}
GOAL = 1.5
GOALS = {"default": GOAL, "cluttered": None}


def _frame(name: str) -> np.ndarray:
    return render_scene(SCENES[name](), np.random.default_rng(0))


@pytest.mark.parametrize("name", SCENES)
def test_blocks_preset(benchmark, name):
    frame = _frame(name)
    result = benchmark(analyze, frame, BLOCKS)
    assert result.object_count == len(SCENES[name]().blocks)


@pytest.mark.parametrize("name", SCENES)
def test_blocks_ratio(benchmark, name, report):
    """Both timed in turn on the same frame; prints the ratio and checks the goal."""
    frame = _frame(name)
    min_area = analyze(frame).min_area_px
    benchmark(bare_opencv, frame, min_area)
    if benchmark.disabled:
        return
    # Many short rounds, best of each: this machine's speed wanders by a third.
    t = _interleaved_best_s({"bare": lambda: bare_opencv(frame, min_area),
                             "blocks": lambda: analyze(frame, BLOCKS)}, number=3, rounds=60)
    ratio = t["blocks"] / t["bare"]
    goal = GOALS[name]
    line = (f"{name} 640x480: bare OpenCV {t['bare'] * 1e3:.2f} ms | blocks + colour "
            f"{t['blocks'] * 1e3:.2f} ms ({ratio:.2f}x"
            + (f", goal <= {goal}x)" if goal else ", no goal)"))
    report(line)
    if goal is not None:
        assert ratio <= goal, line
