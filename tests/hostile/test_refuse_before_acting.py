"""Issue 25: files and checks that must refuse before anything moves or is written, on a real subprocess.

Each case keeps the contract of `cli_contract` (no traceback, exit 0 or 2, one
message, nothing lost) and says what it must: the refusal's words, that nothing
moved (the robot commands say "nothing was moved"), that no file was written.
The hostile folder of `cli_contract` gets this file's own files beside its own.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np
from cli_contract import make_hostile_folder, run_in_hostile_folder, with_the_run

FAST = ["--sim-clock", "fast"]
DEEP = "x = " + "[" * 5000 + "]" * 5000 + "\n"
DOTTED = ".".join(["a"] * 5000) + " = 1\n"
PAIRS = "row,col,x_cm,y_cm\n240,320,30,0\n240,460,30,{y}\n380,320,40,0\n380,460,40,10\n300,400,35,5\n"


def _bases(base2: tuple[float, float]) -> str:
    return (f"[base1]\nx_cm = 41.0\ny_cm = -4.0\n[base2]\nx_cm = {base2[0]}\ny_cm = {base2[1]}\n"
            "[base3]\nx_cm = 41.0\ny_cm = 26.0\n")


def _singular(folder: Path) -> str:
    text = (folder / "calibration.toml").read_text()
    start = text.index("[world]")
    return text[:start] + ('[world]\nmodel = "homography"\nhomography = [1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 1.0]\n'
                           "pixels_rc = [[240.0, 320.0]]\nworld_cm = [[30.0, 0.0]]\n")


def _extra_files(folder: Path) -> None:
    (folder / "deep.toml").write_text(DEEP)
    (folder / "dotted.toml").write_text(DOTTED)
    (folder / "bases_same.toml").write_text(_bases((41.0, -4.0)))
    (folder / "bases_close.toml").write_text(_bases((41.0, -2.6)))
    (folder / "bases_zero.toml").write_text(_bases((0.0, 0.0)))
    (folder / "singular.toml").write_text(_singular(folder))
    (folder / "pairs_1e300.csv").write_text(PAIRS.format(y="1e300"))
    for name, (rows, cols) in {"tiny1.png": (1, 1), "tiny8.png": (8, 8), "thin.png": (3, 200)}.items():
        cv2.imwrite(str(folder / name), np.full((rows, cols, 3), 120, np.uint8))


def _pixel(folder: Path, x_cm: float, y_cm: float) -> str:
    """The pixel of a world point in the simulator's camera (calibration.toml is that camera exactly)."""
    from rhino.config import load_default_config
    from vision.sim_view import table_camera

    r, c = table_camera(load_default_config().scene).world_to_image(x_cm, y_cm)
    return f"{round(float(r))},{round(float(c))}"


