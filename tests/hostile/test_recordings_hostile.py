"""Recordings, export, replay and re-enactment under hostile input (issue 25): nothing lost, no crash.

Each case runs the CLI as a subprocess (`cli_contract.run_case`) and checks the
contract (exit 0 or 2, one message, no traceback, valid JSON) and what the case
is about: a link's target never written, nothing written before a refusal, NaN
never printed nor matched, eight sessions started at once all recorded.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from cli_contract import REPO, contract_problems, run_case, snapshot

from tests.recording_samples import camera_session, nan_world_session


@pytest.fixture
def files(tmp_path):
    folder = tmp_path / "files"
    folder.mkdir()
    camera_session(folder / "camera.mcap")
    nan_world_session(folder / "nan_world.mcap")
    (folder / "theirs.txt").write_text("someone's notes\n")
    (folder / "link.csv").symlink_to(folder / "theirs.txt")
    (folder / "records").mkdir()
    return folder


def _run(argv, files):
    before = snapshot(files)
    out = run_case(argv, files, files / "records")
    return out, contract_problems(out, before, snapshot(files))


def test_force_replaces_a_symbolic_link_never_the_file_it_points_to(files):
    out, problems = _run(["export", "{d}/camera.mcap", "--topic", "/log", "--csv", "{d}/link.csv", "--force"], files)
    assert problems == [] and out.returncode == 0, out.stderr
    assert (files / "theirs.txt").read_text() == "someone's notes\n"
    link = files / "link.csv"
    assert not link.is_symlink() and link.read_text().startswith("time_s,log_time_ns")


@pytest.mark.parametrize("argv, expected", [
    (["--csv", "{d}/out", "--frames", "{d}/out"], "is the --frames folder"),
    (["--csv", "{d}/out/index.csv", "--frames", "{d}/out"], "would be the frames' index.csv"),
    (["--csv", "{d}/out.csv", "--frames", "{d}/out", "--start", "5"], "0 to 0.200"),
    (["--csv", "{d}/out.csv", "--frames", "{d}/old_frames"], "already holds frame_00000.000s_00000.png"),
])
def test_an_export_that_would_be_refused_writes_nothing_first(files, argv, expected):
    (files / "old_frames").mkdir()
    (files / "old_frames" / "frame_00000.000s_00000.png").write_bytes(b"an earlier export")
    names = sorted(p.name for p in files.iterdir())
    out, problems = _run(["export", "{d}/camera.mcap", "--topic", "/log", *argv], files)
    assert problems == [] and out.returncode == 2
    assert expected in out.stderr
    assert sorted(p.name for p in files.iterdir()) == names  # no CSV, no folder, no temporary file


def test_the_csv_inside_an_existing_frames_folder_is_refused_before_writing(files):
    (files / "out").mkdir()
    out, problems = _run(["export", "{d}/camera.mcap", "--topic", "/log", "--csv", "{d}/out/index.csv",
                          "--frames", "{d}/out"], files)
    assert problems == [] and out.returncode == 2
    assert "would be the frames' index.csv" in out.stderr
    assert list((files / "out").iterdir()) == []


@pytest.mark.parametrize("window", [["--start", "1e300"], ["--end", "1e300"], ["--start", "-1"],
                                    ["--end", "nan"], ["--start", "inf", "--json"]])
def test_an_export_time_out_of_range_is_refused_with_the_range(files, window):
    out, problems = _run(["export", "{d}/camera.mcap", "--topic", "/log", "--csv", "{d}/out.csv", *window], files)
    assert problems == [] and out.returncode == 2
    text = json.loads(out.stdout)["error"] if "--json" in window else out.stderr
    assert "expected seconds from the recording's start, 0 to 0.200" in text
    assert not (files / "out.csv").exists()


def test_cat_prints_a_non_finite_number_as_null_and_says_so(files):
    out, problems = _run(["cat", "{d}/nan_world.mcap", "--topic", "/sim/world"], files)
    assert problems == [] and out.returncode == 0
    worlds = [json.loads(line, parse_constant=lambda name: pytest.fail(f"{name} printed")) for line in
              out.stdout.splitlines()]
    assert len(worlds) == 3 and worlds[1]["data"]["true_angles_deg"][0] is None
    assert worlds[1]["data"]["tool_position_cm"][2] is None
    assert "3 numbers that were not finite (NaN or Infinity) were printed as null" in out.stderr


def test_reenacting_a_world_with_nan_never_reports_a_match(files):
    out, problems = _run(["--sim-clock", "fast", "replay", "{d}/nan_world.mcap", "--reenact", "--yes", "--json"],
                         files)
    assert problems == [] and out.returncode == 2
    error = json.loads(out.stdout)["error"]
    assert "not finite values in this message" in error and "nothing was sent" in error
    assert '"matches": true' not in out.stdout


def test_eight_sessions_started_at_once_each_record_their_own_file(tmp_path):
    """Eight `status` at once into one folder, three rounds: every one records (the name taken
    between choosing and creating it is not the end of the session)."""
    import os

    record_dir = tmp_path / "records"
    env = dict(os.environ, PYTHONPATH=str(REPO), XDG_DATA_HOME=str(tmp_path / "xdg"))
    rounds, at_once = 3, 8
    for _ in range(rounds):
        procs = [subprocess.Popen([sys.executable, "-m", "app.cli", "--record-dir", str(record_dir),
                                   "--sim-clock", "fast", "status"], cwd=tmp_path, env=env,
                                  stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for _ in range(at_once)]
        results = [(p.wait(timeout=120), *p.communicate()) for p in procs]
        failed = [err for code, _out, err in results if code != 0 or "File exists" in err]
        assert failed == []
    finished = sorted(Path(record_dir).glob("*.mcap"))
    assert len(finished) == rounds * at_once
    assert list(Path(record_dir).glob("*.part")) == []


def test_a_csv_export_shows_a_non_finite_number_as_an_empty_cell(files):
    import csv

    out, problems = _run(["export", "{d}/nan_world.mcap", "--topic", "/sim/world", "--csv", "{d}/world.csv"], files)
    assert problems == [] and out.returncode == 0, out.stderr
    rows = list(csv.DictReader((files / "world.csv").open()))
    assert [r["true_angles_deg.0"] for r in rows] == ["10.0", "", "10.0"]
    assert "nan" not in (files / "world.csv").read_text().lower()
