"""Mark III hard home, as the UIUC host code does it (rhino_hardhome, rhino_home).

Open the gripper; then, in the order E, D, B, C, F, A, each joint goes to
its soft home first (where the host believes 0 is), then probes 20 counts
at a time in the + direction, reversing when the joint stalls at its end,
until its limit switch closes. The gripper is homed by closing it to a
stall, counting that as closed, and opening it.

Two things are added to the lab's code, which leaves them open: the search
is bounded by the joint's travel (the lab's would push on for ever), and
the switch is centred (its "Center the switch" step is empty), so that 0 is
the middle of the switch whichever side it was found from.

Worked example (virtual clock): the shoulder slipped 60 counts; hard home
finds its switch again and the counts and the true pose agree.

>>> import serial, rhino.sim
>>> from rhino.config import load_default_config
>>> from rhino.controller.mark3 import Mark3Controller
>>> port = serial.serial_for_url("rhinosim://?protocol=mark3&clock=fast", timeout=0.5)
>>> arm = Mark3Controller(port, load_default_config()); arm.connect()
>>> port.simulator.rhino.add_relative("E", 60); port.simulator.run_for(1.0)
>>> arm.hard_home(); arm.read_counts()["E"], port.simulator.ground_truth().true_counts["E"]
(0, 0)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from rhino.controller.base import Controller
from rhino.controller.errors import ControllerError, MotorStalled, Stopped
from rhino.controller.mark3_motion import Motion

HARD_HOME_ORDER = ("E", "D", "B", "C", "F", "A")
# The UIUC probe: 20 counts a step (rhino_home's delta).
PROBE_COUNTS = 20
# Closing this far must stall (rhino_home: "the range of travel is only 70 or 80 clicks").
GRIPPER_HOME_CLOSE_COUNTS = 200


class Mark3Homing(Controller):
    """Hard home for `Mark3Controller` (a mixin: it uses the controller's motion and switches)."""

    # What it uses of Mark3Controller, which defines them (declared for the type checker).
    counts: dict[str, int]
    stalled: set[str]
    moves_in_flight: bool
    if TYPE_CHECKING:

        def _run(self, deltas: Mapping[str, int], stall_ok: frozenset[str] | set[str] = ...) -> None: ...
        def _switch_open(self, motor: str) -> bool: ...
        def _least_top_up(self, m: str, pass_s: float) -> int: ...
        def _pass(self, m: str, mo: Motion, active: dict[str, Motion], least: int) -> str: ...
        def _halt(self, active: Mapping[str, Motion]) -> None: ...

    def hard_home(self) -> None:
        with self.action():
            g = self.config.gripper
            # "Don't drag things around with us."
            self._run({g.motor: g.open_counts - self.counts[g.motor]}, stall_ok={g.motor})
            for m in HARD_HOME_ORDER:
                if m == g.motor:
                    self._home_gripper()
                else:
                    self._home_joint(m)
                    self.counts[m] = 0
                self.stalled.discard(m)

    # ------------------------------------------------------------ joints
    def _home_joint(self, m: str) -> None:
        try:
            self._run({m: -self.counts[m]})  # soft home first, "to improve switch finding"
        except MotorStalled:
            self.stalled.discard(m)  # the probes start from wherever it stopped
        if self._switch_open(m):
            self._probe_for_switch(m)
        self._centre_on_switch(m)

    def _probe_for_switch(self, m: str) -> None:
        span = self._search_span(m)
        origin = self.counts[m]
        for direction in (1, -1):
            while abs(self.counts[m] + direction * PROBE_COUNTS - origin) <= span:
                try:
                    if self._probe(m, direction * PROBE_COUNTS):
                        return
                except MotorStalled:
                    self.stalled.discard(m)
                    break  # at the joint's end: the other way
        raise ControllerError(f"hard home: the limit switch of motor {m} was not found within {span} counts")

    def _probe(self, m: str, counts: int) -> bool:
        """One probe, watching the switch on the way; True once it reads closed (the motor halted)."""
        mo = Motion.of(counts, self.counts[m])
        active = {m: mo}
        least = self._least_top_up(m, 0.0)
        try:
            return self._probe_passes(m, mo, active, least)
        finally:
            self.moves_in_flight = False  # done, stalled, on the switch or halted

    def _probe_passes(self, m: str, mo: Motion, active: dict[str, Motion], least: int) -> bool:
        while True:
            if self.stop_requested.is_set():
                self._halt(active)
                self.stop_requested.clear()
                raise Stopped(f"stopped: hard home interrupted at motor {m}")
            outcome = self._pass(m, mo, active, least)
            if outcome == "stalled":
                raise MotorStalled((m,), f"hard home: motor {m} stalled while looking for its switch")
            if not self._switch_open(m):
                if outcome != "done":
                    self._halt(active)
                return True
            if outcome == "done":
                return False

    def _centre_on_switch(self, m: str) -> None:
        if self._switch_open(m):  # coasted past a narrow switch: come back onto it
            self._step_until(m, -1, want_open=False)
        # Inside the switch's closed band: find both edges, settle in the middle.
        self._step_until(m, -1, want_open=True)
        low = self.counts[m] + 1
        self._step_until(m, +1, want_open=False)
        self._step_until(m, +1, want_open=True)
        high = self.counts[m] - 1
        self._run({m: (low + high) // 2 - self.counts[m]})

    def _search_span(self, m: str) -> int:
        """How far to look for a switch: the joint's travel in counts, at most `home_search_counts`.

        The counts are not trusted before hard home, so the joint limits cannot be
        applied to the search itself; bounding it by the travel keeps it sane.
        """
        cap = self.config.controller.home_search_counts
        motor = self.config.motors[m]
        limits = self.config.limits_deg
        joint = max(motor.follows) - 1
        travel_deg = 360.0 if limits is None else limits[joint][1] - limits[joint][0]
        return min(cap, int(travel_deg * abs(motor.counts_per_deg)))

    def _step_until(self, m: str, step: int, want_open: bool) -> None:
        for _ in range(100):
            self._run({m: step})
            if self._switch_open(m) == want_open:
                return
        state = "open" if want_open else "closed"
        raise ControllerError(f"hard home: the limit switch of motor {m} does not read {state} as expected")

    # ------------------------------------------------------------ gripper
    def _home_gripper(self) -> None:
        """Close to a stall: that is closed; then open (the UIUC gripper home)."""
        g = self.config.gripper
        m = g.motor
        closing = 1 if g.closed_counts > g.open_counts else -1
        try:
            self._run({m: closing * GRIPPER_HOME_CLOSE_COUNTS})
        except MotorStalled:
            self.stalled.discard(m)
        else:
            raise ControllerError(
                f"hard home: the gripper (motor {m}) closed {GRIPPER_HOME_CLOSE_COUNTS} counts without "
                "stopping: is it connected, and does it close in the direction of gripper.closed_counts?"
            )
        self.counts[m] = g.closed_counts
        self._run({m: g.open_counts - g.closed_counts})
