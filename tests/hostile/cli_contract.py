"""The CLI's contract under hostile input, checked on a real subprocess.

A case is an argument list run as `python -m app.cli ...` in a folder of
hostile files (`make_hostile_folder`). Whatever the input, the command must
- end within a time limit (no hang),
- exit 0 (it was valid after all) or 2 (refused), never with a traceback,
- say what was wrong in one short message (`rhino-lab: ...` or argparse's
  usage and message on stderr), or `{"error": ...}` on stdout with `--json`,
  which is always valid JSON without NaN or Infinity,
- show no number hundreds of digits long,
- lose nothing: every file that was there is still there, unchanged (a
  recovered `.part` may go only once its `.mcap` exists), no `.tmp` or
  `.mcap.part` is left behind.

>>> contract_problems(Outcome(("fk",), 2, "", "rhino-lab: bad angle\\n", False), {}, {})
[]
>>> contract_problems(Outcome(("fk", "--json"), 1, "NaN", "Traceback (most recent call last):", False), {}, {})
['exit status 1 (expected 0 or 2)', 'a traceback on stderr', "--json output is not JSON (NaN is not JSON): 'NaN'"]
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
import struct
import subprocess
import sys
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
CASE_TIMEOUT_S = 40.0
# Longer than any number a message should show (1e+300 is short).
_LONG_NUMBER = re.compile(r"\d{25,}")
_MAX_MESSAGE_LINES = 6

ROBOTICA_OK = """DOF=5
joint1 = revolute
a1 = 0
alpha1 = 90 Degree
d1 = 26.04
theta1 = q1
joint2 = revolute
a2 = 22.86
alpha2 = 0
d2 = 0
theta2 = q2
joint3 = revolute
a3 = 22.86
alpha3 = 0
d3 = 0
theta3 = q3
joint4 = revolute
a4 = 0.95
alpha4 = 90 Degree
d4 = 0
theta4 = q4
joint5 = revolute
a5 = 0
alpha5 = 0
d5 = 16.83
theta5 = q5
"""


@dataclass(frozen=True)
class Outcome:
    argv: tuple[str, ...]
    returncode: int | None  # None: killed at the time limit
    stdout: str
    stderr: str
    timed_out: bool


def _png_header_only(width_px: int, height_px: int) -> bytes:
    """A PNG signature and IHDR claiming a size, with a tiny (wrong) IDAT: huge in name only."""

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    ihdr = struct.pack(">IIBBBBB", width_px, height_px, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b"")


def _mcap_files(folder: Path) -> None:
    """A whole recording, a cut `.part` of it, and one holding only a header."""
    from mcap.writer import Writer

    from recordings.codec import encode
    from recordings.schemas import schema_bytes

    with open(folder / "header_only.mcap", "wb") as f:
        w = Writer(f)
        w.start()
        f.flush()
    buf = folder / "whole.mcap"
    with open(buf, "wb") as f:
        w = Writer(f, chunk_size=4096)
        w.start()
        sid = w.register_schema("foxglove.Log", "jsonschema", schema_bytes("foxglove.Log"))
        cid = w.register_channel("/log", "json", sid)
        from rhino.topics.messages import LogLine

        for i in range(200):
            w.add_message(cid, i * 1000, encode("foxglove.Log", LogLine(1, f"line {i}", "test"), i * 1000), i * 1000)
        w.finish()
    data = buf.read_bytes()
    (folder / "cut.mcap.part").write_bytes(data[: len(data) // 2])


# Device nodes of our own, so that a regression overwrites these and not /dev/full or /dev/zero.
DEVICES = {"full_device": (1, 7), "zero_device": (1, 5)}


def _devices(folder: Path) -> None:
    """`full_device` and `zero_device` as character devices where we may make them (root),
    else as links to the system's (nothing writes through them then: see `kinds`)."""
    for name, (major, minor) in DEVICES.items():
        try:
            os.mknod(folder / name, 0o666 | stat.S_IFCHR, os.makedev(major, minor))
        except (PermissionError, AttributeError):
            os.symlink(f"/dev/{name.split('_')[0]}", folder / name)


