"""The flake finder's reading of runs (tests/stress/repeat.py) and the order shuffle."""

from tests.stress.repeat import changed, verdicts

JUNIT = """<?xml version="1.0" encoding="utf-8"?><testsuites><testsuite name="pytest">
<testcase classname="tests.a" name="test_ok" />
<testcase classname="tests.a" name="test_bad"><failure message="boom" /></testcase>
<testcase classname="tests.b" name="test_skip"><skipped message="no" /></testcase>
<testcase classname="tests.b" name="test_err"><error message="fixture" /></testcase>
</testsuite></testsuites>"""


def test_verdicts_reads_each_outcome(tmp_path):
    path = tmp_path / "run.xml"
    path.write_text(JUNIT)
    assert verdicts(path) == {"tests.a::test_ok": "passed", "tests.a::test_bad": "failed",
                              "tests.b::test_skip": "skipped", "tests.b::test_err": "error"}


def test_a_changed_verdict_or_a_missing_test_is_named_and_a_steady_one_is_not():
    runs = [{"a": "passed", "b": "failed", "c": "passed"}, {"a": "passed", "b": "failed"},
            {"a": "failed", "b": "failed", "c": "passed"}]
    assert changed(runs) == {"a": ["passed", "passed", "failed"], "c": ["passed", "missing", "passed"]}


class Item:
    def __init__(self, nodeid: str) -> None:
        self.nodeid = nodeid


def test_the_shuffle_seed_orders_the_tests_the_same_way_each_time_and_differently_by_seed(monkeypatch):
    from tests.conftest import pytest_collection_modifyitems

    def order(seed: str | None) -> list[str]:
        if seed is None:
            monkeypatch.delenv("RHINO_TEST_SHUFFLE", raising=False)
        else:
            monkeypatch.setenv("RHINO_TEST_SHUFFLE", seed)
        items = [Item(f"tests/unit/test_{i}.py::t") if i % 2 else Item(f"tests/functional/test_{i}.py::t")
                 for i in range(20)]
        pytest_collection_modifyitems(None, items)
        return [item.nodeid for item in items]

    unshuffled = order(None)  # the app's tests first, each part in pytest's order; the unit tests last
    assert unshuffled == [f"tests/functional/test_{i}.py::t" for i in range(0, 20, 2)] + [
        f"tests/unit/test_{i}.py::t" for i in range(1, 20, 2)]
    assert order("7") == order("7")
    assert order("7") != order("8")
    assert sorted(order("7")) == sorted(unshuffled)
