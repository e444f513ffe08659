"""The app's responsiveness: keypress to readout, start to first screen, idle CPU.

Goals (issue 27): keypress to updated readout <= 50 ms at the 90th percentile (the median
reported beside it); start to first screen <= 0.8 s; CPU while idle on the simulator <= 10%
of a core. Each beside its peer in the same run: an empty Textual app (start, idle CPU)
and the motion itself (keypress).
"""

import asyncio
import resource
import subprocess
import sys
import textwrap
import time

import pytest
from textual import events
from textual.app import App
from textual.widgets import Static

from app.lab.settings import AppSettings
from app.main import make_app

START_GOAL_S = 0.8
KEYPRESS_P90_GOAL_S = 0.050


def _cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


class EmptyApp(App[None]):
    def compose(self):
        yield Static("hello")


async def _idle_cpu_fraction(app, seconds: float) -> float:
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.pause(1.0)  # start-up work done
        cpu0, t0 = _cpu_s(), time.monotonic()
        await asyncio.sleep(seconds)
        return (_cpu_s() - cpu0) / (time.monotonic() - t0)


async def _keypress_latencies_s(app, presses: int) -> tuple[list[float], list[float]]:
    """Per jog: key to the readout showing it (target, state), and key to the final count."""
    shown, arrived = [], []
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.pause(0.5)
        table = app.query_one("#motor-table")
        for i in range(presses):
            target = str(10 * (i + 1))
            t0 = time.perf_counter()
            # As a terminal driver delivers a key: posted, not awaited (Pilot.press
            # would also wait for the app to go idle, which a moving arm never is).
            app.post_message(events.Key("a", "a"))
            while table.get_cell("F", "target") != target:
                await asyncio.sleep(0.001)
            shown.append(time.perf_counter() - t0)
            while table.get_cell("F", "counts") != target:
                await asyncio.sleep(0.001)
            arrived.append(time.perf_counter() - t0)
    return shown, arrived


START_SCRIPT = textwrap.dedent(
    """
    import time
    t0 = time.perf_counter()
    import asyncio
    from app.main import make_app
    from app.lab.settings import AppSettings
    from rhino.config import load_default_config

    async def main():
        app = make_app(load_default_config(), AppSettings(record=False))
        async with app.run_test(size=(120, 40)) as pilot:
            table = app.query_one("#motor-table")
            while table.get_cell("A", "counts") == "-":
                await asyncio.sleep(0.005)
            print(time.perf_counter() - t0)
    asyncio.run(main())
    """
)

EMPTY_START_SCRIPT = textwrap.dedent(
    """
    import time
    t0 = time.perf_counter()
    import asyncio
    from textual.app import App
    from textual.widgets import Static

    class Empty(App):
        def compose(self):
            yield Static("hello")

    async def main():
        async with Empty().run_test(size=(120, 40)) as pilot:
            await pilot.pause()
            print(time.perf_counter() - t0)
    asyncio.run(main())
    """
)


def _start_s(script: str) -> float:
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=120)
    return float(out.stdout.strip().splitlines()[-1])


def test_start_to_first_screen(benchmark, report):
    ours = benchmark.pedantic(_start_s, args=(START_SCRIPT,), rounds=1 if benchmark.disabled else 3, iterations=1)
    assert ours > 0
    if benchmark.disabled:
        return
    empty = min(_start_s(EMPTY_START_SCRIPT) for _ in range(3))
    best = benchmark.stats.stats.min
    report(f"start to first screen {best:.2f} s (goal {START_GOAL_S} s) | empty Textual app {empty:.2f} s")
    assert best <= START_GOAL_S


def test_keypress_to_readout(benchmark, report):
    def run() -> list[float]:
        app = make_app(_config(), AppSettings(record=False, poll_s=0.1))
        return asyncio.run(_keypress_latencies_s(app, 5 if benchmark.disabled else 30))

    shown, arrived = benchmark.pedantic(run, rounds=1, iterations=1)
    assert len(shown) >= 5
    if benchmark.disabled:
        return
    shown.sort()
    arrived.sort()
    median, p90 = shown[len(shown) // 2], shown[int(len(shown) * 0.9)]
    # The peer of the motion itself: 10 counts at the waist's speed, plus the line time.
    motion_s = 10 / _config().motors["F"].speed_counts_per_s
    report(f"keypress to readout: median {median * 1e3:.1f} ms, p90 {p90 * 1e3:.1f} ms over {len(shown)} jogs "
           f"(goal: p90 {KEYPRESS_P90_GOAL_S * 1e3:.0f} ms) | "
           f"to the final count: median {arrived[len(arrived) // 2] * 1e3:.0f} ms "
           f"(the 10-count motion alone takes {motion_s * 1e3:.0f} ms on the real-time simulator)")
    assert p90 <= KEYPRESS_P90_GOAL_S


def test_idle_cpu(benchmark, report):
    seconds = 0.5 if benchmark.disabled else 5.0

    def run() -> float:
        app = make_app(_config(), AppSettings(record=True, poll_s=0.1))
        return asyncio.run(_idle_cpu_fraction(app, seconds))

    ours = benchmark.pedantic(run, rounds=1, iterations=1)
    assert 0 <= ours < 2
    if benchmark.disabled:
        return
    empty = asyncio.run(_idle_cpu_fraction(EmptyApp(), seconds))
    report(f"idle CPU on the real-time simulator, recording: {ours:.1%} of a core (goal 10%) | "
           f"empty Textual app {empty:.1%}")
    assert ours <= 0.10


@pytest.fixture(autouse=True)
def _record_into_tmp(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))


def _config():
    from rhino.config import load_default_config

    return load_default_config()
