"""Benchmarks: pytest-benchmark, each beside the peer it must beat, in one run.

`make test` runs them once with --benchmark-disable so they keep working;
`make bench` runs them for real (and installs the peers of the bench extra).
"""

import pytest


def pytest_configure(config):
    config.addinivalue_line("markers", "peer: compares against another library in the same run")


@pytest.fixture
def report(request, capsys):
    """Print a figure line that shows even under -q (disabled capture)."""

    def emit(line: str) -> None:
        with capsys.disabled():
            print(f"\n[bench] {request.node.name}: {line}")

    return emit
