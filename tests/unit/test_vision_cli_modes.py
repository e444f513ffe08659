"""`rhino-lab vision IMAGE` with --objects, --max-area, --threshold and --background: plumbing and bad input."""

import dataclasses
import json

import cv2
import numpy as np
import pytest

from app.cli import main
from vision import pipeline
from vision.calibration.file import new_calibration, save_calibration
from vision.calibration.world import fit_lab_model
from vision.objects import DroppedObject
from vision.scene import default_scene
from vision.synthetic import render_scene


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    folder = tmp_path_factory.mktemp("vision-modes")
    image = render_scene(default_scene(), np.random.default_rng(0))
    paths = {"scene": folder / "scene.png", "empty": folder / "empty.png", "small": folder / "small.png",
             "broken": folder / "broken.png"}
    cv2.imwrite(str(paths["scene"]), image)
    cv2.imwrite(str(paths["empty"]), np.full_like(image, 235))
    cv2.imwrite(str(paths["small"]), image[:240, :320])
    paths["broken"].write_bytes(b"\x89PNG not really")
    return paths


@pytest.fixture
def params_used(monkeypatch):
    """The VisionParams the command hands to the pipeline (the pipeline still runs)."""
    seen = []
    real = pipeline.analyze

    def spy(image, params=None, memory=None):
        seen.append(params)
        return real(image, params, memory)

    monkeypatch.setattr(pipeline, "analyze", spy)
    return seen


def test_the_flags_reach_the_pipeline(scene, params_used, capsys):
    assert main(["vision", str(scene["scene"]), "--objects", "blocks", "--max-area", "5000",
                 "--threshold", "adaptive", "--color"]) == 0
    p = params_used[-1]
    assert (p.objects, p.max_area_px, p.threshold_mode, p.color_mode, p.background) == (
        "blocks", 5000, "adaptive", True, None)
    text = capsys.readouterr().out
    assert "mode: adaptive + colour, blocks" in text


def test_a_background_makes_the_background_mode_unless_a_threshold_is_given(scene, params_used, capsys):
    assert main(["vision", str(scene["scene"]), "--background", str(scene["empty"])]) == 0
    p = params_used[-1]
    assert p.threshold_mode == "background" and p.background.learned and p.background.shape == (480, 640)
    assert f"mode: background difference, any objects (background {scene['empty']})" in capsys.readouterr().out
    # With --threshold the background stays, for telling shadows from blocks only.
    assert main(["vision", str(scene["scene"]), "--background", str(scene["empty"]), "--threshold", "otsu"]) == 0
    assert params_used[-1].threshold_mode == "otsu" and params_used[-1].background.learned


def test_defaults_are_the_labs(scene, params_used, capsys):
    assert main(["vision", str(scene["scene"])]) == 0
    p = params_used[-1]
    assert (p.objects, p.max_area_px, p.threshold_mode, p.background, p.block_edge_px) == (
        "any", None, "otsu", None, None)
    text = capsys.readouterr().out
    assert "mode: global Otsu, any objects" in text
    assert "threshold: " in text and "(objects are grey values <=" in text
    assert "dropped: " in text and " too small)" in text  # the pegboard's holes, counted


def test_a_calibration_gives_the_blocks_edge_in_pixels(scene, params_used, config, tmp_path, capsys):
    fit = fit_lab_model([(100, 100), (100, 500), (400, 100), (400, 500)],
                        [(0, 0), (0, 40), (30, 0), (30, 40)], 480, 640)
    path = tmp_path / "cal.toml"
    save_calibration(new_calibration(fit, 480, 640, block_top_cm=3.8), path)
    assert main(["vision", str(scene["scene"]), "--objects", "blocks", "--calibration", str(path)]) == 0
    edge = params_used[-1].block_edge_px
    assert edge == pytest.approx(fit.camera.beta_px_per_cm * config.scene.block_size_cm)
    assert edge == pytest.approx(10.0 * config.scene.block_size_cm, rel=1e-3)  # 400 px over 40 cm


