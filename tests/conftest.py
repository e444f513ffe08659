import pytest

from rhino.config import load_default_config
from rhino.model.arm import Arm


@pytest.fixture(scope="session")
def config():
    return load_default_config()


@pytest.fixture(scope="session")
def arm(config):
    return Arm(config)


@pytest.fixture(autouse=True)
def _user_data_in_tmp(tmp_path_factory, monkeypatch):
    """Commands record into the user data folder by default: keep it inside the test's tmp."""
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path_factory.mktemp("xdg-data")))
    # The app loads (and the Vision pane's "learn background" writes) the user config folder's
    # files: a test sees its own, never the user's.
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path_factory.mktemp("xdg-config")))


def pytest_collection_modifyitems(config, items):
    """`RHINO_TEST_SHUFFLE=<seed>`: the tests in a random order of that seed (the flake finder,
    tests/stress/repeat.py); unset, pytest's order with the quick tests moved to the end."""
    import os
    import random

    seed = os.environ.get("RHINO_TEST_SHUFFLE")
    if seed:
        random.Random(int(seed)).shuffle(items)
        return
    # Unshuffled, the tests that run the app or a subprocess come first and the quick unit tests
    # and worked examples last: on both cores (xdist) they fill the end, where a long app test
    # started late would leave one core idle.
    quick = ("tests/unit/", "app/", "rhino/", "vision/", "recordings/")
    items.sort(key=lambda item: item.nodeid.startswith(quick))


@pytest.fixture
def report(request, capsys):
    """A benchmark's figure line, printed so that it shows even under -q (capture disabled).

    The benchmarks (tests/benchmarks: pytest-benchmark, each beside the peer it must beat, in
    one run) use it; `make test` runs them once with --benchmark-disable so they keep working,
    `make bench` measures them and installs the peers of the bench extra.
    """

    def emit(line: str) -> None:
        with capsys.disabled():
            print(f"\n[bench] {request.node.name}: {line}")

    return emit
