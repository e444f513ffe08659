"""vision.calibration.file and .pairs: the calibration file and the pairs CSV, round trips and bad files."""

import os
import tomllib

import pytest

from rhino.topics.bus import CAMERA_CALIBRATION, TABLE_CALIBRATION, TABLE_HOMOGRAPHY, TOPICS, Bus
from rhino.topics.vision_messages import CameraIntrinsics, TableCalibration, TableHomography
from vision.calibration.errors import CalibrationError
from vision.calibration.file import (
    Calibration,
    calibration_messages,
    calibration_to_toml,
    default_calibration_path,
    load_calibration,
    new_calibration,
    save_calibration,
)
from vision.calibration.intrinsics import Intrinsics
from vision.calibration.pairs import pairs_to_csv, parse_pairs_csv, read_pairs_csv
from vision.calibration.world import fit_homography, fit_lab_model
from vision.camera_model import CameraModel

WORLD = [(x, y) for x in (20.0, 30.0, 40.0) for y in (-10.0, 0.0, 10.0)]
CAM = CameraModel.looking_at(30.0, 1.0, beta_px_per_cm=13.5, theta_deg=14.0)
PIXELS = [tuple(float(v) for v in CAM.world_to_image(x, y)) for x, y in WORLD]
INTRINSICS = Intrinsics(640, 480, (600.0, 0.0, 320.0, 0.0, 601.0, 240.0, 0.0, 0.0, 1.0), (0.1, -0.2, 0.0, 0.0, 0.05), 0.3)


def _lab_cal(**kw):
    noisy = [(r + 0.2 * (i % 3 - 1), c) for i, (r, c) in enumerate(PIXELS)]
    return new_calibration(fit_lab_model(noisy, WORLD, 480, 640), 480, 640, 3.8, created="2025-02-01T09:30:00+00:00", **kw)


def test_lab_calibration_round_trip_with_intrinsics(tmp_path):
    cal = _lab_cal(intrinsics=INTRINSICS)
    path = tmp_path / "calibration.toml"
    save_calibration(cal, path)
    back = load_calibration(path)
    assert back == cal
    assert back.world.rms_cm == pytest.approx(cal.world.rms_cm) and back.world.worst_index == cal.world.worst_index
    assert back.image_to_world(240.0, 320.0) == pytest.approx(cal.image_to_world(240.0, 320.0))
    data = tomllib.loads(path.read_text())
    assert data["world"]["model"] == "lab" and data["block_top_cm"] == 3.8
    assert data["world"]["worst_point"] == cal.world.worst_index + 1
    assert sorted(os.listdir(tmp_path)) == ["calibration.toml"]  # no temporary file left


def test_homography_calibration_round_trip(tmp_path):
    cal = new_calibration(fit_homography(PIXELS, WORLD), 480, 640, 0.0)
    path = tmp_path / "h.toml"
    save_calibration(cal, path)
    back = load_calibration(path)
    assert back == cal and back.world.model == "homography" and back.intrinsics is None
    assert back.created == cal.created and "T" in back.created


def test_save_never_replaces_a_file_unless_asked(tmp_path):
    path = tmp_path / "calibration.toml"
    path.write_text("precious")
    with pytest.raises(CalibrationError, match="already there; choose another file or allow overwriting"):
        save_calibration(_lab_cal(), path)
    assert path.read_text() == "precious"
    save_calibration(_lab_cal(), path, overwrite=True)
    assert load_calibration(path) == _lab_cal()
    with pytest.raises(CalibrationError, match="does not exist"):
        save_calibration(_lab_cal(), tmp_path / "no" / "such.toml")


