"""`rhino-lab calibrate world` and `rhino-lab vision IMAGE --calibration FILE`: output and bad input."""

import json
import math

import cv2
import numpy as np
import pytest

from app.cli import main
from vision.calibration.file import load_calibration, new_calibration, save_calibration
from vision.calibration.intrinsics import Intrinsics
from vision.calibration.pairs import pairs_to_csv
from vision.calibration.world import fit_lab_model
from vision.camera_model import CameraModel
from vision.scene import default_scene
from vision.synthetic import render_scene

CAM = CameraModel.looking_at(30.0, 0.0, beta_px_per_cm=14.0, theta_deg=18.0)
WORLD = [(x, y) for x in (22.0, 30.0, 38.0) for y in (-10.0, 0.0, 10.0)]
PIXELS = [tuple(float(v) for v in CAM.world_to_image(x, y)) for x, y in WORLD]


@pytest.fixture
def pairs(tmp_path):
    path = tmp_path / "pairs.csv"
    path.write_text(pairs_to_csv(PIXELS, WORLD))
    return path


def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_lab_json_is_the_issue_s_and_in_the_manual_s_conventions(pairs, capsys):
    code, out, _ = _run(capsys, "calibrate", "world", "--pairs", str(pairs), "--json")
    data = json.loads(out)
    assert code == 0
    assert set(data) == {"model", "beta_px_per_cm", "theta_deg", "tx_cm", "ty_cm", "origin_rc", "rms_cm", "residuals_cm"}
    assert data["model"] == "lab" and data["origin_rc"] == [240.0, 320.0]
    assert data["beta_px_per_cm"] == pytest.approx(14.0) and data["theta_deg"] == pytest.approx(18.0)
    assert (data["tx_cm"], data["ty_cm"]) == pytest.approx((CAM.tx_cm, CAM.ty_cm))
    assert len(data["residuals_cm"]) == 9 and data["rms_cm"] < 1e-9
    # The numbers put back into appendix C.3's equations give the pixels.
    th = math.radians(data["theta_deg"])
    for (x, y), (r, c) in zip(WORLD, PIXELS, strict=True):
        xc = math.cos(th) * x - math.sin(th) * y + data["tx_cm"]
        yc = math.sin(th) * x + math.cos(th) * y + data["ty_cm"]
        assert data["beta_px_per_cm"] * xc + data["origin_rc"][0] == pytest.approx(r)
        assert data["beta_px_per_cm"] * yc + data["origin_rc"][1] == pytest.approx(c)


def test_homography_json(pairs, capsys):
    code, out, _ = _run(capsys, "calibrate", "world", "--pairs", str(pairs), "--model", "homography", "--json")
    data = json.loads(out)
    assert code == 0 and set(data) == {"model", "H", "rms_cm", "residuals_cm"}
    assert data["model"] == "homography" and np.shape(data["H"]) == (3, 3) and data["rms_cm"] < 1e-4


def test_text_marks_the_worst_point_and_says_a_mistyped_one_stands_out(tmp_path, capsys):
    typed = list(WORLD)
    typed[4] = (33.0, 0.0)
    path = tmp_path / "typo.csv"
    path.write_text(pairs_to_csv(PIXELS, typed))
    code, out, _ = _run(capsys, "calibrate", "world", "--pairs", str(path), "--image-size", "640x480")
    assert code == 0
    worst = [line for line in out.splitlines() if "<- worst" in line]
    assert len(worst) == 1 and worst[0].split()[:2] == ["line", "6"]
    assert "it stands out" in out and "3.00 cm off" in out
    assert "x_w(r, c) = " in out and "y_w(r, c) = " in out and "blocks' top" in out


def test_out_writes_the_calibration_and_never_replaces_one_without_force(pairs, tmp_path, capsys):
    out_path = tmp_path / "cal.toml"
    code, out, _ = _run(capsys, "calibrate", "world", "--pairs", str(pairs), "--out", str(out_path))
    assert code == 0 and f"wrote {out_path}" in out
    cal = load_calibration(out_path)
    assert cal.world.camera.theta_deg == pytest.approx(18.0) and (cal.rows_px, cal.cols_px) == (480, 640)
    before = out_path.read_bytes()
    code, _, err = _run(capsys, "calibrate", "world", "--pairs", str(pairs), "--out", str(out_path))
    assert code == 2 and "already exists; give --force to replace it" in err and out_path.read_bytes() == before
    # --force replaces the world model and keeps the intrinsics the file had.
    intr = Intrinsics(640, 480, (600.0, 0.0, 320.0, 0.0, 600.0, 240.0, 0.0, 0.0, 1.0))
    save_calibration(new_calibration(None, 480, 640, 3.8, intrinsics=intr), out_path, overwrite=True)
    code, out, _ = _run(capsys, "calibrate", "world", "--pairs", str(pairs), "--out", str(out_path), "--force")
    assert code == 0 and "kept its camera intrinsics" in out
    again = load_calibration(out_path)
    assert again.intrinsics == intr and again.world is not None
    code, _, err = _run(capsys, "calibrate", "world", "--pairs", str(pairs), "--out", str(pairs), "--force")
    assert code == 2 and "that is the pairs file" in err


