"""The flake finder: run tests N times, each in a new random order, and name every test
whose verdict changed between runs.

    python tests/stress/repeat.py [--runs N] [--seed S] [PYTEST ARGS ...]

`make test-repeat` runs it on the functional tests (`RUNS=5` by default). The order of each
run is shuffled by `RHINO_TEST_SHUFFLE=<seed>` (tests/conftest.py); the seeds are printed,
so a run that failed can be repeated in the same order. Exit 0 when every test kept its
verdict in every run and none failed, 1 otherwise.
"""

from __future__ import annotations

import argparse
import os
import random
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path


def verdicts(junit_xml: Path) -> dict[str, str]:
    """Each test's outcome in one run's JUnit XML: passed, failed, error or skipped."""
    out: dict[str, str] = {}
    for case in ET.parse(junit_xml).getroot().iter("testcase"):
        name = f"{case.get('classname', '')}::{case.get('name', '')}"
        outcome = "passed"
        for child in case:
            if child.tag in ("failure", "error", "skipped"):
                outcome = {"failure": "failed"}.get(child.tag, child.tag)
        out[name] = outcome
    return out


def changed(runs: list[dict[str, str]]) -> dict[str, list[str]]:
    """The tests whose verdict differs between runs (absent from a run: "missing").

    >>> changed([{"a": "passed", "b": "passed"}, {"a": "failed", "b": "passed"}])
    {'a': ['passed', 'failed']}
    """
    names = sorted(set().union(*runs))
    table = {n: [r.get(n, "missing") for r in runs] for n in names}
    return {n: v for n, v in table.items() if len(set(v)) > 1}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="how many runs (default 5)")
    parser.add_argument("--seed", type=int, default=None, help="the first run's order (default: random)")
    args, pytest_args = parser.parse_known_args(argv)
    if args.runs < 2:
        parser.error(f"--runs must be at least 2 to compare verdicts; got {args.runs}")
    first_seed = args.seed if args.seed is not None else random.randrange(1, 10**6)
    runs: list[dict[str, str]] = []
    with tempfile.TemporaryDirectory() as folder:
        for index in range(args.runs):
            seed = first_seed + index
            junit = Path(folder) / f"run{index}.xml"
            env = dict(os.environ, RHINO_TEST_SHUFFLE=str(seed))
            command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                       f"--junitxml={junit}", *pytest_args]
            code = subprocess.run(command, env=env, check=False).returncode
            if not junit.exists():
                print(f"run {index + 1}: pytest wrote no results (exit {code})", file=sys.stderr)
                return 1
            runs.append(verdicts(junit))
            failed = sorted(n for n, v in runs[-1].items() if v in ("failed", "error"))
            print(f"run {index + 1} of {args.runs} (RHINO_TEST_SHUFFLE={seed}): "
                  f"{len(runs[-1])} tests, {len(failed)} failed", flush=True)
    flaky = changed(runs)
    always_failed = sorted(n for n in runs[0] if all(r.get(n) in ("failed", "error") for r in runs))
    for name, seen in flaky.items():
        print(f"CHANGED  {name}: {', '.join(seen)}")
    for name in always_failed:
        print(f"FAILED   {name}: in every run")
    if not flaky and not always_failed:
        print(f"every test kept its verdict in {args.runs} runs")
    return 1 if flaky or always_failed else 0


if __name__ == "__main__":
    sys.exit(main())
