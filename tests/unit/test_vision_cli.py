"""`rhino-lab vision IMAGE`: text, JSON, the annotated image, and bad input."""

import json

import cv2
import numpy as np
import pytest

from app.cli import main
from vision.scene import default_scene
from vision.synthetic import render_scene


@pytest.fixture(scope="module")
def scene_png(tmp_path_factory):
    path = tmp_path_factory.mktemp("vision") / "scene.png"
    cv2.imwrite(str(path), render_scene(default_scene(), np.random.default_rng(0)))
    return path


def _json(capsys, *argv):
    code = main(list(argv))
    return code, json.loads(capsys.readouterr().out)


def test_json_lists_objects_largest_first(scene_png, capsys):
    code, data = _json(capsys, "vision", str(scene_png), "--json")
    assert code == 0 and set(data) == {"threshold", "object_count", "objects"}
    assert data["object_count"] == 4 == len(data["objects"])
    areas = [o["area_px"] for o in data["objects"]]
    assert areas == sorted(areas, reverse=True)
    assert [o["id"] for o in data["objects"]] == [1, 2, 3, 4]
    for obj in data["objects"]:
        r0, c0, r1, c1 = obj["bbox_rc"]
        r, c = obj["centroid_rc"]
        assert r0 <= r <= r1 and c0 <= c <= c1


def test_engines_colour_mode_roi_and_min_area(scene_png, capsys):
    _, cv = _json(capsys, "vision", str(scene_png), "--json", "--engine", "opencv")
    _, npy = _json(capsys, "vision", str(scene_png), "--json", "--engine", "numpy")
    assert cv == npy
    _, color = _json(capsys, "vision", str(scene_png), "--json", "--color")
    assert color["object_count"] == 6
    _, small = _json(capsys, "vision", str(scene_png), "--json", "--min-area", "20")
    assert small["object_count"] > 100  # the pegboard holes count now
    _, roi = _json(capsys, "vision", str(scene_png), "--json", "--roi", "0,0,239,639")
    assert all(o["bbox_rc"][2] <= 239 for o in roi["objects"]) and roi["object_count"] == 2


def test_text_output_and_annotated_image(scene_png, tmp_path, capsys):
    out = tmp_path / "annotated.png"
    assert main(["vision", str(scene_png), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "threshold:" in text and "objects: 4" in text and f"wrote {out}" in text
    written = cv2.imread(str(out))
    assert written.shape == (480, 640, 3)


def test_unreadable_file_exits_2_with_a_message(tmp_path, capsys):
    broken = tmp_path / "broken.png"
    broken.write_bytes(b"\x89PNG not really")
    assert main(["vision", str(broken)]) == 2
    assert "not an image" in capsys.readouterr().err
    code, data = _json(capsys, "vision", str(tmp_path / "missing.jpg"), "--json")
    assert code == 2 and "No such file" in data["error"]


def test_bad_options_are_refused(scene_png, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["vision", str(scene_png), "--roi", "1,2,3"])
    assert exc.value.code == 2
    with pytest.raises(SystemExit):
        main(["vision", str(scene_png), "--min-area", "0"])
    capsys.readouterr()
    assert main(["vision", str(scene_png), "--roi", "900,900,950,950"]) == 2
    assert "is not inside the image (480 rows, 640 cols)" in capsys.readouterr().err
    assert main(["vision", str(scene_png), "--out", str(tmp_path / "no" / "x.png")]) == 2
    assert "does not exist" in capsys.readouterr().err
