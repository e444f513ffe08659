"""Pick and place (lab 6.3.3, 6.4.3): a click's world point becomes a run of the arm.

The vision side publishes a `PickPlaceRequest` (a world point on the
block-top plane) on `/vision/pick_place` (step 1); a `PickPlace` subscribes
to that topic (step 2), checks the request and runs it on the run engine
(`rhino.tasks.run`: pause, stop, progress), and publishes each outcome on
`/rhino/pick_place`, so a recording shows every request and what became of it.

- Pick (left click on a block, step 3): open the gripper, move above the
  block's peg, descend, grip (the middle of the peg), lift, and return to an
  intermediate position with the block: the home pose, gripper still closed.
- Place (right click on a free spot, step 4): move above the spot, descend,
  set the block down on the table (released a little above its grip
  height, as Hanoi does), lift, soft home.

Heights are Hanoi's (`rhino.tasks.hanoi_bases`): the same grip, release and
clearance rules, over the tallest stack the scene can hold. IK is front
elbow-up with the gripper pointing down (pitch 0 in this project). Every
target is solved before anything moves, so an unreachable point is refused
with nothing sent. The checks are pure functions, each returning the reason
or None: `check_request`, `check_pick`, `check_place` in
`rhino.tasks.pick_checks`, and `check_reach` (IK) here.

>>> from rhino.config import load_default_config
>>> cfg = load_default_config()
>>> check_reach(cfg, PickPlaceRequest("place", 90.0, 0.0, 0.0, 0.0))
'place refused: the arm cannot reach (90.00, 0.00) cm above the spot (z = 19.20 cm): target (90.00, 0.00, 19.20) cm (world) at pitch 0 deg is 33.72 cm beyond reach'
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

from rhino.config import RobotConfig
from rhino.config.sections import SceneConfig
from rhino.controller.slips import grip_missed
from rhino.errors import RhinoError
from rhino.model.arm import Arm
from rhino.model.encoders import JOINT_MOTORS
from rhino.numbers import fixed, xyz_floats
from rhino.tasks.hanoi_bases import clear_height_cm, grip_height_cm, place_height_cm
from rhino.tasks.pick_checks import (
    check_pick,
    check_pick_level,
    check_place,
    check_request,
    holding_now,
    level_under,
    place_miss,
    xy_text,
)
from rhino.tasks.run import Action, Runner, RunProgress, RunState, Unit
from rhino.topics.bus import PICK_PLACE_OUTCOME, PICK_PLACE_REQUEST, PROGRAM, Bus, Envelope
from rhino.topics.messages import PickPlaceOutcome, PickPlaceRequest

PITCH_DOWN_DEG = 0.0  # this project's pitch: 0 = gripper pointing down (ARCHITECTURE.md)
ROLL_DEG = 0.0


class PickPlaceError(RhinoError):
    """A pick or place that cannot be done; the message says why (nothing moved)."""


class NoCameraView(RhinoError):
    """A place verifier had no view of the table (no frame since the place, no calibration); why."""


# Where the camera sees the placed block near a target (x, y) cm: its world (x, y) cm, or None when
# no block is seen there; NoCameraView when it cannot look.
PlaceVerifier = Callable[[float, float], "tuple[float, float] | None"]


# ---------------------------------------------------------------- the targets
def scene_for(config: RobotConfig, block_top_cm: float | None) -> SceneConfig:
    """The scene's heights, with the blocks' height from a calibration's block-top plane if given."""
    if block_top_cm is None:
        return config.scene
    return replace(config.scene, block_size_cm=float(block_top_cm))


@dataclass(frozen=True)
class Targets:
    """Encoder targets (B..F) of one request, solved before anything moves."""

    above: dict[str, int]  # clear height over the spot
    at: dict[str, int]  # grip height (pick) or release height (place)
    heights_cm: tuple[float, float]  # (above, at), world z of the tool


def targets_for(config: RobotConfig, req: PickPlaceRequest, block_top_cm: float | None = None,
                arm: Arm | None = None) -> Targets:
    """IK of the request's two heights over (x, y); PickPlaceError says which one fails and why.

    >>> from rhino.config import load_default_config
    >>> t = targets_for(load_default_config(), PickPlaceRequest("pick", 30.0, -8.0, 0, 0, 1))
    >>> [round(z, 2) for z in t.heights_cm]   # over a stack of 3 blocks; the middle of the peg
    [19.2, 4.8]
    """
    scene = scene_for(config, block_top_cm)
    arm = arm or Arm(config)
    stack = max(scene.tower_block_count, req.level)
    z_above = clear_height_cm(scene, stack)
    z_at = grip_height_cm(scene, req.level) if req.kind == "pick" else place_height_cm(scene, 1)
    counts = []
    for z, what in ((z_above, "above the spot"), (z_at, "at the block" if req.kind == "pick" else "on the table")):
        try:
            angles = arm.ik(req.x_cm, req.y_cm, z, PITCH_DOWN_DEG, ROLL_DEG).solution.angles_deg
        except RhinoError as exc:
            raise PickPlaceError(
                f"{req.kind} refused: the arm cannot reach {xy_text(req.x_cm, req.y_cm)} {what} (z = {fixed(z)} cm): {exc}"
            ) from None
        c = arm.counts(angles)
        counts.append({m: c[m] for m in JOINT_MOTORS})
    return Targets(counts[0], counts[1], (z_above, z_at))


