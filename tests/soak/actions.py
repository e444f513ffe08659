"""The soak's actions: what a student does in a session, each a function of the run.

Each action drives the app as a user does (its keys, its buttons, a click on the camera
view), waits for what it asked to end (never for a stretch of time), notes each "done" the
app said as a claim for `checks.every_done_is_true`, and returns what it did in words (the
failure message lists them). Its choices come from `run.rng` only. Presses that come in a
burst arrive while the world is held (`WorldHold`), so where they land does not depend on
the machine's speed.
"""

from __future__ import annotations

import math

from textual.widgets import Input, Select

from app import keymap
from app.panes.hanoi import HanoiPane
from app.panes.pendant import PendantPane
from app.panes.vision import VisionPane
from app.widgets.image_view import RIGHT_BUTTON, ImageView, cell_to_pixel
from rhino.model.arm import Arm
from rhino.tasks.hanoi import towers_from_blocks
from rhino.tasks.pick_place import PickPlaceError, PickPlaceRequest, check_reach, targets_for
from tests.functional.test_vision_pick_place import (
    cell_on,
    object_of_block,
    show_frame,
    true_camera,
)
from tests.pilot_waits import WorldHold, tap
from tests.soak.session import SoakRun, framed, still

PLACE_TOLERANCE_CM = 0.5  # a place is done when the block stands this near the spot asked
FREE_SPOT_BLOCKS = 3.0  # a free spot is this many block sizes from every block and tower base
FREE_SPOT_TRIES = 60
HOME_TOLERANCE_COUNTS = 1  # a switch's centre is found to a count (mark3_homing `_centre_on_switch`)
FINISHED = ("done", "failed", "stopped", "refused")


# ------------------------------------------------------------ the pendant
async def _done_line(run: SoakRun, name: str, mark: int) -> str | None:
    """Wait for the Log's "done" or "failed" of the action `name` after line `mark`."""
    def said() -> str | None:
        return next((line for line in run.app.activity.lines[mark:]
                     if line.startswith(f"{name}: done") or f"{name} failed" in line), None)
    await run.wait(lambda: said() is not None and run_is_still(run), f"{name} to end")
    return said()


def run_is_still(run: SoakRun) -> bool:
    return still(run.app)


async def _home(run: SoakRun, key: str, name: str) -> str:
    """The home key pressed on the pendant; the Log's "done" or "failed" line of it (the gripper
    opens either way: nothing is held)."""
    await run.show_pane("pendant")
    mark = len(run.app.activity.lines)
    await run.pilot.press(key)
    line = await _done_line(run, name, mark)
    run.expected_held = None
    return line


async def hard_home(run: SoakRun) -> str:
    """H: to the limit switches, every count zeroed (the gripper opens: nothing is held)."""
    line = await _home(run, keymap.HARD_HOME_KEY, "hard home")
    if line.startswith("hard home: done"):
        truth = run.truth()
        # Its search stalls by design at each joint's end of travel (or on the table, from a low
        # pose) and turns back; a hard home that ended done re-zeroed the counts: no slip to say.
        run.collisions_seen = len(truth.collisions)
        shown = run.app.robot.latest.status.counts  # zeroed where the switches are
        run.home_encoder = {m: n - shown[m] for m, n in truth.encoder_counts.items()}
        run.claim("hard home: done", lambda t: None if all(abs(n) <= HOME_TOLERANCE_COUNTS for n in t.true_counts.values())
                  else f"the true counts are {t.true_counts}")
    return f"hard home ({line})"


async def soft_home(run: SoakRun) -> str:
    """S: every encoder back to 0 (the gripper's 0 is open)."""
    line = await _home(run, keymap.SOFT_HOME_KEY, "soft home")
    if line.startswith("soft home: done"):
        run.claim("soft home: done", lambda t: None if set(run.host_counts(t).values()) == {0}
                  else f"the counts from the host's zero are {run.host_counts(t)}")
    return f"soft home ({line})"


async def _burst(run: SoakRun, keys: list[str]) -> None:
    """The keys pressed while the world is held, then let go, then the arm's stop waited for."""
    world = WorldHold.of(run.app)
    world.hold()
    await world.arrived(run.pilot)
    try:
        for key in keys:
            await run.pilot.press(key)
    finally:
        world.release()
    await run.wait_still("the arm to stop after the burst")


async def jog_burst(run: SoakRun) -> str:
    """1 to 8 presses of one motor's jog key, in a burst."""
    await run.show_pane("pendant")
    motor = run.rng.choice(sorted(keymap.JOG_KEYS))
    key = keymap.JOG_KEYS[motor][run.rng.randrange(2)]
    presses = run.rng.randint(1, 8)
    await _burst(run, [key] * presses)
    return f"jog burst {key!r} x{presses} (motor {motor})"


