"""The soak's loop: a seeded random sequence of lab actions on the real app, every invariant
checked after each.

`await soak(app, pilot, actions, seed)` runs it inside `app.run_test()` (the app made by
`make_app` on the simulator's virtual clock, `soak_settings()`). It prints its seed first;
`SEED=N` (`seed_from_env`) makes the same run again. A failure (an invariant broken, an
action that raised or hung) raises `SoakFailure` with the seed, the action's index and the
last actions. The report gives the rate in actions per second of wall time.
"""

from __future__ import annotations

import os
import random
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from rhino.tasks.service import ActionEvent
from rhino.topics.bus import PICK_PLACE_OUTCOME, PICK_PLACE_REQUEST
from tests.soak.actions import choose
from tests.soak.checks import KNOWN_BROKEN, broken_invariants
from tests.soak.session import RELEASING_ACTIONS, SoakRun, still

APP_SIZE = (100, 32)  # the Hanoi pane's buttons and the Vision pane's views fit; fewer cells to draw than 150x45


class SoakFailure(AssertionError):
    """An invariant broken or an action that failed; the message says how to reproduce it."""


@dataclass(frozen=True)
class SoakReport:
    seed: int
    actions: int
    wall_s: float
    counters: dict[str, int]
    known_seen: dict[str, tuple[int, str]]  # a known broken invariant: how often, and where first

    @property
    def actions_per_s(self) -> float:
        return self.actions / self.wall_s if self.wall_s > 0 else float("inf")

    def text(self) -> str:
        done = ", ".join(f"{name} {n}" for name, n in sorted(self.counters.items()))
        return (f"soak SEED={self.seed}: {self.actions} actions in {self.wall_s:.1f} s, "
                f"{self.actions_per_s:.2f} actions/s ({done})")


def seed_from_env() -> int:
    """`SEED` from the environment, or a fresh random one (the only randomness not seeded)."""
    text = os.environ.get("SEED", "").strip()
    return int(text) if text else random.SystemRandom().randrange(1, 2**31)


def soak_settings(calibration_path: Path) -> dict:
    """The app's settings for a soak: the virtual clock, no camera thread (the driver shows a
    frame of the world through the Vision pane, as the camera would), a calibration fitted to
    the simulator's camera, nothing recorded."""
    return {"sim_clock": "fast", "poll_s": 0.1, "record": False, "camera": "off",
            "calibration_path": calibration_path}


def write_calibration(config, path: Path) -> Path:
    """The lab model fitted to the simulator's true camera, saved at `path`."""
    from tests.functional.test_vision_pick_place import truth_calibration
    from vision.calibration.file import save_calibration
    from vision.sim_view import table_camera

    save_calibration(truth_calibration(config, table_camera(config.scene)), path)
    return path


async def soak(app, pilot, actions: int, seed: int, say: Callable[[str], None] = print) -> SoakReport:
    """`actions` seeded random actions on `app`, each followed by every invariant."""
    say(f"soak: SEED={seed} ACTIONS={actions} (SEED={seed} reproduces this run)")
    run = SoakRun(app, pilot, seed, random.Random(seed))
    app.session.bus.subscribe(PICK_PLACE_REQUEST, lambda e: run.requests.append(e.message))
    app.session.bus.subscribe(PICK_PLACE_OUTCOME, lambda e: run.outcomes.append(e.message))
    app.robot.add_listener(lambda event: _count_release(run, event))
    await run.wait(lambda: app.robot.latest is not None and still(app), "the first snapshot")
    await settle(run)
    start_s = time.monotonic()
    for index in range(actions):
        action = choose(run)
        try:
            text = await action(run)
            await settle(run)
        except Exception as exc:
            raise SoakFailure(f"{run.where(index)}\n  #{index}: {action.__name__} raised {exc!r}") from exc
        run.history.append(text)
        run.count(action.__name__)
        problems = [(name, problem) for name, problem in broken_invariants(run) if not _known(run, index, name, problem)]
        if problems:
            raise SoakFailure(f"{run.where(index)}\n" + "\n".join(f"  {name}: {p}" for name, p in problems))
    report = SoakReport(seed, actions, time.monotonic() - start_s, dict(run.counters), dict(run.known_seen))
    say(report.text())
    for name, (count, first) in sorted(run.known_seen.items()):
        say(f"known broken {name} ({KNOWN_BROKEN[name]}): {count} times, first {first}")
    return report


def _count_release(run: SoakRun, event: object) -> None:
    """On the service's thread: an action that opens the gripper ran (`held_block_kept`)."""
    if isinstance(event, ActionEvent) and event.phase == "started" and event.name in RELEASING_ACTIONS:
        run.releases += 1


def _known(run: SoakRun, index: int, name: str, problem: str) -> bool:
    """A known broken invariant (checks.KNOWN_BROKEN) is noted, not failed (SOAK_STRICT=1: failed)."""
    if name not in KNOWN_BROKEN or os.environ.get("SOAK_STRICT") == "1":
        return False
    count, first = run.known_seen.get(name, (0, f"at action #{index} of SEED={run.seed}: {problem}"))
    run.known_seen[name] = (count + 1, first)
    return True


async def settle(run: SoakRun) -> None:
    """The arm still, and the app showing the world as it is now: its newest snapshot has the
    simulator's blocks and held block, and the panes have drawn it."""
    app = run.app
    screen = app.main_screen

    def shown() -> bool:
        latest, truth = app.robot.latest, run.truth()
        return (still(app) and latest.truth is not None and latest.truth.blocks == truth.blocks
                and latest.truth.held_block == truth.held_block
                and screen._shown is latest and screen._refresh_timer is None)

    await run.wait(shown, "the app to show the world as it stands")
