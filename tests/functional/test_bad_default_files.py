"""A bad default calibration.toml or background.png never stops the app (issue 25).

They are the files in the user config folder the app reads at start. Before, a
calibration nested 5000 levels deep ended the start in RecursionError, and one
with a singular homography in LinAlgError. Now each is shown as not loaded, the
same way `--calibration FILE` shows a bad file, and the app runs without it.
"""

import os

import cv2
import numpy as np
import pytest
from textual.widgets import Static

from vision.background import default_background_path
from vision.calibration.file import calibration_to_toml, default_calibration_path, new_calibration
from vision.calibration.world import fit_homography


def _singular_homography() -> str:
    fit = fit_homography([(240, 320), (240, 460), (380, 320), (380, 460), (300, 400)],
                         [(30, 0), (30, 10), (40, 0), (40, 10), (35, 5)])
    text = calibration_to_toml(new_calibration(fit, 480, 640, 3.8))
    start = text.index("homography = [")
    end = text.index("]", start) + 1
    return text[:start] + "homography = [1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 1.0]" + text[end:]


CALIBRATIONS = {
    "nested 5000 deep": ("x = " + "[" * 5000 + "]" * 5000 + "\n", "nested 5000 levels deep, deeper than 32"),
    "dotted keys 5000 deep": (".".join(["a"] * 5000) + " = 1\n", "levels deep, deeper than 32"),
    "a singular homography": (_singular_homography(), "world.homography: it is singular"),
    "binary noise": (bytes(range(256)) * 4, "not a text file"),
    "markup in the reason": ('format = 1\ncreated = "x"\nrows_px = "[b]"\n', 'rows_px: expected a whole number, '
                             'got "[b]"'),
    "a closing tag in the reason": ('format = 1\ncreated = "x"\nrows_px = "[/]"\n', 'got "[/]"'),
    "a folder": (None, "not a file"),
}
BACKGROUNDS = {
    "noise": (bytes(range(256)) * 8, "not an image OpenCV can read"),
    "1 x 1 px": (cv2.imencode(".png", np.zeros((1, 1, 3), np.uint8))[1].tobytes(),
                 "1 x 1 px is too small to analyse; expected at least 16 x 16 px"),
    "markup in the reason": (b"[b]" * 40, "not an image OpenCV can read"),
    "a folder": (None, "a folder, not a file"),
}


def _put(path, content):
    path.parent.mkdir(parents=True, exist_ok=True)
    if content is None:
        path.mkdir()
    elif isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)


def text_of(app, selector):
    return str(app.query_one(selector, Static).render())


@pytest.mark.parametrize("calibration, background", [
    ("nested 5000 deep", "noise"),
    ("dotted keys 5000 deep", "1 x 1 px"),
    ("a singular homography", "a folder"),
    ("binary noise", "noise"),
    ("markup in the reason", "markup in the reason"),
    ("a closing tag in the reason", "noise"),
    ("a folder", "1 x 1 px"),
])
async def test_the_app_starts_shows_the_bad_default_files_and_runs_without_them(
        make_test_app, wait_for, calibration, background):
    cal_content, cal_words = CALIBRATIONS[calibration]
    bg_content, bg_words = BACKGROUNDS[background]
    _put(default_calibration_path(), cal_content)
    _put(default_background_path(), bg_content)
    assert str(default_calibration_path()).startswith(os.environ["XDG_CONFIG_HOME"])  # never the user's own
    app = make_test_app()  # calibration_path=None: the default file, as a plain `rhino-lab` start
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="the first snapshot")
        assert app.calibration.calibration is None and cal_words in app.calibration.problem
        await pilot.press("f3")
        await wait_for(pilot, lambda: "calibration not loaded" in text_of(app, "#vision-calibration"),
                       what="the calibration shown as not loaded")
        shown = text_of(app, "#vision-calibration")
        assert cal_words in shown and "the app runs without a calibration" in shown
        await wait_for(pilot, lambda: "background not loaded" in text_of(app, "#vision-background"),
                       what="the background shown as not loaded")
        assert bg_words in text_of(app, "#vision-background")
        # And the app goes on: the camera's frames are analysed without either file.
        vision = app.query_one("VisionPane")
        await wait_for(pilot, lambda: vision.result is not None, what="a processed frame")
        assert vision.background is None