# (argv, why, words the output must hold, a file that must not exist afterwards)
CASES: list[tuple[list[str], str, list[str], str | None]] = [
    # deeply nested TOML wherever a TOML is read
    (["--robot", "{d}/deep.toml", "config", "show"], "a robot config 5000 deep", ["nested 5000 levels deep"], None),
    (["--robot", "{d}/dotted.toml", "fk", "--json", "0", "90", "-90", "0", "0"], "dotted keys 5000 deep",
     ["levels deep, deeper than 32"], None),
    ([*FAST, "hanoi", "--from", "1", "--to", "3", "--bases", "{d}/deep.toml"], "bases 5000 deep",
     ["nested 5000 levels deep", "nothing was moved"], None),
    (["vision", "{d}/table.png", "--calibration", "{d}/deep.toml", "--json"], "a calibration 5000 deep",
     ["nested 5000 levels deep"], None),
    ([*FAST, "pick-place", "--pick", "179,99", "--place", "250,330", "--calibration", "{d}/dotted.toml"],
     "a pick-place calibration 5000 deep", ["levels deep", "nothing was moved"], None),
    # a singular homography
    (["vision", "{d}/table.png", "--calibration", "{d}/singular.toml"], "a singular homography",
     ["world.homography: it is singular"], None),
    ([*FAST, "pick-place", "--pick", "179,99", "--place", "250,330", "--calibration", "{d}/singular.toml", "--json"],
     "pick-place with a singular homography", ["it is singular", "nothing was moved"], None),
    # images under what the pipeline needs
    (["vision", "{d}/tiny1.png", "--color"], "a 1 px image in colour mode",
     ["1 x 1 px is too small to analyse; expected at least 16 x 16 px"], None),
    (["vision", "{d}/thin.png", "--threshold", "adaptive", "--json"], "a 3 px high image",
     ["200 x 3 px is too small"], None),
    (["vision", "{d}/table.png", "--color", "--roi", "0,0,4,4"], "a region of 5 px", ["too small"], None),
    (["calibrate", "camera", "{d}/tiny8.png", "{d}/tiny1.png", "--json"], "chessboard photos under 15 px",
     ["8 x 8 px is too small", "1 x 1 px is too small"], None),
    (["vision", "{d}/table.png", "--background", "{d}/tiny1.png"], "a 1 px background", ["too small"], None),
    # Hanoi bases checked before the first motion
    ([*FAST, "hanoi", "--from", "1", "--to", "3", "--bases", "{d}/bases_same.toml"], "two bases on one spot",
     ["base 1 and base 2 are 0.0 cm apart", "nothing was moved"], None),
    ([*FAST, "hanoi", "--from", "1", "--to", "3", "--bases", "{d}/bases_close.toml", "--json"],
     "two bases 1.4 cm apart", ["base 1 and base 2 are 1.4 cm apart", "nothing was moved"], None),
    ([*FAST, "hanoi", "--from", "1", "--to", "3", "--bases", "{d}/bases_zero.toml"], "a base at (0, 0)",
     ["on the robot's base", "nothing was moved"], None),
    # calibrate world: nothing written that its loader refuses
    (["calibrate", "world", "--pairs", "{d}/pairs_1e300.csv", "--out", "{d}/new_calibration.toml"],
     "a world point at 1e300 cm", ["line 3: the world point's y_cm = 1e+300 cm is out of range"],
     "new_calibration.toml"),
    (["calibrate", "world", "--pairs", "{d}/pairs_1e300.csv", "--model", "homography", "--out", "{d}/new.toml",
      "--json"], "a homography through a point at 1e300 cm", ["out of range"], "new.toml"),
]


def _pick_level_cases(folder: Path) -> list[tuple[list[str], str, list[str], str | None]]:
    single, tower, free = _pixel(folder, 30.0, -8.0), _pixel(folder, 41.0, -4.0), _pixel(folder, 34.0, 4.0)
    common = [*FAST, "pick-place", "--calibration", "{d}/calibration.toml"]
    return [
        ([*common, "--pick", single, "--place", free, "--pick-level", "3"], "--pick-level 3 on a single block",
         ["is at level 1", "nothing was moved"], None),
        ([*common, "--pick", tower, "--place", free, "--json"], "level 1 on a tower of 3",
         ["is at level 3", "nothing was moved"], None),
    ]


def _check(argv: list[str], words: list[str], absent: str | None, workdir: Path) -> list[str]:
    out, folder, problems = run_in_hostile_folder(argv, workdir, _extra_files)
    if out.returncode != 2:
        problems.append(f"exit status {out.returncode}: expected 2 (refused)")
    said = out.stdout + out.stderr
    problems += [f"the message does not say {w!r}" for w in words if w not in said]
    if absent is not None and (folder / absent).exists():
        problems.append(f"{absent} was written")
    return with_the_run(problems, out)


def test_every_case_refuses_before_anything_moves_or_is_written(tmp_path):
    cases = CASES + _pick_level_cases(make_hostile_folder(tmp_path / "probe"))

    def one(i_case):
        i, (argv, why, words, absent) = i_case
        return [f"[{why}] {p}" for p in _check(argv, words, absent, tmp_path / f"case{i}")]

    with ThreadPoolExecutor(max_workers=2) as pool:
        problems = [p for ps in pool.map(one, enumerate(cases)) for p in ps]
    assert not problems, "\n".join(problems)
