"""Issue 25: the command line prints what a file, a recording or an argument says, and never
lets the terminal obey it: an ESC or BEL in a file name, a topic, an attachment's name or a
value typed is printed as its picture (␛, ␇), on a real subprocess.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_contract import contract_problems, run_case

# An OSC that sets the terminal's title, then a screen wipe: what a hostile name would do.
TITLE = "\x1b]2;PWNED\x07"
WIPE = "\x1b[2J"
CONTROLS = ("\x1b", "\x07", "\x9b")


def _hostile_recording(path: Path) -> None:
    """A finished recording whose topic, schema-free channel, attachment and metadata names
    carry terminal controls."""
    from mcap.writer import Writer

    from recordings.codec import encode
    from recordings.schemas import schema_bytes
    from rhino.topics.messages import LogLine

    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("foxglove.Log", "jsonschema", schema_bytes("foxglove.Log"))
        cid = w.register_channel(f"/log{TITLE}", "json", sid)
        for i in range(3):
            w.add_message(cid, i * 1000, encode("foxglove.Log", LogLine(f"line {TITLE}{WIPE}", "info", "test"),
                                                i * 1000), i * 1000)
        w.add_attachment(0, 0, f"notes{WIPE}.txt", f"text/plain{TITLE}", b"hello")
        w.add_metadata(f"session{TITLE}", {f"station{WIPE}": f"bench{TITLE}"})
        w.finish()


@pytest.fixture
def folder(tmp_path) -> Path:
    d = tmp_path / "files"
    d.mkdir()
    _hostile_recording(d / "hostile.mcap")
    (tmp_path / "recordings").mkdir()
    return d


def _run(argv: list[str], folder: Path):
    out = run_case(argv, folder, folder.parent / "recordings")
    assert not contract_problems(out, {}, {}), (out.returncode, out.stderr[-400:])
    return out


def _obeyed(text: str) -> list[str]:
    return [repr(c) for c in CONTROLS if c in text]


def test_info_prints_a_recordings_hostile_names_as_pictures(folder):
    out = _run(["info", "{d}/hostile.mcap"], folder)
    assert out.returncode == 0
    assert not _obeyed(out.stdout + out.stderr)
    assert "/log␛]2;PWNED␇" in out.stdout
    assert "notes␛[2J.txt" in out.stdout and "text/plain␛]2;PWNED␇" in out.stdout


def test_a_missing_file_whose_name_has_controls_is_refused_with_them_shown(folder):
    out = _run(["info", f"{{d}}/gone{TITLE}.mcap"], folder)
    assert out.returncode == 2
    assert not _obeyed(out.stderr) and "gone␛]2;PWNED␇.mcap" in out.stderr


def test_a_robot_file_whose_name_has_controls_is_refused_with_them_shown(folder):
    out = _run(["--robot", f"{{d}}/{WIPE}robot.toml", "fk", "0", "90", "-90", "0", "0"], folder)
    assert out.returncode == 2
    assert not _obeyed(out.stderr) and "␛[2Jrobot.toml" in out.stderr


def test_a_usage_error_quoting_a_typed_value_shows_its_controls(folder):
    out = _run(["fk", f"1{WIPE}", "90", "-90", "0", "0"], folder)
    assert out.returncode == 2
    assert not _obeyed(out.stderr) and "␛[2J" in out.stderr