def check_reach(config: RobotConfig, req: PickPlaceRequest, block_top_cm: float | None = None) -> str | None:
    """Why the arm cannot reach the request's point (out of reach, below the table), or None.

    >>> from rhino.config import load_default_config
    >>> cfg = load_default_config()
    >>> check_reach(cfg, PickPlaceRequest("place", 34.0, 3.0, 0, 0)) is None
    True
    >>> "below the table" in check_reach(cfg, PickPlaceRequest("place", 34.0, 3.0, 0, 0), block_top_cm=-12.0)
    True
    """
    try:
        targets_for(config, req, block_top_cm)
    except PickPlaceError as exc:
        return str(exc)
    return None


HOME_POSE: Mapping[str, int] = {m: 0 for m in JOINT_MOTORS}  # every joint motor at 0: the home pose


# ---------------------------------------------------------------- the plan
class PickPlacePlan:
    """One request as a run-engine plan: one unit, its phases the actions; its outcome checked.

    A grip is checked by the gripper's counts (`grip_missed`, what a real host knows) and,
    on the simulator, by its truth. A place is done only when the block is within
    `PLACE_TOLERANCE_CM` of the target: in the simulator's world (the block the gripper
    held), else where `verifier` (the camera) sees it; with neither it is "placed, not
    verified". `simulator`: whose truth is checked (None: a real robot, or checked as one).
    """

    def __init__(self, service, req: PickPlaceRequest, targets: Targets, on_phase: Callable[[str], None],
                 simulator=None, verifier: PlaceVerifier | None = None) -> None:
        self.service = service
        self.req = req
        self.targets = targets
        self.name = req.kind
        self.simulator = simulator
        self.verifier = verifier
        self._on_phase = on_phase
        self._collisions_seen = 0
        self._placed_id: str | None = None  # the simulator's block held when the place started
        self._verified = ""  # what the end's check found, for the done message
        where = xy_text(req.x_cm, req.y_cm)
        label = (f"pick object {req.object_id} at {where}" if req.kind == "pick" else f"place at {where}")
        self.units: Sequence[Unit] = [Unit(label, self._actions)]

    def _truth(self):
        return self.simulator.ground_truth() if self.simulator is not None else None

    def check_start(self) -> str | None:
        truth = self._truth()
        if truth is not None:
            self._collisions_seen = len(truth.collisions)
            self._placed_id = truth.held_block
        return None

    def start_message(self) -> str:
        return f"starting: {self.units[0].label}"

    def opening(self) -> Sequence[Action]:
        if self.req.kind == "pick":
            return [Action("open gripper", self.service.ungrip, "before the pick (opening the gripper)")]
        return ()

    def _actions(self) -> list[Action]:
        svc, t = self.service, self.targets
        if self.req.kind == "pick":
            return [
                Action("approach", lambda: svc.move_to(t.above)),
                Action("descend", lambda: svc.move_to(t.at)),
                Action("grip", svc.grip),
                Action("lift", lambda: svc.move_to(t.above)),
                Action("to the intermediate position", lambda: svc.move_to(HOME_POSE)),
            ]
        return [
            Action("approach", lambda: svc.move_to(t.above)),
            Action("descend", lambda: svc.move_to(t.at)),
            Action("release", svc.ungrip),
            Action("lift", lambda: svc.move_to(t.above)),
        ]

    def _grip_missed(self) -> str | None:
        """What the gripper's counts say of the grip (the host's check), or None: it stopped on something."""
        config = getattr(self.service, "config", None)
        if config is None:
            return None
        gripper = config.gripper
        return grip_missed(gripper, self.service.snapshot().status.counts[gripper.motor])

    def check(self, unit: int, phase: str) -> str | None:
        """What went wrong in this phase, or None (then `on_phase` hears that it is done)."""
        problem = self._problem(phase)
        if problem is None:
            self._on_phase(phase)
        return problem

    def _problem(self, phase: str) -> str | None:
        truth = self._truth()
        if truth is None:
            return self._grip_missed() if phase == "grip" else None
        if phase == "grip" and truth.held_block is None:
            return f"the grip closed on nothing: no block is held at {xy_text(self.req.x_cm, self.req.y_cm)}"
        if phase == "grip" and (missed := self._grip_missed()) is not None:
            return missed
        if phase == "release" and truth.held_block is not None:
            return f"the gripper opened but still holds {truth.held_block}"
        if len(truth.collisions) > self._collisions_seen:
            c = truth.collisions[-1]
            return f"motor {c.motor} hit {c.obstacle}"
        return None

    def unit_done(self, unit: int) -> None:
        pass

    def closing(self) -> Sequence[Action]:
        if self.req.kind == "place":
            return [Action("soft home", self.service.soft_home, "after the place: soft home")]
        return ()

    def check_end(self) -> str | None:
        """A pick: the block still held. A place: the block at the target (within the tolerance), or None."""
        truth = self._truth()
        if self.req.kind == "pick":
            if truth is not None and truth.held_block is None:
                return f"the block of object {self.req.object_id} was lost: the gripper holds nothing after the lift"
            return None
        target = (self.req.x_cm, self.req.y_cm)
        if truth is not None:
            block = next((b for b in truth.blocks if b.block_id == self._placed_id), None)
            if block is None:
                self._verified = "not verified (the simulator's world has no block that was held)"
                return None
            x_cm, y_cm = block.position_world_cm[:2]
            at = (float(x_cm), float(y_cm))
            seen_by = "the simulator's world"
        elif self.verifier is not None:
            try:
                seen = self.verifier(*target)
            except NoCameraView as exc:
                self._verified = f"not verified (no camera view: {exc})"
                return None
            if seen is None:
                return f"the block is not seen at the target {xy_text(*target)} (the camera sees no block near it)"
            at, seen_by = seen, "the camera"
        else:
            self._verified = "not verified (no camera view)"
            return None
        problem = place_miss(target, at, seen_by)
        if problem is None:
            off = math.dist(target, at)
            self._verified = f"the block is {fixed(off)} cm from it ({seen_by})"
        return problem

    def done_message(self) -> str:
        if self.req.kind == "pick":
            return f"picked object {self.req.object_id}: holding it at the intermediate position"
        where = xy_text(self.req.x_cm, self.req.y_cm)
        if self._verified.startswith("not verified"):
            return f"placed, {self._verified}: at {where}; soft home"
        return f"placed at {where}: {self._verified}; soft home"

    def close(self) -> None:
        pass


