"""Hostile input to every command, as a subprocess: the contract of `cli_contract` holds.

A table of the cases issue 10 named (and what hunting found), then
generated command lines (hypothesis) built from the same hostile values.
The whole file is bounded to about a minute: the table runs two cases at a
time; `RHINO_FUZZ_EXAMPLES=500 make test` hunts longer.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from cli_contract import check_case
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

FAST = ["--sim-clock", "fast"]

# Each case: (argv, why). `{d}` is the folder of hostile files.
CASES: list[tuple[list[str], str]] = [
    # recordings: data loss and odd files
    (["recover", "{d}/cut.mcap.part", "-o", "{d}/cut.mcap.part"], "output is the source"),
    (["recover", "{d}/cut.mcap.part", "-o", "{d}/whole.mcap"], "output exists"),
    (["recover", "{d}/cut.mcap.part", "-o", "{d}/adir"], "output is a directory"),
    (["recover", "{d}/cut.mcap.part", "-o", "{d}/full_device", "--json"], "output is a device"),
    (["recover", "{d}/header_only.mcap"], "nothing to recover"),
    (["recover", "{d}/fifo"], "a FIFO"),
    (["info", "{d}/fifo", "--json"], "a FIFO"),
    (["cat", "{d}/zero_device"], "a character device"),
    (["info", "{d}/noise.bin"], "not MCAP"),
    (["replay", "{d}/header_only.mcap"], "replay of an empty recording"),
    (["replay", "{d}/noise.bin"], "replay of noise"),
    (["replay", "{d}/adir"], "replay of a directory"),
    # exports and re-enactment (issue 15)
    (["export", "{d}/fifo", "--frames", "{d}/frames"], "export of a FIFO"),
    (["export", "{d}/cut.mcap.part", "--topic", "/log", "--csv", "{d}/log.csv"], "export of a truncated file"),
    (["export", "{d}/whole.mcap", "--topic", "/log", "--csv", "{d}/full_device"], "a CSV onto a device"),
    (["export", "{d}/whole.mcap", "--topic", "/log", "--csv", "{d}/whole.mcap", "--force"], "a CSV over its source"),
    (["export", "{d}/whole.mcap", "--topic", "/log", "--csv", "{d}/calibration.toml", "--json"], "a CSV that exists"),
    (["export", "{d}/whole.mcap", "--frames", "{d}/frames", "--json"], "frames of a file without any"),
    (["replay", "{d}/whole.mcap", "--reenact", "--json"], "re-enact a file without commands"),
    (["--port", "{d}/fifo", "replay", "{d}/header_only.mcap", "--reenact"], "re-enact an empty file to a FIFO"),
    # pick and place (lab 6.4.3): refused before anything moves
    (["pick-place", "--pick", "250,330", "--place", "250,330", "--calibration", "{d}/calibration.toml"],
     "a pick pixel on no block"),
    (["pick-place", "--pick", "179,99", "--place", "140,535", "--calibration", "{d}/calibration.toml", "--json"],
     "a place on a block"),
    (["pick-place", "--pick", "179,99", "--place", "479,639", "--calibration", "{d}/calibration.toml"],
     "a place off the table, out of reach"),
    (["pick-place", "--pick", "5,abc", "--place", "250,330", "--calibration", "{d}/calibration.toml"],
     "a pixel that is not a number"),
    (["pick-place", "--pick", "179,99", "--place", "900,-3", "--calibration", "{d}/calibration.toml", "--json"],
     "a pixel outside the image"),
    (["pick-place", "--pick", "179,99", "--place", "250,330", "--calibration", "{d}/program.toml"],
     "a calibration that is not TOML"),
    (["pick-place", "--pick", "179,99", "--place", "250,330", "--calibration", "{d}/fifo"], "a calibration FIFO"),
    (["vision", "--json"], "vision with no image and no synthetic camera"),
    # numbers that are not numbers
    (["--dh", "{d}/inf_dh.txt", "fk", "--json", "0", "90", "-90", "0", "0"], "infinite a2"),
    (["--robot", "{d}/nan_a.toml", "fk", "--json", "0", "90", "-90", "0", "0"], "a_cm = nan"),
    (["--robot", "{d}/inf_d.toml", "ik", "30", "11", "5", "0", "0"], "d_cm = inf"),
    (["--robot", "{d}/grip_b.toml", *FAST, "grip", "--json"], "gripper on a joint motor"),
    (["--dh", "{d}/inf_dh.txt", "dh", "export", "{d}/out_dh.txt"], "export of an infinite table"),
    (["ik", "30", "11", "5", "0", "1e300"], "a huge roll"),
    (["ik", "--json", "1e999", "0", "0", "0", "0"], "an infinite x"),
    (["fk", "nan", "0", "0", "0", "0"], "a NaN angle"),
    (["fk", "--json", "0", "0", "0", "0", "1" + "0" * 400], "a 400-digit angle"),
    (["--dh", "{d}/alpha0_dh.txt", "fk", "--json", "0", "90", "-90", "0", "0"], "FK of any table"),
    (["--dh", "{d}/four_dh.txt", "fk", "0", "0", "0", "0", "0"], "a table of four joints"),
    (["--dh", "{d}/bom_dh.txt", "fk", "--json", "0", "90", "-90", "0", "0"], "a byte-order mark"),
    (["--dh", "{d}/fifo", "fk", "0", "0", "0", "0", "0"], "a DH FIFO"),
    (["--robot", "{d}/zero_device", "config", "show"], "a config device"),
    (["--robot", "{d}/adir", "config", "show"], "a config directory"),
    # messages that do not help
    (["fk", "--json", "0", "0", "0"], "argument error with --json"),
    (["ik", "--json", "x", "0", "0", "0", "0"], "not a number with --json"),
    (["--json"], "--json with no command"),
    (["--port", "socket://", "status", "--json"], "socket URL without host"),
    (["--port", "socket://localhost:99999", "status"], "port number out of range"),
    (["--port", "loop://?logging=loud", "status"], "a bad pyserial option"),
    (["--port", "nosuch://x", "status"], "an unknown scheme"),
    (["--port", "{d}/noise.bin", "status", "--json"], "a regular file as a port"),
    (["--port", "{d}/fifo", "status"], "a FIFO as a port"),
    (["vision", "{d}/fifo"], "vision on a FIFO"),
    (["vision", "{d}/zero_device", "--json"], "vision on a device"),
    (["vision", "{d}/adir"], "vision on a directory"),
    (["vision", "{d}/huge_header.png", "--json"], "an image too large for OpenCV"),
    (["vision", "{d}/big_header.png"], "an image of 20000 x 20000"),
    (["vision", "{d}/noise.png"], "an image that is not one"),
    (["vision", "{d}/empty.txt"], "an empty file"),
    (["vision", "{d}/huge_header.png", "--roi", "-10,0,100,100"], "a negative ROI"),
    # robot commands with bad values
    (["move", "nan", "0", "0", "0", "0", "--json"], "a NaN count"),
    (["jog", "F", "1e400"], "an infinite jog"),
    (["jog", "Q", "10"], "an unknown motor"),
    (["hanoi", "--from", "1", "--to", "1"], "the same base twice"),
    (["hanoi", "--from", "1", "--to", "3", "--blocks", "0", "--json"], "no blocks"),
    (["hanoi", "--from", "1", "--to", "3", "--bases", "{d}/program.toml"], "bases that do not parse"),
    # lab 6 calibration (issue 12)
    (["calibrate", "world", "--pairs", "{d}/pairs_bad_number.csv"], "a pairs CSV with a bad number"),
    (["calibrate", "world", "--pairs", "{d}/pairs_huge_number.csv", "--json"], "a 400-digit coordinate"),
    (["calibrate", "world", "--pairs", "{d}/pairs_no_y.csv", "--json"], "a pairs CSV without y_cm"),
    (["calibrate", "world", "--pairs", "{d}/pairs_same.csv"], "two identical pixels"),
    (["calibrate", "world", "--pairs", "{d}/pairs_one.csv", "--json"], "fewer than 2 points"),
    (["calibrate", "world", "--pairs", "{d}/pairs_line.csv", "--model", "homography"], "collinear points"),
    (["calibrate", "world", "--pairs", "{d}/pairs.csv", "--image-size", "0x480"], "an image size of 0x480"),
    (["calibrate", "world", "--pairs", "{d}/pairs.csv", "--image-size", "640x480x3", "--json"], "a bad image size"),
    (["calibrate", "world", "--pairs", "{d}/pairs.csv", "--out", "{d}/calibration.toml"], "an --out that exists"),
    (["calibrate", "world", "--pairs", "{d}/pairs.csv", "--out", "{d}/pairs.csv", "--force"], "--out is the pairs"),
    (["calibrate", "world", "--pairs", "{d}/pairs.csv", "--out", "{d}/adir", "--json"], "--out is a directory"),
    (["calibrate", "world", "--pairs", "{d}/fifo"], "pairs from a FIFO"),
    (["calibrate", "world", "--pairs", "{d}/noise.bin", "--json"], "pairs from noise"),
    (["calibrate", "world", "--pairs", "{d}/pairs.csv", "--block-top-cm", "nan"], "a NaN block top"),
    (["vision", "{d}/noise.png", "--calibration", "{d}/calibration_no_keys.toml", "--json"], "a calibration missing keys"),
    (["vision", "{d}/noise.png", "--calibration", "{d}/fifo"], "a calibration FIFO"),
    # vision modes and the blocks preset (issue 13)
    (["vision", "{d}/table.png", "--min-area", "100", "--max-area", "50"], "a largest size under the noise threshold"),
    (["vision", "{d}/table.png", "--max-area", "0", "--json"], "a largest size of 0"),
    (["vision", "{d}/table.png", "--objects", "cubes"], "an unknown objects filter"),
    (["vision", "{d}/table.png", "--threshold", "local", "--json"], "an unknown threshold mode"),
    (["vision", "{d}/table.png", "--background", "{d}/table_small.png"], "a background of another size"),
    (["vision", "{d}/table.png", "--background", "{d}/noise.png", "--json"], "a background that is no image"),
    (["vision", "{d}/table.png", "--background", "{d}/fifo"], "a background FIFO"),
    (["vision", "{d}/table.png", "--background", "{d}/huge_header.png", "--objects", "blocks"],
     "a background too large"),
    (["vision", "{d}/table.png", "--objects", "blocks", "--out", "{d}/table.png"], "--out over the image"),
    # calibrate camera (issue 12)
    (["calibrate", "camera", "{d}/good_dh.txt"], "a text file as a chessboard photo"),
    (["calibrate", "camera", "{d}/noise.png", "{d}/fifo", "{d}/adir", "{d}/huge_header.png", "--json"],
     "nothing but bad images"),
    (["calibrate", "camera", "{d}/good_dh.txt", "--board", "1x6"], "a board of one column"),
    (["calibrate", "camera", "{d}/good_dh.txt", "--square-mm", "-3", "--json"], "a negative square"),
    (["calibrate", "camera", "{d}/good_dh.txt", "--square-mm", "1e999"], "an infinite square"),
    (["calibrate", "camera", "{d}/good_dh.txt", "--out", "{d}/adir"], "--out a directory"),
]


def _run_all(cases, tmp_path: Path) -> list[str]:
    def one(i_case):
        i, (argv, why) = i_case
        problems = check_case(argv, tmp_path / f"case{i}")
        return [f"[{why}] {p}" for p in problems]

    with ThreadPoolExecutor(max_workers=2) as pool:
        return [p for ps in pool.map(one, enumerate(cases)) for p in ps]


def test_every_named_hostile_case_keeps_the_contract(tmp_path):
    problems = _run_all(CASES, tmp_path)
    assert not problems, "\n".join(problems)


# ------------------------------------------------------------------ generated
HOSTILE_NUMBERS = ["nan", "-inf", "1e999", "1e300", "-1e-320", "0x10", "1_0", "", " ", "--", "-0",
                   "9" * 60, "½", "1,5", "12abc", "-999999"]
HOSTILE_FILES = ["{d}/fifo", "{d}/adir", "{d}/empty.txt", "{d}/noise.bin", "{d}/zero_device", "{d}/missing",
                 "{d}/cut.mcap.part", "{d}/header_only.mcap", "{d}/huge_header.png", "{d}/inf_dh.txt",
                 "{d}/nan_a.toml", "{d}/grip_b.toml", "{d}/bom_dh.txt"]
NOT_RECORDINGS = [f for f in HOSTILE_FILES if not f.endswith(".part")]
GLOBALS = [["--dh", f] for f in HOSTILE_FILES[:6]] + [["--robot", f] for f in HOSTILE_FILES[:6]] + [
    ["--port", p] for p in ("socket://", "rfc2217://:0", "loop://?timeout=x", "/dev/null", "{d}/fifo")
] + [["--protocol", "mark9"], ["--sim-clock", "slow"], ["--camera", "{d}/fifo"]]


def _command() -> st.SearchStrategy[list[str]]:
    number = st.one_of(st.sampled_from(HOSTILE_NUMBERS), st.floats(allow_nan=True).map(repr),
                       st.integers(-10**30, 10**30).map(str))
    path = st.sampled_from(HOSTILE_FILES)
    flag = st.sampled_from(["--json", "--all", "--matrices", "--color", "--hard", "--soft", "--force"])
    return st.one_of(
        st.tuples(st.just("fk"), st.lists(number, min_size=0, max_size=6), st.lists(flag, max_size=2)),
        st.tuples(st.just("ik"), st.lists(number, min_size=4, max_size=6), st.lists(flag, max_size=2)),
        st.tuples(st.sampled_from(["info", "cat", "recover", "vision"]),
                  st.lists(path, min_size=1, max_size=2), st.lists(flag, max_size=2)),
        # A readable recording would open the app: only files that are none.
        st.tuples(st.just("replay"), st.lists(st.sampled_from(NOT_RECORDINGS), min_size=1, max_size=1),
                  st.just([])),
        st.tuples(st.just("vision"), st.tuples(path, st.sampled_from(["--roi", "--min-area", "--out"]), number
                                              ).map(list), st.lists(flag, max_size=1)),
        st.tuples(st.sampled_from(["move", "jog", "status", "grip", "home"]),
                  st.lists(st.one_of(number, st.sampled_from(["F", "A", "Z", "--hard"])), max_size=6),
                  st.lists(flag, max_size=1)),
    ).map(lambda t: [t[0], *t[1], *t[2]])


@settings(max_examples=int(os.environ.get("RHINO_FUZZ_EXAMPLES", "24")), deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow], database=None)
@given(global_opts=st.lists(st.sampled_from(GLOBALS), max_size=2), command=_command())
def test_generated_command_lines_keep_the_contract(tmp_path_factory, global_opts, command):
    argv = [a for opt in global_opts for a in opt] + FAST + command
    problems = check_case(argv, tmp_path_factory.mktemp("gen"))
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("argv", [["fk", "0", "90", "-90", "0", "0"], ["--sim-clock", "fast", "status", "--json"]])
def test_the_harness_passes_good_commands(tmp_path, argv):
    """The contract is not so strict that valid commands break it."""
    assert check_case(argv, tmp_path) == []