def kinds(folder: Path) -> dict[str, str]:
    """Relative path -> the kind of every entry that is no regular file (fifo, device, dir)."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = Path(root) / name
            mode = os.lstat(p).st_mode
            if not stat.S_ISREG(mode):
                out[str(p.relative_to(folder))] = stat.filemode(mode)[0]
    return out


def make_hostile_folder(folder: Path) -> Path:
    """Every kind of bad input file the cases refer to as `{d}/NAME`."""
    import numpy as np

    folder.mkdir(parents=True, exist_ok=True)
    os.mkfifo(folder / "fifo")
    _devices(folder)
    (folder / "adir").mkdir()
    (folder / "empty.txt").write_bytes(b"")
    (folder / "noise.bin").write_bytes(np.random.default_rng(7).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    (folder / "noise.png").write_bytes((folder / "noise.bin").read_bytes())
    (folder / "good_dh.txt").write_text(ROBOTICA_OK)
    (folder / "bom_dh.txt").write_bytes("\ufeff".encode() + ROBOTICA_OK.encode())
    (folder / "inf_dh.txt").write_text(ROBOTICA_OK.replace("a2 = 22.86", "a2 = 1e999"))
    (folder / "alpha0_dh.txt").write_text(ROBOTICA_OK.replace("alpha1 = 90 Degree", "alpha1 = 0"))
    (folder / "four_dh.txt").write_text(ROBOTICA_OK.replace("DOF=5", "DOF=4"))
    xr4 = (REPO / "rhino" / "data" / "xr4.toml").read_text()
    (folder / "nan_a.toml").write_text(xr4.replace("a_cm = 22.86", "a_cm = nan", 1))
    (folder / "inf_d.toml").write_text(xr4.replace("d_cm = 26.04", "d_cm = inf", 1))
    (folder / "grip_b.toml").write_text(xr4.replace('motor = "A"', 'motor = "B"', 1))
    (folder / "huge_header.png").write_bytes(_png_header_only(50000, 50000))
    (folder / "big_header.png").write_bytes(_png_header_only(20000, 20000))
    (folder / "program.toml").write_text("not = [valid\n")
    good_pairs = "row,col,x_cm,y_cm\n240,320,30,0\n240,460,30,10\n380,320,40,0\n380,460,40,10\n300,400,35,5\n"
    (folder / "pairs.csv").write_text(good_pairs)
    (folder / "pairs_bad_number.csv").write_text(good_pairs.replace("30,10", "3O,10", 1))
    (folder / "pairs_huge_number.csv").write_text(good_pairs.replace("30,10", "1" + "0" * 400 + ",10", 1))
    (folder / "pairs_no_y.csv").write_text("row,col,x_cm\n240,320,30\n240,460,30\n")
    (folder / "pairs_same.csv").write_text("row,col,x_cm,y_cm\n240,320,30,0\n240,320,31,0\n")
    (folder / "pairs_one.csv").write_text("row,col,x_cm,y_cm\n240,320,30,0\n")
    (folder / "pairs_line.csv").write_text("row,col,x_cm,y_cm\n" + "".join(f"{100 + 10 * i},{50 + 20 * i},{i},{2 * i + 1}\n" for i in range(5)))
    (folder / "calibration_no_keys.toml").write_text("format = 1\n")
    _images(folder)
    _mcap_files(folder)
    _calibration(folder)
    return folder


def _images(folder: Path) -> None:
    """`table.png` (a 160x120 board with two blocks) and `table_small.png` (80x60): real images."""
    import cv2
    import numpy as np

    table = np.full((120, 160, 3), 230, np.uint8)
    table[20:40, 20:40] = (40, 40, 160)
    table[60:80, 90:110] = (150, 60, 30)
    cv2.imwrite(str(folder / "table.png"), table)
    cv2.imwrite(str(folder / "table_small.png"), table[::2, ::2])


def _calibration(folder: Path) -> None:
    """`calibration.toml`: the simulator's camera exactly (pick-place cases need a good one)."""
    from rhino.config import load_default_config
    from vision.calibration.file import new_calibration, save_calibration
    from vision.calibration.world import fit_lab_model
    from vision.sim_view import table_camera

    camera = table_camera(load_default_config().scene)
    world = [(30.0, -8.0), (41.0, -4.0), (28.0, 30.0), (35.0, 11.0)]
    pixels = [tuple(float(v) for v in camera.world_to_image(x, y)) for x, y in world]
    fit = fit_lab_model(pixels, world, camera.rows_px, camera.cols_px)
    save_calibration(new_calibration(fit, camera.rows_px, camera.cols_px, 3.8), folder / "calibration.toml")


def snapshot(folder: Path) -> dict[str, str]:
    """Relative path -> sha256 of every regular file below `folder`."""
    out = {}
    for root, _dirs, files in os.walk(folder):
        for name in files:
            p = Path(root) / name
            if p.is_file() and not p.is_symlink():
                try:
                    out[str(p.relative_to(folder))] = hashlib.sha256(p.read_bytes()).hexdigest()
                except OSError:
                    pass
    return out


def run_case(argv: list[str], folder: Path, record_dir: Path, timeout_s: float = CASE_TIMEOUT_S) -> Outcome:
    """Run `rhino-lab ARGV` with `{d}` standing for `folder`; never raises for the command's sake."""
    args = [a.replace("{d}", str(folder)) for a in argv]
    env = dict(os.environ)
    env["XDG_DATA_HOME"] = str(record_dir.parent / "xdg-data")
    env.setdefault("PYTHONPATH", str(REPO))
    # Compiled modules kept between cases (outside the repo): without them every case
    # compiles the app's sources again, a third of its time where bytecode is not written.
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = str(record_dir.parent.parent / "pycache")
    full = [sys.executable, "-m", "app.cli", "--record-dir", str(record_dir), *args]
    try:
        proc = subprocess.run(
            full, cwd=folder, env=env, stdin=subprocess.DEVNULL, capture_output=True,
            text=True, errors="replace", timeout=timeout_s,
        )
    except subprocess.TimeoutExpired as exc:
        def text(b) -> str:
            return b.decode(errors="replace") if isinstance(b, bytes) else (b or "")
        return Outcome(tuple(args), None, text(exc.stdout), text(exc.stderr), True)
    return Outcome(tuple(args), proc.returncode, proc.stdout, proc.stderr, False)


