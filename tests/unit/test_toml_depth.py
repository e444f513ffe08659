"""Deeply nested TOML is refused with a message by every reader, never a RecursionError (issue 25).

tomllib recurses once per `[` or `{`; dotted keys (`a.a.a... = 1`) parse but give a
table so deep that repr() or a walk of it fails. `rhino.files.parse_toml` is the one
parser, and refuses both before any reader looks at the data.
"""

import pytest

from rhino.config.robot import parse_config
from rhino.errors import RhinoError
from rhino.files import TOML_MAX_DEPTH, parse_toml, toml_bracket_depth, value_depth
from rhino.tasks.hanoi_bases import parse_bases
from rhino.tasks.program import parse_program
from vision.calibration.errors import CalibrationError
from vision.calibration.file import load_calibration

DEEP = {
    "arrays": "x = " + "[" * 5000 + "]" * 5000 + "\n",
    "inline tables": "x = " + "{a = " * 5000 + "1" + "}" * 5000 + "\n",
    "dotted keys": ".".join(["a"] * 5000) + " = 1\n",
    "a table header": "[" + ".".join(["a"] * 5000) + "]\n",
}


@pytest.mark.parametrize("text", DEEP.values(), ids=DEEP.keys())
@pytest.mark.parametrize("parse", [
    lambda t: parse_config(t, "deep.toml"),
    lambda t: parse_bases(t, "deep.toml"),
    lambda t: parse_program(t, "deep.toml"),
], ids=["robot config", "tower bases", "program"])
def test_every_toml_reader_refuses_deep_nesting_saying_how_deep(text, parse):
    with pytest.raises(RhinoError, match=rf"deep.toml: nested \d+ levels deep, deeper than {TOML_MAX_DEPTH}; expected"):
        parse(text)


@pytest.mark.parametrize("text", DEEP.values(), ids=DEEP.keys())
def test_a_deep_calibration_file_is_refused_saying_what_is_expected(tmp_path, text):
    path = tmp_path / "calibration.toml"
    path.write_text(text)
    with pytest.raises(CalibrationError, match="calibration.toml: nested .* expected a rhino-lab calibration"):
        load_calibration(path)


def test_brackets_in_strings_and_comments_do_not_count():
    text = 'a = "[[[[\\"[[["\nb = \'[[[[\'\nc = """\n[[[[\n"""\n# [[[[[[\nd = [[1]]\n'
    assert toml_bracket_depth(text) == 2
    assert parse_toml(text, "s.toml", "anything", ValueError)["d"] == [[1]]


def test_the_shipped_files_nest_well_inside_the_limit():
    from rhino.config import default_config_text
    from rhino.tasks.hanoi_bases import bases_to_toml, default_bases

    config = parse_config(default_config_text(), "xr4.toml")
    for text in (default_config_text(), bases_to_toml(default_bases(config.scene))):
        assert value_depth(parse_toml(text, "x.toml", "x", ValueError)) <= 4
        assert toml_bracket_depth(text) <= 4


def test_nesting_at_the_limit_is_still_read():
    text = "x = " + "[" * TOML_MAX_DEPTH + "]" * TOML_MAX_DEPTH
    assert parse_toml(text, "x.toml", "x", ValueError)["x"]
