"""A command line that does not parse: argparse's message, in JSON when --json is on the line."""

import json

import pytest

from app.cli import main


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["fk", "--json", "0", "0", "0"], "required: T4, T5"),
        (["ik", "--json", "0", "0"], "required: Z, PITCH, ROLL"),
        (["--json", "nosuchcommand"], "invalid choice: 'nosuchcommand'"),
        (["status", "--json", "--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_usage_errors_with_json_are_one_json_object(capsys, argv, says):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    data = json.loads(out)
    assert says in data["error"]
    assert data["usage"].startswith("usage: rhino-lab")
    assert err == ""


def test_usage_error_without_json_is_the_message_and_where_the_usage_is(capsys):
    assert main(["fk", "0", "0", "0"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == ["rhino-lab fk: the following arguments are required: T4, T5",
                                "(`rhino-lab fk --help` shows the usage)"]


def test_json_after_a_double_dash_is_a_value_not_the_option(capsys):
    assert main(["fk", "0", "0", "0", "0", "--", "--json"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "'--json' is not a number" in err
