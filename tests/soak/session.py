"""The soak's state: the app under test, its seeded choices, and what the checks remember.

`SoakRun` is handed to every action and every check. It holds the one source of randomness
(`rng`, a `random.Random(seed)`), what the app claimed since the last check (`claims`: each a
function of the ground truth that says what in the world contradicts a "done"), the block the
gripper must still hold (`expected_held`), and the marks up to which the Log and the
simulator's collisions have been read.
"""

from __future__ import annotations

import asyncio
import random
from collections.abc import Callable
from dataclasses import dataclass, field

from rhino.sim.truth import GroundTruth
from tests.functional.test_jog_burst import arm_still
from tests.pilot_waits import HANG_S, settled

Claim = Callable[[GroundTruth], str | None]
HISTORY_SHOWN = 10  # the actions a failure lists before it


@dataclass
class SoakRun:
    """One soak: the app, its pilot, the seeded generator and the checks' memory."""

    app: object
    pilot: object
    seed: int
    rng: random.Random
    history: list[str] = field(default_factory=list)
    claims: list[tuple[str, Claim]] = field(default_factory=list)
    expected_held: str | None = None  # the simulator's block id the gripper must hold now
    releases: int = 0  # the actions that let go of what the gripper holds, as the service ran them
    releases_at_grip: int = 0  # `releases` when `expected_held` was gripped
    log_mark: int = 0  # the Log's lines read by the slip check
    collisions_seen: int = 0
    requests: list = field(default_factory=list)  # PickPlaceRequest, as the bus carried them
    outcomes: list = field(default_factory=list)  # PickPlaceOutcome
    counters: dict[str, int] = field(default_factory=dict)  # actions done, by name (and skips)
    home_encoder: dict[str, int] = field(default_factory=dict)  # the encoder counts at the host's 0
    known_seen: dict[str, tuple[int, str]] = field(default_factory=dict)  # checks.KNOWN_BROKEN seen
    frame_world: tuple | None = None  # the blocks and the gripper as the Vision pane's frame shows them

    @property
    def simulator(self):
        return self.app.robot.controller.simulator

    def truth(self) -> GroundTruth:
        return self.simulator.ground_truth()

    @property
    def frame_is_fresh(self) -> bool:
        """The Vision pane's frame is of the world as it stands: its blocks and its gripper
        (a frame from before the arm moved shows the gripper where it was)."""
        return self.frame_world is not None and self.frame_world == framed(self.truth())

    def host_counts(self, truth: GroundTruth) -> dict[str, int]:
        """The encoder counts from the host's zero (the last hard home's): what the app should show."""
        return {m: n - self.home_encoder.get(m, 0) for m, n in truth.encoder_counts.items()}

    def claim(self, what: str, check: Claim) -> None:
        """The app said `what` was done: `check(truth)` is checked after the action."""
        self.claims.append((what, check))

    def gripped(self, block_id: str | None) -> None:
        """The gripper took `block_id`: it must hold it until an action that opens it runs."""
        self.expected_held, self.releases_at_grip = block_id, self.releases

    def count(self, name: str) -> None:
        self.counters[name] = self.counters.get(name, 0) + 1

    def where(self, index: int) -> str:
        """Seed, action index and the last actions: what a failure message starts with."""
        recent = self.history[-HISTORY_SHOWN:]
        first = len(self.history) - len(recent)
        listing = "\n".join(f"  #{first + i}: {text}" for i, text in enumerate(recent))
        return (f"soak SEED={self.seed} failed at action #{index} (reproduce: SEED={self.seed} make soak "
                f"ACTIONS={index + 1})\nthe last actions:\n{listing}")

    def new_log_lines(self) -> list[str]:
        """The Log's lines since the slip check last read it."""
        lines = self.app.activity.lines
        return lines[self.log_mark:]

    async def wait(self, predicate: Callable[[], bool], what: str) -> None:
        """Let the app run until `predicate()` holds (a hang fails after HANG_S).

        Lighter than `wait_until`: the key's path settled before and after, not the whole
        screen (a round of every widget costs 13 ms, and a soak waits some 50 times an action);
        a click still lays the screen out first (Pilot's click waits for the whole screen)."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + HANG_S
        await settled()
        while not predicate():
            if loop.time() > deadline:
                raise AssertionError(f"timed out after {HANG_S:.0f} s waiting for {what}")
            await asyncio.sleep(0.005)  # the app's messages and the robot's threads run meanwhile
        await settled()

    async def wait_still(self, what: str = "the arm to be still") -> None:
        await self.wait(lambda: still(self.app), what)

    async def show_pane(self, pane_id: str) -> None:
        """The pane in front (as its F-key does), its keys live."""
        screen = self.app.main_screen
        in_front = screen.query_one("#panes").active == pane_id and self.app.screen is screen
        screen.action_show_pane(pane_id)  # its focus again too (a field of it may have the keys)
        if in_front:
            await settled()
        else:
            await self.pilot.pause()  # a new pane's layout, whole


# The service's actions that open the gripper (a place's release is its "open gripper" too).
RELEASING_ACTIONS = ("open gripper", "soft home", "hard home", "e-stop")


def framed(truth: GroundTruth) -> tuple:
    """What a frame shows of the world: the blocks, and the gripper (where it is, how open)."""
    return truth.blocks, truth.tool_position_world_cm, truth.roll_deg, truth.gripper_opening_cm


def still(app) -> bool:
    """Nothing runs on the arm or waits to: no jog, no queued action, no program, Hanoi run or
    pick, and the UI's snapshot is the service's newest (tests/functional/test_jog_burst.py)."""
    robot = app.robot
    player = app.programs.player
    return (arm_still(app) and robot.service._queue.empty() and robot.service._busy is None
            and not robot.hanoi_running and not robot.pick_place_running
            and (player is None or player.state.state not in ("running", "paused")))
