"""`--calibration FILE`: a global option that reaches the app's settings (None: the default file)."""

from pathlib import Path

from app.cli import build_parser
from app.cli.app_cmd import settings_from_args
from app.cli.context import CliContext
from app.lab.settings import AppSettings


def settings(argv):
    return settings_from_args(CliContext(build_parser().parse_args(argv)))


def test_no_option_means_the_default_file_of_the_user_config_folder():
    assert settings([]).calibration_path is None is AppSettings().calibration_path


def test_the_option_before_or_after_the_command():
    assert settings(["--calibration", "lab.toml"]).calibration_path == Path("lab.toml")
    assert settings(["app", "--calibration", "~/cal.toml"]).calibration_path == Path("~/cal.toml").expanduser()
