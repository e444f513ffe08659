"""Issue 26: a headless move into an obstacle exits non-zero with the slip's message (the
same words the app shows), and keeps the CLI's contract (no traceback, one short message)."""

import json

import pytest
from cli_contract import run_in_hostile_folder, with_the_run

from rhino.config import load_default_config
from rhino.model.encoders import JOINT_MOTORS, angles_to_counts

INTO_TABLE = [0, 10, -110, 100, 0]
HINT = "the counts no longer match the arm; hard home (H) to re-zero"


def _into_the_table() -> list[str]:
    counts = angles_to_counts(load_default_config(), INTO_TABLE)
    return [str(counts[m]) for m in JOINT_MOTORS]


@pytest.mark.parametrize("protocol", ["mark3", "mark4"])
def test_a_move_into_the_table_exits_2_with_the_slip_message(tmp_path, protocol):
    argv = ["--sim-clock", "fast", "--protocol", protocol, "move", *_into_the_table()]
    out, _folder, problems = run_in_hostile_folder(argv, tmp_path)
    assert not with_the_run(problems, out), with_the_run(problems, out)
    assert out.returncode == 2
    assert "slipped against an obstacle" in out.stderr and HINT in out.stderr, out.stderr


def test_the_json_form_carries_the_same_message(tmp_path):
    argv = ["--sim-clock", "fast", "move", *_into_the_table(), "--json"]
    out, _folder, problems = run_in_hostile_folder(argv, tmp_path)
    assert not with_the_run(problems, out), with_the_run(problems, out)
    assert out.returncode == 2
    error = json.loads(out.stdout)["error"]
    assert "slipped against an obstacle" in error and HINT in error, error