async def jog_into_block(run: SoakRun) -> str:
    """The tool over a block (the tower's top or a single one), then a burst of pagedown
    (1 cm each) that may push into it: the slip must be said."""
    await run.show_pane("pendant")
    blocks = [b for b in run.truth().blocks if not b.held]
    block = run.rng.choice(sorted(blocks, key=lambda b: b.block_id))
    x_cm, y_cm, _ = block.position_world_cm
    try:
        above = targets_for(run.app.config, PickPlaceRequest("pick", x_cm, y_cm, 0.0, 0.0, 3),
                            arm=Arm(run.app.config)).above
    except PickPlaceError as exc:  # out of reach
        return f"jog into {block.block_id}: not over it ({exc})"
    run.app.robot.service.move_to(above)
    await run.wait_still(f"the tool over {block.block_id}")
    presses = run.rng.randint(3, 14)
    await _burst(run, ["pagedown"] * presses)
    return f"jog into {block.block_id}: over it, then pagedown x{presses}"


async def grip(run: SoakRun) -> str:
    """n: the gripper closes (on a block, if one is between the fingers)."""
    await run.show_pane("pendant")
    await tap(run.pilot, keymap.GRIP_CLOSE_KEY)
    await run.wait_still("the grip to end")
    held = run.truth().held_block
    if held is not None:
        run.gripped(held)
    return f"grip (holds {held})"


async def ungrip(run: SoakRun) -> str:
    """h: the gripper opens; nothing is held after."""
    await run.show_pane("pendant")
    await tap(run.pilot, keymap.GRIP_OPEN_KEY)
    await run.wait_still("the ungrip to end")
    run.expected_held = None
    run.claim("open gripper", lambda t: None if t.held_block is None else f"the gripper holds {t.held_block}")
    return "ungrip"


async def learn_and_play(run: SoakRun) -> str:
    """A new program: learn 1 to 3 steps (a few jog taps, enter), then play it."""
    await run.show_pane("pendant")
    app = run.app
    app.programs.forget()  # the palette's "New program" (its unsaved-steps dialog left out)
    app.main_screen.show_program()
    pendant = app.query_one(PendantPane)
    await run.pilot.press(keymap.LEARN_KEY)
    keys = []
    for _ in range(run.rng.randint(1, 3)):
        motor = run.rng.choice(sorted(keymap.JOG_KEYS))
        step_keys = [keymap.JOG_KEYS[motor][run.rng.randrange(2)]] * run.rng.randint(1, 3)
        await tap(run.pilot, *step_keys)
        await run.pilot.press(keymap.STORE_KEY)
        keys.append("".join(step_keys))
    if pendant.learning:
        await run.pilot.press(keymap.LEARN_KEY)
    program = app.programs.program
    if not program.steps:
        return f"learn {keys}: nothing stored"
    await run.pilot.press(keymap.PLAY_KEY)
    await run.wait(lambda: app.programs.player_state is not None and app.programs.player_state.state
                   in ("done", "failed", "stopped") and run_is_still(run), "the play to end")
    state = app.programs.player_state
    if state.state == "done":
        last = dict(program.steps[-1].counts)
        run.claim("play: done", lambda t: None if all(run.host_counts(t)[m] == n for m, n in last.items())
                  else f"the counts from the host's zero are {run.host_counts(t)}, the last step {last}")
    return f"learn {keys} ({len(program.steps)} steps), play: {state.state}"


async def estop_and_clear(run: SoakRun) -> str:
    """ctrl+e, then ctrl+r: with the arm still, or in the middle of a jog burst."""
    await run.show_pane("pendant")
    app = run.app
    moving = run.rng.random() < 0.5
    if moving:
        motor = run.rng.choice(sorted(keymap.JOG_KEYS))
        key = keymap.JOG_KEYS[motor][run.rng.randrange(2)]
        world = WorldHold.of(app)
        world.hold()
        await world.arrived(run.pilot)
        for _ in range(5):
            await run.pilot.press(key)
        true_motor = run.simulator.rhino.motors[motor]
        start, start_encoder = true_motor.true, true_motor.encoder

        def mid_burst() -> bool:  # 20 counts on; or slipping (the encoder runs, the link does not);
            # or the burst is over (stalled against something, or cut at a joint limit)
            return (abs(true_motor.true - start) >= 20 or abs(true_motor.encoder - start_encoder) >= 20
                    or not (true_motor.moving or app.robot.jogging))

        world.release_until(mid_burst)
        await world.arrived(run.pilot, "the arm in the middle of the burst")
    await run.pilot.press(keymap.ESTOP_KEY)
    if moving:
        world.release()
    await run.wait(lambda: app.robot.latest is not None and app.robot.latest.estopped and run_is_still(run),
                   "the e-stop shown")
    await run.pilot.press(keymap.ESTOP_CLEAR_KEY)
    await run.wait(lambda: not app.robot.latest.estopped and run_is_still(run), "the e-stop cleared")
    return f"e-stop and clear ({'in a burst of ' + key if moving else 'still'})"