def test_default_path_is_in_the_user_config_folder(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    assert default_calibration_path() == tmp_path / "rhino-lab" / "calibration.toml"


def test_image_to_world_without_a_world_model_says_how_to_make_one():
    cal = Calibration(480, 640, 3.8, "2025-02-01T09:30:00+00:00", None, INTRINSICS)
    with pytest.raises(CalibrationError, match="rhino-lab calibrate world"):
        cal.image_to_world(1.0, 2.0)


def _broken(tmp_path, old: str, new: str):
    text = calibration_to_toml(_lab_cal(intrinsics=INTRINSICS))
    assert old in text, old
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(CalibrationError) as err:
        load_calibration(path)
    return str(err.value)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("rows_px = 480", 'rows_px = "480"', 'bad.toml: rows_px: expected a whole number, got "480"'),
        ("rows_px = 480", "rows_px = 0", "bad.toml: rows_px: expected a whole number from 1 to 8192"),
        ("beta_px_per_cm = ", "beta_px_per_cm = -", "bad.toml: world.beta_px_per_cm: expected a scale greater than 0"),
        ('model = "lab"', 'model = "affine"', 'bad.toml: world.model: expected "lab" or "homography", got "affine"'),
        ("block_top_cm = 3.8", "block_top_cm = nan", "bad.toml: block_top_cm: expected a height"),
        ("block_top_cm = 3.8", "block_tops_cm = 3.8", "bad.toml: calibration.block_tops_cm: unknown key"),
        ("format = 1", "format = 2", "bad.toml: format: expected 1 (the format this rhino-lab reads), got 2"),
        ("pixels_rc = [[", "pixels_rc = [[1.0, 2.0], [", "world.world_cm: expected 10 points, one for each"),
        ("world_cm = [[20.0, -10.0]", "world_cm = [[20.0]", "world.world_cm[0]: expected a list of 2 numbers"),
        ("camera_matrix = [600.0, ", "camera_matrix = [", "intrinsics.camera_matrix: expected a list of 9 numbers"),
        ("[intrinsics]\ncols_px = 640", "[intrinsics]\ncols_px = 1280", "intrinsics.cols_px: expected the calibration's"),
        ("created = ", "created = 5\n#", "bad.toml: created: expected a string, got 5"),
        ("[world]", "[world", "bad.toml: not valid TOML"),
    ],
)
def test_a_file_that_does_not_parse_names_the_wrong_key(tmp_path, old, new, message):
    assert message in _broken(tmp_path, old, new)


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(CalibrationError, match="cannot read the calibration: No such file"):
        load_calibration(tmp_path / "none.toml")
    with pytest.raises(CalibrationError, match="a folder, not a file"):
        load_calibration(tmp_path)
    text = calibration_to_toml(_lab_cal()).replace('model = "lab"\n', "")
    (tmp_path / "m.toml").write_text(text)
    with pytest.raises(CalibrationError, match="world.model: expected .*the key is missing"):
        load_calibration(tmp_path / "m.toml")


def test_messages_record_what_the_session_uses():
    bus = Bus(clock_ns=lambda: 1)
    lab = dict(calibration_messages(_lab_cal(intrinsics=INTRINSICS)))
    assert set(lab) == {CAMERA_CALIBRATION, TABLE_CALIBRATION}
    table = lab[TABLE_CALIBRATION]
    cam = _lab_cal().world.camera
    cal = _lab_cal()
    assert table == TableCalibration(240.0, 320.0, cam.beta_px_per_cm, cam.theta_deg, cam.tx_cm, cam.ty_cm,
                                     480, 640, cal.block_top_cm, cal.world.rms_cm)
    intr = lab[CAMERA_CALIBRATION]
    assert isinstance(intr, CameraIntrinsics) and (intr.width, intr.height) == (640, 480)
    assert intr.k == INTRINSICS.camera_matrix and intr.d == INTRINSICS.distortion and len(intr.p) == 12
    hom_cal = new_calibration(fit_homography(PIXELS, WORLD), 480, 640, 3.8)
    hom = dict(calibration_messages(hom_cal))
    assert set(hom) == {TABLE_HOMOGRAPHY}
    assert hom[TABLE_HOMOGRAPHY] == TableHomography(hom_cal.world.homography, hom_cal.world.rms_cm, 3.8)
    assert TABLE_HOMOGRAPHY in {t.name for t in TOPICS}
    for topic, message in [*lab.items(), *hom.items()]:
        bus.publish(topic, message)  # the bus accepts each on its topic


# ------------------------------------------------------------------ pairs CSV
def test_pairs_round_trip_and_any_column_order(tmp_path):
    path = tmp_path / "pairs.csv"
    path.write_text(pairs_to_csv(PIXELS, WORLD))
    pairs = read_pairs_csv(path)
    assert pairs.pixels_rc == tuple(PIXELS) and pairs.world_cm == tuple(WORLD)
    swapped = parse_pairs_csv("x_cm, y_cm, row, col\n\n30, 0, 240, 320\n", "p.csv")
    assert swapped.pixels_rc == ((240.0, 320.0),) and swapped.world_cm == ((30.0, 0.0),) and swapped.labels == ("line 3",)
    bom = parse_pairs_csv("\ufeffrow,col,x_cm,y_cm\n1,2,3,4\n".removeprefix("\ufeff"), "p.csv")
    assert bom.pixels_rc == ((1.0, 2.0),)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("row,col,x_cm,y_cm\n1,2,3,abc\n", "p.csv: line 2, column y_cm: 'abc' is not a number"),
        ("row,col,x_cm,y_cm\n1,2,3,nan\n", "p.csv: line 2, column y_cm: 'nan' is not a finite number"),
        ("row,col,x_cm\n1,2,3\n", "p.csv: line 1: the column y_cm is missing; expected the header row,col,x_cm,y_cm"),
        ("row,col,x_cm,y_cm\n1,2,3\n", "p.csv: line 2: 3 values, expected 4"),
        ("row,col,x_cm,z_cm\n", "p.csv: line 1: unknown column 'z_cm'"),
        ("240,320,30,0\n", "p.csv: line 1: unknown column '240'"),
        ("", "p.csv: empty; expected the header row,col,x_cm,y_cm"),
        ("row,row,col,x_cm,y_cm\n", "a column is named twice"),
    ],
)
def test_a_malformed_pairs_file_says_which_line_and_column(text, message):
    with pytest.raises(CalibrationError) as err:
        parse_pairs_csv(text, "p.csv")
    assert message in str(err.value)