_FINAL = {RunState.DONE: "done", RunState.FAILED: "failed", RunState.STOPPED: "stopped"}


class PickPlace:
    """The motion side of lab 6.4.3: subscribes to `/vision/pick_place`, runs each request.

    `busy()` (optional) names another run on the arm (a program, Hanoi) or
    returns None; `on_progress(RunProgress)` is called on the runner's thread.
    Each request's outcome ("refused" or "started", then "done", "failed" or
    "stopped") is published on `/rhino/pick_place` and returned by `request`
    and `wait`; the run's progress goes on `/rhino/program` as programs do.
    """

    def __init__(
        self,
        service,  # rhino.tasks.service.RobotService
        config: RobotConfig,
        bus: Bus | None = None,
        block_top_cm: float | None = None,
        *,
        busy: Callable[[], str | None] | None = None,
        on_progress: Callable[[RunProgress], None] | None = None,
        subscribe: bool = True,
        place_verifier: PlaceVerifier | None = None,
    ) -> None:
        self.service = service
        self.config = config
        self.bus = bus
        self.block_top_cm = block_top_cm
        self.busy = busy
        self.on_progress = on_progress
        self.arm = Arm(config)
        # Whose truth checks the runs: the controller's simulator (None: a real robot; a test may
        # set None to check as a real host would). `place_verifier`: the camera's view of a place.
        self.simulator = getattr(service.controller, "simulator", None)
        self.place_verifier = place_verifier
        self.runner: Runner | None = None
        self.last_outcome: PickPlaceOutcome | None = None
        self.release_world_cm: tuple[float, float, float] | None = None  # FK of the counts at the last release
        self._request: PickPlaceRequest | None = None
        self._held_id: str | None = None  # the simulator's block the last pick took
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._done.set()
        self._held_id = self.simulator.ground_truth().held_block if self.simulator is not None else None
        self._subscription = bus.subscribe(PICK_PLACE_REQUEST, self._on_request) if bus and subscribe else None

    # ------------------------------------------------------------ state
    @property
    def holding(self) -> bool:
        """Whether the gripper holds a block now, whoever moved it last (a pick, the pendant's
        ungrip, a home, a reset scene): the simulator's truth; else the gripper's counts, stopped
        part-way closed on something (`gripper_holds`, what a real host can know)."""
        truth = self.simulator.ground_truth() if self.simulator is not None else None
        return holding_now(self.config.gripper, self.service.snapshot().status.counts, truth)

    @property
    def running(self) -> bool:
        return self.runner is not None and not self.runner.progress.finished

    @property
    def block_size_cm(self) -> float:
        return scene_for(self.config, self.block_top_cm).block_size_cm

    def refusal(self, req: PickPlaceRequest) -> str | None:
        """Every check, in order; the reason, or None when the request may run."""
        problem = check_request(req)
        if problem is not None:
            return problem
        busy = self.busy() if self.busy is not None else None
        if busy is None and self.running:
            busy = f"the {self._request.kind if self._request else 'last'} request"
        estopped = bool(self.service.estopped)
        if req.kind == "pick":
            problem = check_pick(req, holding=self.holding, busy=busy, estopped=estopped)
            if problem is None and self.simulator is not None:  # the blocks actually there
                truth = self.simulator.ground_truth()
                problem = check_pick_level(req, level_under(truth.blocks, req.x_cm, req.y_cm,
                                                            self.config.scene.block_size_cm))
        else:
            problem = check_place(req, holding=self.holding, busy=busy, estopped=estopped,
                                  block_size_cm=self.block_size_cm)
        return problem or check_reach(self.config, req, self.block_top_cm)

    # ------------------------------------------------------------ requests
    def _on_request(self, envelope: Envelope) -> None:
        self.request(envelope.message)

    def request(self, req: PickPlaceRequest) -> PickPlaceOutcome:
        """Refuse the request (nothing moves), or start it; returns that first outcome."""
        with self._lock:
            problem = self.refusal(req)
            if problem is not None:
                return self._publish(PickPlaceOutcome(req.kind, False, problem, state="refused"))
            targets = targets_for(self.config, req, self.block_top_cm, self.arm)
            self._request = req
            self._done.clear()
            plan = PickPlacePlan(self.service, req, targets, self._phase_done, self.simulator, self.place_verifier)
            self.runner = Runner(self.service, plan, self._progressed, ready_message=f"ready: {plan.units[0].label}")
            started = self._publish(PickPlaceOutcome(req.kind, True, plan.start_message(), state="started"))
            self.runner.play()
            return started

    def wait(self, timeout: float | None = None) -> PickPlaceOutcome | None:
        """The last request's final outcome (None if it has not ended within `timeout`)."""
        if not self._done.wait(timeout):
            return None
        return self.last_outcome

    def pause(self) -> None:
        if self.runner is not None:
            self.runner.pause()

    def resume(self) -> None:
        if self.runner is not None:
            self.runner.resume()

    def stop(self) -> None:
        """Stop the running request now (the motion is halted, nothing more is sent)."""
        if self.runner is not None:
            self.runner.stop()

    def close(self) -> None:
        if self._subscription is not None:
            self._subscription.close()
            self._subscription = None

    # ------------------------------------------------------------ on the runner's thread
    def _phase_done(self, phase: str) -> None:
        if phase == "descend" and self._request is not None and self._request.kind == "place":
            counts = self.service.snapshot().status.counts
            self.release_world_cm = self.arm.fk(self.arm.angles(dict(counts))).position_world_cm

    def _progressed(self, progress: RunProgress) -> None:
        if self.bus is not None:
            self.bus.publish(PROGRAM, progress.program_run())
        if self.on_progress is not None:
            self.on_progress(progress)
        if progress.finished and self._request is not None:
            req = self._request
            final = None
            if self.simulator is not None:
                truth = self.simulator.ground_truth()
                if req.kind == "pick":
                    self._held_id = truth.held_block
                final = _final_position(truth, req, self._held_id)
            ok = progress.state is RunState.DONE
            self._publish(PickPlaceOutcome(req.kind, ok, progress.message, final, _FINAL[progress.state]))
            self._done.set()

    def _publish(self, outcome: PickPlaceOutcome) -> PickPlaceOutcome:
        self.last_outcome = outcome
        if self.bus is not None:
            self.bus.publish(PICK_PLACE_OUTCOME, outcome)
        return outcome


def _final_position(truth, req: PickPlaceRequest, block_id: str | None) -> tuple[float, float, float] | None:
    """Where the simulator's block that this request moved is: the held one after a pick, else `block_id`."""
    wanted = truth.held_block if req.kind == "pick" else block_id
    block = next((b for b in truth.blocks if b.block_id == wanted), None) if wanted else None
    return xyz_floats(block.position_world_cm) if block else None


__all__ = [
    "HOME_POSE", "PITCH_DOWN_DEG", "PickPlace", "PickPlaceError", "PickPlacePlan", "Targets", "check_reach",
    "targets_for",
]
