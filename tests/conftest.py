import pytest

from rhino.arm import Arm
from rhino.config import load_default_config


@pytest.fixture(scope="session")
def config():
    return load_default_config()


@pytest.fixture(scope="session")
def arm(config):
    return Arm(config)
