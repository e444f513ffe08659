"""`rhino-lab hanoi` as a user runs it: the simulator by default, recorded, JSON or text."""

import json

from app.cli import main
from recordings.reader import Recording
from rhino.tasks.hanoi_bases import default_bases, save_bases

FAST = ["--sim-clock", "fast"]


def run(capsys, *argv):
    code = main([*argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_run_ends_with_the_tower_at_the_destination_and_is_recorded(capsys, tmp_path):
    code, out, err = run(capsys, *FAST, "--record-dir", str(tmp_path), "hanoi", "--from", "3", "--to", "2", "--json")
    assert code == 0, out
    assert json.loads(out) == {"moves": 7, "violations": [], "final_towers": [[], [3, 2, 1], []]}
    files = list(tmp_path.glob("*.mcap"))
    assert len(files) == 1 and str(files[0]) in err
    with Recording.open(files[0]) as rec:
        assert rec.summary.finished
        assert rec.summary.topics["/rhino/program"].count > 7
        assert rec.summary.topics["/rhino/command"].count > 0


def test_text_run_with_two_blocks_lists_each_tower_bottom_to_top(capsys):
    code, out, err = run(capsys, *FAST, "--no-record", "hanoi", "--from", "2", "--to", "1", "--blocks", "2")
    assert code == 0
    assert out.splitlines()[:4] == ["done: 3 moves, the tower stands at base 1", "base 1: 2 1",
                                    "base 2: (empty)", "base 3: (empty)"]
    assert "move 3 of 3" in err


def test_refusals_exit_2_saying_why_and_move_nothing(capsys, tmp_path):
    code, out, _ = run(capsys, *FAST, "--no-record", "hanoi", "--from", "2", "--to", "2", "--json")
    assert code == 2
    assert json.loads(out) == {"error": "hanoi: the start and the destination are both base 2: "
                                        "choose two different bases"}
    bad = tmp_path / "bases.toml"
    bad.write_text("[base1]\nx_cm = 1\n")
    code, _, err = run(capsys, *FAST, "--no-record", "hanoi", "--from", "1", "--to", "3", "--bases", str(bad))
    assert code == 2
    assert "needs both x_cm and y_cm" in err and "nothing was moved" in err
    code, _, err = run(capsys, "--no-record", "--port", "/dev/ttyUSB9", "hanoi", "--from", "1", "--to", "3")
    assert code == 2 and "on a real robot give --bases FILE" in err


def test_a_bases_file_is_used(capsys, tmp_path, config):
    path = tmp_path / "bases.toml"
    save_bases(default_bases(config.scene), path)
    code, out, _ = run(capsys, *FAST, "--no-record", "hanoi", "--from", "1", "--to", "2", "--blocks", "1",
                       "--bases", str(path), "--json")
    assert code == 0
    assert json.loads(out)["final_towers"] == [[], [1], []]
