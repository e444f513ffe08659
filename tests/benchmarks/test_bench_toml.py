"""The one TOML parser's price: `rhino.files.parse_toml` against `tomllib.loads` alone (issue 25).

parse_toml scans the text for nesting before tomllib sees it and walks the
parsed tables after; the goal (asserted with `make bench`) is that the two
cost at most half of tomllib's own parse, measured beside it in the same run,
on a program of 5000 steps (about 400 kB, more than any lab program).
"""

import timeit
import tomllib

import pytest

from rhino.files import parse_toml
from rhino.tasks.program import Program, Step, program_to_toml

STEPS = 5000
MAX_OVERHEAD = 0.5  # of tomllib's parse time
TEXT = program_to_toml(Program("big", tuple(
    Step.move({"B": i, "C": -i, "D": 2 * i, "E": 3, "F": 4}) for i in range(STEPS))))


def _best_s(fn, number: int = 3) -> float:
    return min(timeit.repeat(fn, number=number, repeat=5)) / number


@pytest.mark.peer
def test_parse_toml_costs_little_more_than_tomllib(benchmark, report):
    data = benchmark(parse_toml, TEXT, "big.toml", "a program", ValueError)
    assert len(data["step"]) == STEPS
    if benchmark.disabled:
        return
    ours = _best_s(lambda: parse_toml(TEXT, "big.toml", "a program", ValueError))
    peer = _best_s(lambda: tomllib.loads(TEXT))
    line = (f"parse_toml {ours * 1e3:.1f} ms vs tomllib.loads {peer * 1e3:.1f} ms on {len(TEXT) // 1000} kB: "
            f"+{(ours / peer - 1) * 100:.0f}% (goal at most +{MAX_OVERHEAD * 100:.0f}%)")
    report(line)
    assert ours <= peer * (1 + MAX_OVERHEAD), line