# ------------------------------------------------------------ Hanoi
async def hanoi_run(run: SoakRun) -> str:
    """Run the tower from the towers as they stand to a random base; refused (a block astray,
    held, or the towers not a Hanoi state), Reset scene instead."""
    app = run.app
    await run.show_pane("hanoi")
    pane = app.query_one(HanoiPane)
    await run.wait(lambda: pane.sim_towers is not None, "the towers from the simulator")
    start, dest = run.rng.sample((1, 2, 3), 2)
    app.query_one("#hanoi-from", Select).value = start
    app.query_one("#hanoi-to", Select).value = dest
    app.query_one("#hanoi-blocks", Input).value = "3"
    await run.pilot.pause()
    before = app.robot.hanoi
    await run.pilot.click("#hanoi-run")
    await run.pilot.pause()
    if app.robot.hanoi is before:
        return await _reset_scene(run, f"hanoi {start}->{dest} refused ({_message(app)})")
    run.expected_held = None  # the run grips and releases
    await run.wait(lambda: pane.run_state is not None and pane.run_state.finished and run_is_still(run),
                   "the Hanoi run to end")
    state = pane.run_state
    if state.state == "done":
        run.claim(f"hanoi: {state.message}", lambda t: _tower_at(run, t, dest))
    return f"hanoi {start}->{dest}: {state.state} ({state.message})"


def _message(app) -> str:
    return str(app.query_one("#hanoi-message").render()).replace("\n", " ")


def _tower_at(run: SoakRun, truth, dest: int) -> str | None:
    """The tower complete at base `dest`, nothing held, no rule broken."""
    scene = run.app.config.scene
    towers, astray = towers_from_blocks(truth.blocks, scene.tower_bases_world_cm, scene.base_tolerance_cm)
    count = sum(map(len, towers)) + len(astray)
    if towers[dest - 1] != tuple(range(count, 0, -1)) or truth.held_block is not None:
        return f"the world's towers are {towers} (astray {astray}, held {truth.held_block})"
    if truth.violations:
        return f"the run broke a rule: {truth.violations[0]}"
    return None


async def _reset_scene(run: SoakRun, why: str) -> str:
    """The Hanoi pane's Reset scene: 3 blocks at a random base, the gripper opened."""
    app = run.app
    base = run.rng.choice((1, 2, 3))
    app.query_one("#hanoi-from", Select).value = base
    await run.pilot.pause()
    await run.pilot.click("#hanoi-reset")
    await run.wait(lambda: run_is_still(run), "the reset scene to end")
    run.expected_held = None
    return f"{why}; reset scene at base {base}: {_message(app)}"


# ------------------------------------------------------------ Vision: pick and place (lab 6)
async def pick_or_place(run: SoakRun) -> str:
    """In the Vision pane: pick a single block by a click on it, or (one is held, as the pane
    shows) place it by a right click on a random free spot."""
    await run.show_pane("vision")
    _new_frame(run)
    await run.pilot.pause()
    if run.truth().held_block is not None:  # the block in the gripper, as the student sees it
        return await _place(run)
    return await _pick(run)


async def _click_and_wait(run: SoakRun, offset: tuple[int, int], button: int = 1):
    """Click the objects view at a cell; the pick-and-place outcome it ends with (or None: no run)."""
    view = run.app.query_one("#view-objects", ImageView)
    mark = len(run.outcomes)
    await run.pilot.click(view, offset=(offset[0] + 1, offset[1] + 1), button=button)  # +1: the border
    await run.pilot.pause()
    if not run.app.robot.pick_place_running and len(run.outcomes) == mark:
        return None  # refused by the pane (its line says why)
    await run.wait(lambda: any(o.state in FINISHED for o in run.outcomes[mark:]) and run_is_still(run),
                   "the pick or place to end")
    return next(o for o in run.outcomes[mark:] if o.state in FINISHED)