@pytest.mark.parametrize(
    ("csv_text", "message"),
    [
        ("row,col,x_cm,y_cm\n240,320,30,0\n250,330,3O,1\n", "line 3, column x_cm: '3O' is not a number"),
        ("row,col,x_cm\n240,320,30\n", "the column y_cm is missing"),
        ("row,col,x_cm,y_cm\n240,320,30,0\n240,320,31,0\n", "line 2 and line 3 have the same pixel"),
        ("row,col,x_cm,y_cm\n240,320,30,0\n250,320,30,0\n", "line 2 and line 3 have the same world point"),
        ("row,col,x_cm,y_cm\n240,320,30,0\n", "1 point given; the lab model needs at least 2"),
    ],
)
@pytest.mark.parametrize("as_json", [False, True])
def test_bad_pairs_are_refused_with_the_reason(tmp_path, capsys, csv_text, message, as_json):
    path = tmp_path / "bad.csv"
    path.write_text(csv_text)
    out_path = tmp_path / "cal.toml"
    argv = ["calibrate", "world", "--pairs", str(path), "--out", str(out_path)] + (["--json"] if as_json else [])
    code, out, err = _run(capsys, *argv)
    assert code == 2 and not out_path.exists()
    if as_json:
        assert message in json.loads(out)["error"] and err == ""
    else:
        assert err.startswith("rhino-lab: bad.csv: ") and message in err and out == ""


def test_homography_needs_four_points_and_a_bad_image_size_is_a_usage_error(tmp_path, pairs, capsys):
    path = tmp_path / "three.csv"
    path.write_text(pairs_to_csv(PIXELS[:3], WORLD[:3]))
    code, _, err = _run(capsys, "calibrate", "world", "--pairs", str(path), "--model", "homography")
    assert code == 2 and "3 points given; a homography needs at least 4" in err
    code, _, err = _run(capsys, "calibrate", "world", "--pairs", str(pairs), "--image-size", "0x480")
    assert code == 2 and "'0x480': expected WIDTHxHEIGHT in pixels" in err
    code, out, _ = _run(capsys, "calibrate", "world", "--pairs", str(tmp_path / "none.csv"), "--json")
    assert code == 2 and "cannot read the pairs file" in json.loads(out)["error"]


# ------------------------------------------------------------------ vision --calibration
@pytest.fixture(scope="module")
def scene_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("calibrated")
    scene = default_scene()
    image = folder / "scene.png"
    cv2.imwrite(str(image), render_scene(scene, np.random.default_rng(0)))
    truth = [(b.x_cm, b.y_cm) for b in scene.blocks]
    fit = fit_lab_model(scene.block_centroids_rc(), truth, 480, 640)
    cal = folder / "cal.toml"
    save_calibration(new_calibration(fit, 480, 640, 3.8), cal)
    small = folder / "small.toml"
    save_calibration(new_calibration(fit_lab_model([(1, 2), (30, 40)], [(0, 0), (2, 2)], 240, 320), 240, 320, 3.8), small)
    return image, cal, small, truth


def test_vision_with_a_calibration_adds_world_cm_to_each_object(scene_files, capsys):
    image, cal, _, truth = scene_files
    code, out, _ = _run(capsys, "vision", str(image), "--calibration", str(cal), "--json")
    data = json.loads(out)
    assert code == 0 and data["object_count"] >= 4
    for obj in data["objects"]:
        x, y = obj["world_cm"]
        assert min(math.hypot(x - bx, y - by) for bx, by in truth) < 0.2
    code, text, _ = _run(capsys, "vision", str(image), "--calibration", str(cal))
    assert code == 0 and "world (x, y) cm" in text and "z = 3.8 cm" in text
    code, plain, _ = _run(capsys, "vision", str(image), "--json")
    assert all("world_cm" not in o for o in json.loads(plain)["objects"])


def test_vision_refuses_a_calibration_for_another_size_or_one_that_does_not_parse(scene_files, tmp_path, capsys):
    image, _, small, _ = scene_files
    out_png = tmp_path / "annotated.png"
    code, _, err = _run(capsys, "vision", str(image), "--calibration", str(small), "--out", str(out_png))
    assert code == 2 and "made for 320x240 images, this one is 640x480" in err and not out_png.exists()
    bad = tmp_path / "bad.toml"
    bad.write_text("format = 1\nrows_px = 480\n")
    code, out, _ = _run(capsys, "vision", str(image), "--calibration", str(bad), "--json")
    assert code == 2 and "bad.toml: created: expected" in json.loads(out)["error"]