def test_max_area_below_min_area_exits_2_before_reading_anything(tmp_path, capsys):
    missing = tmp_path / "missing.png"
    assert main(["vision", str(missing), "--min-area", "100", "--max-area", "50"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rhino-lab: --max-area 50 is below --min-area 100: expected --max-area >= --min-area")
    assert main(["vision", str(missing), "--json", "--min-area", "100", "--max-area", "50"]) == 2
    assert "--max-area 50 is below --min-area 100" in json.loads(capsys.readouterr().out)["error"]


@pytest.mark.parametrize("value", ["0", "-3", "ten", "1.5"])
def test_a_max_area_that_is_no_pixel_count_exits_2(scene, value, capsys):
    assert main(["vision", str(scene["scene"]), f"--max-area={value}"]) == 2
    assert f"argument --max-area: '{value}': expected a pixel count >= 1" in capsys.readouterr().err


@pytest.mark.parametrize("flag, value", [("--objects", "squares"), ("--threshold", "background"),
                                         ("--threshold", "local")])
def test_an_unknown_objects_filter_or_threshold_exits_2(scene, flag, value, capsys):
    assert main(["vision", str(scene["scene"]), flag, value]) == 2
    assert f"argument {flag}: invalid choice: '{value}'" in capsys.readouterr().err


def test_a_background_of_another_size_exits_2_naming_both(scene, capsys):
    out = scene["scene"].parent / "annotated.png"
    assert main(["vision", str(scene["scene"]), "--background", str(scene["small"]), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"--background {scene['small']} is 320x240 pixels, the frame 640x480" in err
    assert not out.exists()  # nothing written
    assert main(["vision", str(scene["scene"]), "--json", "--background", str(scene["small"])]) == 2
    assert "is 320x240 pixels, the frame 640x480" in json.loads(capsys.readouterr().out)["error"]


def test_an_unreadable_or_missing_background_exits_2(scene, tmp_path, capsys):
    assert main(["vision", str(scene["scene"]), "--background", str(scene["broken"])]) == 2
    assert f"{scene['broken']}: not an image" in capsys.readouterr().err
    assert main(["vision", str(scene["scene"]), "--background", str(tmp_path / "none.png")]) == 2
    assert "No such file" in capsys.readouterr().err
    assert main(["vision", str(scene["scene"]), "--background", str(tmp_path)]) == 2
    assert capsys.readouterr().err.startswith(f"rhino-lab: {tmp_path}")


def test_the_text_lists_the_dropped_ones_by_reason(scene, monkeypatch, capsys):
    real = pipeline.analyze

    def with_a_shadow(image, params=None, memory=None):
        result = real(image, params, memory)
        shadow = DroppedObject(0, 0, 9000, (100.0, 200.0), (50, 100, 150, 300), "shadow")
        return dataclasses.replace(result, rejected=(shadow,))

    monkeypatch.setattr(pipeline, "analyze", with_a_shadow)
    assert main(["vision", str(scene["scene"]), "--objects", "blocks"]) == 0
    text = capsys.readouterr().out
    dropped = next(line for line in text.splitlines() if line.startswith("dropped: "))
    assert dropped.endswith(" too small, 1 shadow)")
    assert "(  100.00,   200.00)    shadow" in text  # listed; the too-small ones only counted
    assert main(["vision", str(scene["scene"]), "--objects", "blocks", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["dropped"][0] == {"id": 1, "area_px": 9000, "centroid_rc": [100.0, 200.0], "reason": "shadow"}
    assert data["mode"] == "global Otsu, blocks"


@pytest.mark.parametrize("jpeg_quality", [None, 80])
def test_done_when_the_cluttered_table_gives_exactly_the_blocks(tmp_path, capsys, jpeg_quality):
    """Issue 13's test as a student runs it: the arm's shadow across the table, a cable, uneven
    light (and glare); `--objects blocks --color` reports the scene's blocks, 0.5 px from the truth."""
    from vision.scene import cluttered_scene

    scene = cluttered_scene(jpeg_quality=jpeg_quality)
    path = tmp_path / "table.png"
    cv2.imwrite(str(path), render_scene(scene, np.random.default_rng(3)))
    assert main(["vision", str(path), "--objects", "blocks", "--color", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    found = np.array([o["centroid_rc"] for o in data["objects"]])
    truth = np.array(scene.block_centroids_rc())
    assert data["object_count"] == len(truth)
    distance = np.hypot(*(found[:, None, :] - truth[None, :, :]).transpose(2, 0, 1))
    assert distance.min(axis=0).max() <= 0.5 and sorted(distance.argmin(axis=0)) == list(range(len(truth)))
    assert {"shadow", "on the edge"} <= {d["reason"] for d in data["dropped"]}
    # The lab's default on the same image is fooled: the shadow and the cable are objects.
    assert main(["vision", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["object_count"] != len(truth)
