"""Issue 25: the e-stop is never late. From the e-stop key at the input layer to the
controller's halt command on the serial line, during the heaviest program load the app
allows (4 MiB), worst case over the presses.

Goal: worst case under 100 ms. Peer, in the same run: the same presses in an idle app.

The key is given as the terminal's driver gives it: a thread of its own (the driver's
input thread) is woken for each press and hands the parsed key to `process_message`; the
clock starts before the wake-up, so the wait for the interpreter (the load's thread, the
UI loop and the robot's threads all want it) is counted. The halt is the first `Q` (the
default Mark III simulator) on the line after it.
"""

from __future__ import annotations

import asyncio
import threading
import time
from pathlib import Path

import pytest
from textual import events

from app import keymap
from app.lab.settings import AppSettings
from app.main import make_app
from tests.heavy_program import write_heaviest_program
from tests.pilot_waits import HANG_S

HALTS = (b"Q\r", b"MA\r")
PRESS_GAP_S = 0.02  # between presses: the load goes on meanwhile
GOAL_S = 0.100


class InputThread:
    """Stands for the driver's input thread: each `press()` wakes it; it passes the key on."""

    def __init__(self, app) -> None:
        self.app, self.wake, self.stop = app, threading.Event(), False
        self.thread = threading.Thread(target=self._run, name="input", daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while self.wake.wait(HANG_S) and not self.stop:
            self.wake.clear()
            self.app._driver.process_message(events.Key(keymap.ESTOP_KEY, None))

    def press(self) -> None:
        self.wake.set()

    def close(self) -> None:
        self.stop = True
        self.wake.set()


async def _estop_latencies_s(program: Path | None, presses: int) -> list[float]:
    """Key to halt for each press, while `program` loads (None: in an idle app)."""
    app = make_app(_config(), AppSettings(record=False, sim_clock="fast", poll_s=0.1))
    latencies: list[float] = []
    async with app.run_test(size=(120, 40)) as pilot:
        while app.robot.latest is None:
            await asyncio.sleep(0.01)
        await pilot.pause()
        halted, line = threading.Event(), app.robot.controller.line
        recorded = line.on_exchange

        def told(command: bytes, reply: bytes) -> None:
            if command in HALTS:
                halted.set()
            if recorded is not None:
                recorded(command, reply)

        line.on_exchange = told
        keys = InputThread(app)

        def presser() -> None:
            for _ in range(presses):
                if program is not None and app.programs.loading is None:
                    return  # the load is over: what follows is not during it
                halted.clear()
                t0 = time.perf_counter()
                keys.press()
                if not halted.wait(HANG_S):
                    raise AssertionError("no halt on the line")
                latencies.append(time.perf_counter() - t0)
                app.robot.service.clear_estop()
                time.sleep(PRESS_GAP_S)

        if program is not None:
            app.main_screen.load_program_file(str(program))
        thread = threading.Thread(target=presser, name="presser", daemon=True)
        thread.start()
        while thread.is_alive():  # the UI loop runs meanwhile (the load's hand-over too)
            await asyncio.sleep(0.01)
        keys.close()
        while app.programs.loading is not None:
            await asyncio.sleep(0.01)
    return latencies


def _figures(latencies: list[float]) -> str:
    ordered = sorted(latencies)
    return (f"worst {ordered[-1] * 1e3:.1f} ms, median {ordered[len(ordered) // 2] * 1e3:.1f} ms "
            f"over {len(ordered)} presses")


def test_estop_key_to_halt_during_the_heaviest_load(benchmark, report, tmp_path):
    path = tmp_path / "heaviest.toml"
    # Disabled (make test): a lighter file of the same form, three presses: it keeps working.
    steps = write_heaviest_program(path, max_bytes=400_000 if benchmark.disabled else 2**62)
    presses = 3 if benchmark.disabled else 200

    during = benchmark.pedantic(lambda: asyncio.run(_estop_latencies_s(path, presses)), rounds=1, iterations=1)
    assert during, "no press landed during the load"
    if benchmark.disabled:
        return
    idle = asyncio.run(_estop_latencies_s(None, len(during)))
    report(f"e-stop key to halt on the line during a {path.stat().st_size / 2**20:.1f} MiB program load "
           f"({steps} steps): {_figures(during)} (goal: worst under {GOAL_S * 1e3:.0f} ms) | "
           f"idle app: {_figures(idle)}")
    assert max(during) < GOAL_S


@pytest.fixture(autouse=True)
def _record_into_tmp(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))


def _config():
    from rhino.config import load_default_config

    return load_default_config()
