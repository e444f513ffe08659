"""`--camera SOURCE`: a global option that reaches the app's settings."""

from app.cli import build_parser
from app.cli.app_cmd import settings_from_args
from app.cli.context import CliContext
from app.lab.settings import AppSettings


def settings(argv):
    return settings_from_args(CliContext(build_parser().parse_args(argv)))


def test_the_synthetic_camera_of_the_simulator_is_the_default():
    assert settings([]).camera == "synthetic" == AppSettings().camera


def test_camera_takes_a_device_a_path_or_off_before_the_command():
    assert settings(["--camera", "0"]).camera == "0"
    assert settings(["--camera", "/dev/video2", "app"]).camera == "/dev/video2"
    assert settings(["--camera", "shots/", "--no-record"]).camera == "shots/"
    assert settings(["--camera", "off"]).camera == "off"