def _reject_constant(name: str) -> None:
    raise ValueError(f"{name} is not JSON")


def _json_problems(stdout: str, returncode: int) -> list[str]:
    lines = [line for line in stdout.splitlines() if line.strip()]
    if not lines:
        return ["--json printed nothing on stdout"]
    try:
        if len(lines) == 1:
            docs = [json.loads(lines[0], parse_constant=_reject_constant)]
        else:
            docs = [json.loads(line, parse_constant=_reject_constant) for line in lines]
    except ValueError as exc:
        try:  # an indented single document
            docs = [json.loads(stdout, parse_constant=_reject_constant)]
        except ValueError:
            return [f"--json output is not JSON ({exc}): {stdout[:200]!r}"]
    if returncode == 2 and not (isinstance(docs[-1], dict) and isinstance(docs[-1].get("error"), str)):
        return [f'--json failure without {{"error": ...}}: {stdout[:200]!r}']
    return []


def contract_problems(
    out: Outcome, before: dict[str, str], after: dict[str, str], record_files: list[str] | None = None,
    kinds_before: dict[str, str] | None = None, kinds_after: dict[str, str] | None = None,
) -> list[str]:
    """What `out` broke of the contract (empty: kept it)."""
    problems = []
    if out.timed_out:
        return [f"no answer within {CASE_TIMEOUT_S:.0f} s (a hang)"]
    if out.returncode not in (0, 2):
        problems.append(f"exit status {out.returncode} (expected 0 or 2)")
    if "Traceback (most recent call last)" in out.stderr + out.stdout:
        problems.append("a traceback on stderr")
    as_json = "--json" in out.argv[: out.argv.index("--")] if "--" in out.argv else "--json" in out.argv
    if as_json:
        problems += _json_problems(out.stdout, out.returncode or 0)
    elif out.returncode == 2:
        message = [line for line in out.stderr.splitlines() if line.strip()]
        if not message:
            problems.append("refused without a message on stderr")
        elif len(message) > _MAX_MESSAGE_LINES:
            problems.append(f"a message of {len(message)} lines (one clear message expected)")
    if _LONG_NUMBER.search(out.stderr) or (out.returncode == 2 and _LONG_NUMBER.search(out.stdout)):
        problems.append("a number of 25 or more digits in the message (show it short)")
    for name, digest in before.items():
        if name not in after:
            recovered = name.endswith(".mcap.part") and name[: -len(".part")] in after
            if not recovered:
                problems.append(f"{name} was removed")
        elif after[name] != digest:
            problems.append(f"{name} was changed")
    for name, kind in (kinds_before or {}).items():
        if (kinds_after or {}).get(name) != kind:
            problems.append(f"{name} (a {kind!r} entry) was replaced or removed")
    for name in after:
        if name not in before and (name.endswith(".tmp") or name.endswith(".part")):
            problems.append(f"{name} was left behind")
    for name in record_files or []:
        if name.endswith(".part") or name.endswith(".tmp"):
            problems.append(f"the session recording {name} was left unfinished")
    return problems


def run_in_hostile_folder(argv: list[str], workdir: Path,
                          add_files: Callable[[Path], None] | None = None) -> tuple[Outcome, Path, list[str]]:
    """Build a fresh hostile folder in `workdir` (with `add_files(folder)`'s files too), run the case.

    Returns the outcome, the folder and what the case broke of the contract.
    """
    folder = make_hostile_folder(workdir / "files")
    if add_files is not None:
        add_files(folder)
    record_dir = workdir / "recordings"
    record_dir.mkdir()
    before, kinds_before = snapshot(folder), kinds(folder)
    out = run_case(argv, folder, record_dir)
    after, kinds_after = snapshot(folder), kinds(folder)
    recorded = sorted(p.name for p in record_dir.iterdir())
    return out, folder, contract_problems(out, before, after, recorded, kinds_before, kinds_after)


def with_the_run(problems: list[str], out: Outcome) -> list[str]:
    """`problems`, and if there are any, the command, its exit status and its output's ends after them."""
    if problems:
        problems.append(
            f"(rhino-lab {' '.join(out.argv)} -> {out.returncode}; stdout {out.stdout[-300:]!r}; "
            f"stderr {out.stderr[-600:]!r})"
        )
    return problems


def check_case(argv: list[str], workdir: Path) -> list[str]:
    """Build a fresh hostile folder in `workdir`, run the case, return what it broke."""
    out, _folder, problems = run_in_hostile_folder(argv, workdir)
    return with_the_run(problems, out)