async def _pick(run: SoakRun) -> str:
    app = run.app
    pane = app.query_one(VisionPane)
    camera = true_camera(app)
    singles = sorted((b for b in run.truth().blocks if not b.is_tower_block and not b.held), key=lambda b: b.block_id)
    seen = [(b, o) for b in singles if (o := object_of_block(pane.result, camera, b)) is not None]
    if not seen:
        return "pick: no single block in view"
    block, obj = run.rng.choice(seen)
    view = app.query_one("#view-objects", ImageView)
    try:
        cell = cell_on(view, pane.result, obj)
    except StopIteration:  # no cell's centre falls on it (a block half under the gripper)
        return f"pick {block.block_id}: no cell of the view lands on it"
    outcome = await _click_and_wait(run, cell)
    _new_frame(run)
    if outcome is None:
        return f"pick {block.block_id}: refused ({pane.pick_line})"
    if outcome.state == "done":
        run.gripped(block.block_id)
        run.claim(f"pick {block.block_id}: done", lambda t: None if t.held_block == block.block_id
                  else f"the gripper holds {t.held_block}")
    return f"pick {block.block_id}: {outcome.state} ({outcome.message})"


async def _place(run: SoakRun) -> str:
    app = run.app
    view = app.query_one("#view-objects", ImageView)
    spot = _free_cell(run, view)
    if spot is None:
        return "place: no free spot found"
    held = run.truth().held_block
    mark = len(run.requests)
    outcome = await _click_and_wait(run, spot, button=RIGHT_BUTTON)
    _new_frame(run)
    if outcome is None:
        return f"place at cell {spot}: refused ({app.query_one(VisionPane).pick_line})"
    if outcome.state == "done":
        request = run.requests[mark]
        run.expected_held = None
        run.claim(f"place {held}: done", lambda t: _placed(t, held, (request.x_cm, request.y_cm)))
    return f"place {held} at cell {spot}: {outcome.state} ({outcome.message})"


def _placed(truth, block_id: str | None, target_cm: tuple[float, float]) -> str | None:
    """The block stands on the table within PLACE_TOLERANCE_CM of the spot, released."""
    block = next((b for b in truth.blocks if b.block_id == block_id), None)
    if block is None:
        return f"no block {block_id} was held to place"
    x, y, z = block.position_world_cm
    off_cm = math.dist((x, y), target_cm)
    if block.held or off_cm > PLACE_TOLERANCE_CM or abs(z) > 0.1:
        return (f"block {block_id} is at ({x:.2f}, {y:.2f}, {z:.2f}) cm, {off_cm:.2f} cm from "
                f"({target_cm[0]:.2f}, {target_cm[1]:.2f}){' and still held' if block.held else ''}")
    return None


def _free_cell(run: SoakRun, view: ImageView) -> tuple[int, int] | None:
    """A random cell of the view whose world point is reachable and clear of every block
    (but the one held) and of the tower bases."""
    app = run.app
    camera = true_camera(app)
    scene = app.config.scene
    keep_cm = FREE_SPOT_BLOCKS * scene.block_size_cm
    avoid = [b.position_world_cm[:2] for b in run.truth().blocks if not b.held] + list(scene.tower_bases_world_cm)
    fit = view.fit
    for _ in range(FREE_SPOT_TRIES):
        cx = run.rng.randrange(fit.x0 + 2, fit.x0 + fit.width - 2)
        cy = run.rng.randrange(fit.y0 + 2, fit.y0 + fit.height - 2)
        x, y = camera.image_to_world(*cell_to_pixel(fit, cx, cy))
        if all(math.dist((x, y), p) > keep_cm for p in avoid) and check_reach(
                app.config, PickPlaceRequest("place", x, y, 0, 0)) is None:
            return cx, cy
    return None


def _new_frame(run: SoakRun) -> None:
    """The camera's next frame (it is off: this stands in for it), of the world as it stands."""
    show_frame(run.app)
    run.frame_world = framed(run.truth())


# ------------------------------------------------------------ the catalogue
ACTIONS = (  # (action, weight)
    (hard_home, 2), (soft_home, 3), (jog_burst, 12), (jog_into_block, 4), (grip, 3), (ungrip, 3),
    (learn_and_play, 4), (estop_and_clear, 3), (hanoi_run, 2), (pick_or_place, 6),
)


def choose(run: SoakRun):
    """The next action, by weight, from the run's generator; after a slip the one the app
    asks for (hard home, to re-zero the counts), as a student does."""
    if run.app.query_one(PendantPane).slip_text:
        return hard_home
    actions, weights = zip(*ACTIONS, strict=True)
    return run.rng.choices(actions, weights=weights)[0]
