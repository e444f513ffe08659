"""`sim scene`, `--camera synthetic vision` with no IMAGE, and pick-place with no calibration."""

import json

import vision.calibration.file as calibration_file
from app.cli import main
from vision.sim_view import table_camera


def run(capsys, *argv):
    code = main([*argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_sim_scene_prints_the_worlds_truth_and_the_camera(capsys, config):
    code, out, _ = run(capsys, "sim", "scene", "--json")
    assert code == 0
    scene = json.loads(out)
    assert {"id": "single1", "world_cm": [30.0, -8.0, 0.0]} in scene["blocks"]
    assert [b["world_cm"][2] for b in scene["blocks"] if b["id"].startswith("tower")] == [0.0, 3.8, 7.6]
    cam = table_camera(config.scene)
    assert scene["camera"] == {"beta_px_per_cm": cam.beta_px_per_cm, "theta_deg": cam.theta_deg,
                               "tx_cm": round(cam.tx_cm, 6), "ty_cm": round(cam.ty_cm, 6),
                               "origin_rc": [240.0, 320.0], "rows_px": 480, "cols_px": 640}
    code, out, _ = run(capsys, "sim", "scene")
    assert code == 0 and "beta = 11.5 px/cm, theta = 2.0 deg" in out and "single2" in out


def test_sim_keeps_its_own_options_beside_the_scene_subcommand():
    from app.cli import build_parser

    args = build_parser().parse_args(["sim", "--protocol", "mark4", "--pty"])
    assert args.pty and args.protocol == "mark4" and args.handler.__name__ == "run_sim"
    assert build_parser().parse_args(["sim", "scene", "--json"]).handler.__name__ == "run_scene"


def test_vision_of_the_synthetic_camera_finds_the_blocks_where_they_stand(capsys, config):
    code, out, _ = run(capsys, "--camera", "synthetic", "vision", "--color", "--json")
    assert code == 0
    found = [o["centroid_rc"] for o in json.loads(out)["objects"]]
    cam = table_camera(config.scene)
    for x, y in [(41.0, -4.0), *config.scene.single_blocks_world_cm]:
        r, c = cam.world_to_image(x, y)
        assert min(abs(fr - r) + abs(fc - c) for fr, fc in found) < 0.5
    code, out, _ = run(capsys, "vision", "--json")
    assert code == 2 and "give an IMAGE file, or `--camera synthetic`" in json.loads(out)["error"]


def test_pick_place_without_a_calibration_says_how_to_make_one(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(calibration_file, "default_calibration_path", lambda: tmp_path / "calibration.toml")
    code, out, err = run(capsys, "--no-record", "pick-place", "--pick", "179,99", "--place", "250,330")
    assert code == 2 and out == ""
    assert f"no calibration at {tmp_path / 'calibration.toml'}: make one with `rhino-lab calibrate world" in err
    assert not (tmp_path / "calibration.toml").exists()


def test_sim_scene_lab6_lists_the_blocks_as_the_world_wizard_sets_them_out(capsys, config):
    """Issue 26: the README's worked example uses these blocks; two of them share x_w (step 3)."""
    code, out, _ = run(capsys, "sim", "scene", "--lab6", "--json")
    assert code == 0
    blocks = {b["id"]: b["world_cm"] for b in json.loads(out)["blocks"]}
    assert blocks["single1"] == [30.0, -8.0, 0.0] and blocks["single2"] == [30.0, 30.0, 0.0]
    assert blocks["tower1"] == [41.0, -4.0, 7.6]
    code, out, _ = run(capsys, "sim", "scene")  # the default scene is unchanged
    assert code == 0 and "single2    (  28.00,   30.00" in out
