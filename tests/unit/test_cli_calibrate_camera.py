"""`rhino-lab calibrate camera IMAGE...`: the contract's JSON, rejected images, refusals."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

import app.cli as cli
from app.cli import calibrate_camera
from vision.calibration.chessboard import BOARD_POSES, ChessboardScene
from vision.calibration.file import load_calibration
from vision.calibration.intrinsics import Intrinsics

TRUTH = Intrinsics.pinhole(500.0, 640, 480, (-0.25, 0.08, 0.0, 0.0, 0.0))


def _has_calibrate_camera() -> bool:
    try:
        cli.build_parser().parse_args(["calibrate", "camera", "x.png"])
    except (cli.UsageError, SystemExit):
        return False
    return True


@pytest.fixture
def run(monkeypatch, capsys):
    """Run the CLI with `calibrate camera` in it (registered here until the lead wires the group)."""
    if not _has_calibrate_camera():
        monkeypatch.setattr(cli, "COMMAND_MODULES", [*cli.COMMAND_MODULES, calibrate_camera])

    def go(*argv):
        code = cli.main(list(argv))
        out, err = capsys.readouterr()
        return code, out, err

    return go


@pytest.fixture(scope="module")
def photos(tmp_path_factory):
    folder = tmp_path_factory.mktemp("boards")
    scene = ChessboardScene(TRUTH)
    rng = np.random.default_rng(2)
    paths = []
    for i, _ in enumerate(BOARD_POSES[:8]):
        scene.pose_index = i
        path = folder / f"view{i:02}.png"
        cv2.imwrite(str(path), scene.render(rng))
        paths.append(str(path))
    blank = folder / "blank.png"
    cv2.imwrite(str(blank), np.full((480, 640, 3), 120, np.uint8))
    small = folder / "small.png"
    cv2.imwrite(str(small), cv2.resize(cv2.imread(paths[0]), (320, 240)))
    text = folder / "notes.txt"
    text.write_text("not an image\n")
    return {"views": paths, "blank": str(blank), "small": str(small), "text": str(text), "folder": folder}


def test_json_has_the_contract_keys_and_recovers_the_camera(run, photos):
    code, out, err = run("calibrate", "camera", *photos["views"], photos["blank"], "--json")
    assert code == 0, err
    result = json.loads(out)
    assert set(result) >= {"camera_matrix", "distortion", "rms_px", "image_size", "images_used", "images_rejected"}
    (fx, zero, cx), (_, fy, cy), last = result["camera_matrix"]
    assert zero == 0 and last == [0, 0, 1]
    assert fx == pytest.approx(500, rel=0.01) and fy == pytest.approx(500, rel=0.01)
    assert cx == pytest.approx(320, rel=0.01) and cy == pytest.approx(240, rel=0.01)
    assert len(result["distortion"]) == 5 and result["distortion"][0] == pytest.approx(-0.25, abs=0.03)
    assert result["image_size"] == [640, 480] and result["images_used"] == photos["views"]
    assert result["images_rejected"] == [{"image": photos["blank"], "reason": "no 9x6 chessboard found (all "
                                          "inner corners must be in view)"}]


def test_an_unreadable_file_and_an_image_of_another_size_are_listed_with_the_reason(run, photos):
    code, out, _ = run("calibrate", "camera", *photos["views"], photos["text"], photos["small"], "--json")
    assert code == 0
    reasons = {r["image"]: r["reason"] for r in json.loads(out)["images_rejected"]}
    assert reasons[photos["text"]].startswith("not an image OpenCV can read")
    assert reasons[photos["small"]].startswith("320x240 px, but the first image is 640x480")


def test_text_output_lists_each_image_and_the_left_out(run, photos):
    code, out, _ = run("calibrate", "camera", *photos["views"][:4], photos["blank"])
    assert code == 0
    assert "4 images of the 9x6 board (25 mm squares), 640x480 px" in out
    assert "camera matrix: fx = " in out and "left out (1):" in out


def test_all_rejected_exits_2_with_a_clear_message(run, photos):
    code, out, err = run("calibrate", "camera", photos["blank"], photos["text"])
    assert code == 2 and out == ""
    assert err.startswith("rhino-lab: no image shows the 9x6 board; calibration needs at least 3. Rejected: ")
    code, out, _ = run("calibrate", "camera", photos["views"][0], photos["views"][1], "--json")
    assert code == 2
    assert json.loads(out)["error"].startswith("only 2 images show the 9x6 board; calibration needs at least 3")


@pytest.mark.parametrize(
    "options, message",
    [
        (["--board", "1x6"], "board: '1x6' is not COLSxROWS of inner corners (e.g. 9x6), each from 2 to 50"),
        (["--square-mm", "-3"], "square size: -3 mm; expected the side of a square in mm"),
        (["--square-mm", "nan"], "square size: nan mm"),
    ],
)
def test_bad_board_options_are_refused_before_any_image_is_read(run, photos, options, message):
    code, out, err = run("calibrate", "camera", photos["text"], *options)
    assert code == 2 and err.startswith("rhino-lab: " + message)


def test_out_writes_a_calibration_file_and_never_overwrites_unasked(run, photos, tmp_path):
    target = tmp_path / "cal.toml"
    code, _, err = run("calibrate", "camera", *photos["views"][:5], "--out", str(target))
    assert code == 0, err
    cal = load_calibration(target)
    assert cal.world is None and cal.intrinsics is not None
    assert cal.intrinsics.focal_px[0] == pytest.approx(500, rel=0.01)
    before = target.read_bytes()
    code, _, err = run("calibrate", "camera", *photos["views"][:5], "--out", str(target))
    assert code == 2 and "already exists; give --force" in err and target.read_bytes() == before
    code, _, _ = run("calibrate", "camera", *photos["views"][:6], "--out", str(target), "--force")
    assert code == 0 and target.read_bytes() != before


@pytest.mark.parametrize("rows, cols", [(1, 1), (8, 8), (14, 640)])
def test_an_image_too_small_for_the_board_search_is_left_out_with_the_reason(run, photos, tmp_path, rows, cols):
    """OpenCV's chessboard search failed with a cv2.error in adaptiveThreshold under 15 px a side (issue 25)."""
    tiny = tmp_path / "tiny.png"
    cv2.imwrite(str(tiny), np.full((rows, cols, 3), 120, np.uint8))
    code, out, _ = run("calibrate", "camera", str(tiny), *photos["views"][:3], "--json")
    assert code == 0
    assert json.loads(out)["images_rejected"] == [
        {"image": str(tiny), "reason": f"{cols} x {rows} px is too small to analyse; expected at least 16 x 16 px"}]


def test_the_board_search_says_no_board_for_a_frame_too_small():
    from vision.calibration.intrinsics import BoardSpec, find_corners

    assert find_corners(np.full((14, 640), 128, np.uint8), BoardSpec()) is None
