"""`rhino-lab vision IMAGE`: text, JSON, the annotated image, and bad input."""

import json
import os

import cv2
import numpy as np
import pytest
from no_hang import call_within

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
    assert code == 0 and set(data) == {"mode", "threshold", "object_count", "objects", "dropped"}
    assert data["mode"] == "global Otsu, any objects"
    assert data["dropped"] and all(d["reason"] == "too small" for d in data["dropped"])  # the holes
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
    assert main(["vision", str(scene_png), "--roi", "1,2,3"]) == 2
    assert main(["vision", str(scene_png), "--min-area", "0"]) == 2
    capsys.readouterr()
    assert main(["vision", str(scene_png), "--roi", "900,900,950,950"]) == 2
    assert "is not inside the image (480 rows, 640 cols)" in capsys.readouterr().err
    assert main(["vision", str(scene_png), "--out", str(tmp_path / "no" / "x.png")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_roi_takes_a_negative_first_value_and_refuses_one_outside_the_image(scene_png, capsys):
    expected = (
        "is not inside the image (480 rows, 640 cols): expected R0,C0,R1,C1 with "
        "0 <= R0 <= R1 <= 479 and 0 <= C0 <= C1 <= 639 (rows then cols, inclusive)"
    )
    for argv in (["--roi", "-10,0,100,100"], ["--roi=-10,0,100,100"], ["--roi", "0,0,480,639"]):
        assert main(["vision", str(scene_png), *argv]) == 2
        err = capsys.readouterr().err
        assert err.startswith("rhino-lab: region of interest ") and expected in err, err
    code, data = _json(capsys, "vision", str(scene_png), "--json", "--roi", "0,0,479,639")
    assert code == 0 and data["object_count"] == 4  # the whole image is inside
    assert main(["vision", str(scene_png), "--roi", "5,0,3,10"]) == 2
    assert "expected R0,C0,R1,C1 with R0 <= R1 and C0 <= C1" in capsys.readouterr().err


def test_out_never_replaces_the_input_or_a_non_file(scene_png, tmp_path, capsys):
    original = scene_png.read_bytes()
    link = tmp_path / "link.png"
    link.symlink_to(scene_png)
    for out in (scene_png, link):
        assert main(["vision", str(scene_png), "--out", str(out), "--force"]) == 2
        assert "that is the input image" in capsys.readouterr().err
    assert main(["vision", str(link), "--out", str(scene_png), "--force"]) == 2
    assert "that is the input image" in capsys.readouterr().err
    assert scene_png.read_bytes() == original
    fifo = tmp_path / "pipe.png"
    os.mkfifo(fifo)
    assert call_within(5, main, ["vision", str(scene_png), "--out", str(fifo), "--force"])["value"] == 2
    assert "a named pipe (FIFO), not a file (cannot write the annotated image there)" in (
        capsys.readouterr().err
    )
    assert main(["vision", str(scene_png), "--out", "/dev/null", "--force"]) == 2
    assert "/dev/null: a character device, not a file" in capsys.readouterr().err
    assert main(["vision", str(scene_png), "--out", str(tmp_path)]) == 2
    assert "a folder, not a file" in capsys.readouterr().err


def test_out_replaces_an_existing_file_only_with_force(scene_png, tmp_path, capsys):
    out = tmp_path / "annotated.png"
    out.write_bytes(b"keep me")
    assert main(["vision", str(scene_png), "--out", str(out)]) == 2
    assert f"{out}: already exists; give --force to replace it" in capsys.readouterr().err
    assert out.read_bytes() == b"keep me"
    assert main(["vision", str(scene_png), "--out", str(out), "--force"]) == 0
    assert cv2.imread(str(out)).shape == (480, 640, 3)
    assert [p.name for p in tmp_path.iterdir()] == ["annotated.png"]  # no temporary left
    assert main(["vision", str(scene_png), "--out", str(tmp_path / "x.nope")]) == 2
    assert "cannot write that image format" in capsys.readouterr().err
