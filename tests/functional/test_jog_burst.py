"""Issue 26: every key press counts. A burst of jog presses moves by their sum (merged into one
motion), clamped at a joint limit with the limit said; a held key keeps the arm moving and leaves
at most `JOG_BACKLOG_S` of motion to do once let go.

The deterministic form: the world held while the keys arrive (nothing moves, whatever the
machine's speed), then let go, then the arm's stop waited for, then the sum asserted.
"""

from app.lab.jog_presses import JOG_BACKLOG_S, jog_backlog_counts

NEAR_THETA1_LIMIT_F = 680  # theta1 = 154.5 deg; its limit, 160 deg, is at F = 704


def counts(app) -> dict[str, int]:
    return dict(app.robot.latest.status.counts)


def arm_still(app) -> bool:
    """No jog running or waiting, the service idle, and the UI's snapshot the service's newest."""
    robot = app.robot
    if robot.jogging or robot.latest is None:
        return False
    snap = robot.service.snapshot()
    return (snap.busy is None and not snap.status.moving and not robot.latest.status.moving
            and robot.latest.status.counts == snap.status.counts)


async def press_burst(pilot, wait_for, world, *keys: str):
    """Hold the world, press `keys` (each handled by the app before the next), let go, wait
    until the arm has stopped."""
    world.hold()
    await world.arrived(pilot)
    for key in keys:
        await pilot.press(key)
    world.release()
    await wait_for(pilot, lambda: arm_still(pilot.app), what="the arm to stop after the burst")


async def test_five_presses_of_z_move_f_by_50_and_three_of_a_by_30(make_test_app, wait_for, world_hold):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: arm_still(app), what="first snapshot")
        world = world_hold(app)
        await press_burst(pilot, wait_for, world, *"zzzzz")
        assert counts(app)["F"] == -50
        await press_burst(pilot, wait_for, world, *"aaa")
        assert counts(app)["F"] == -20
        assert app.robot.jog_trimmed_counts == 0


async def test_a_burst_on_a_running_world_gives_the_same_sum(make_test_app, wait_for):
    """Without a hold the presses land wherever the arm happens to be (a loaded machine or a
    fast one): the sum is the same."""
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: arm_still(app), what="first snapshot")
        for key in "zzzzz":
            await pilot.press(key)
        await wait_for(pilot, lambda: arm_still(app), what="the arm to stop")
        assert counts(app)["F"] == -50
        for key in "aaa":
            await pilot.press(key)
        await wait_for(pilot, lambda: arm_still(app), what="the arm to stop")
        assert counts(app)["F"] == -20


async def test_a_burst_of_two_motors_moves_each_by_its_sum(make_test_app, wait_for, world_hold):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: arm_still(app), what="first snapshot")
        await press_burst(pilot, wait_for, world_hold(app), *"zzssz")
        assert (counts(app)["F"], counts(app)["E"]) == (-30, 20)


async def test_a_burst_past_the_joint_limit_stops_at_it_and_says_so(make_test_app, wait_for, world_hold):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: arm_still(app), what="first snapshot")
        failures = []
        app.robot.add_listener(lambda e: getattr(e, "phase", "") == "failed" and failures.append(e))
        app.robot.service.move_to({"F": NEAR_THETA1_LIMIT_F}).result(timeout=30)
        await wait_for(pilot, lambda: arm_still(app) and counts(app)["F"] == NEAR_THETA1_LIMIT_F,
                       what="F near the theta1 limit")
        world = world_hold(app)
        world.hold()
        await world.arrived(pilot)
        for key in "aaaaa":  # 50 counts asked, 24 to the limit
            await pilot.press(key)
        # Said at once, while the arm has not moved yet (a notice goes after a few seconds).
        assert any("stopped at theta1 limit 160 deg" in str(n.message) for n in app._notifications)
        world.release()
        await wait_for(pilot, lambda: arm_still(app), what="the arm to stop after the burst")
        assert counts(app)["F"] == 704
        notes = [line for line in app.activity.lines if "theta1 limit 160 deg" in line]
        assert notes and "stopped at theta1 limit 160 deg" in notes[0]
        assert len(notes) <= 2  # "stopped at", then "at the limit, nothing sent": not one a press
        assert failures == []  # cut here, not refused by the controller


async def test_a_held_key_leaves_at_most_the_backlog_to_do(make_test_app, wait_for, world_hold):
    """A key auto-repeating at 30 Hz for 2 s is 60 presses; arriving faster than the arm moves,
    they leave JOG_BACKLOG_S of motion to do, not 600 counts. A press back still counts."""
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: arm_still(app), what="first snapshot")
        backlog = jog_backlog_counts(app.robot.config, "F")
        assert backlog == int(JOG_BACKLOG_S * app.robot.config.motors["F"].speed_counts_per_s) == 65
        await press_burst(pilot, wait_for, world_hold(app), *("z" * 60), "a", "a")
        assert counts(app)["F"] == -backlog + 20
        trimmed = [line for line in app.activity.lines if "repeats faster than the arm" in line]
        assert len(trimmed) == 1  # once a hold, not once a press


async def test_a_held_key_keeps_the_arm_moving_while_held(make_test_app, wait_for, world_hold):
    """Presses that go on arriving while the arm moves go on moving it (the repeats after the
    first backlog are not lost), and it stops within the backlog once they end."""
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: arm_still(app), what="first snapshot")
        backlog = jog_backlog_counts(app.robot.config, "F")
        motor_f = app.robot.controller.simulator.rhino.motors["F"]
        world = world_hold(app)
        world.hold()
        await world.arrived(pilot)
        for _ in range(30):
            await pilot.press("z")
        world.release_until(lambda: motor_f.true <= -(backlog - 20))  # well into the first backlog
        await world.arrived(pilot, "the arm moving on the first backlog")
        for _ in range(30):  # the key still held
            await pilot.press("z")
        world.release()
        await wait_for(pilot, lambda: arm_still(app), what="the arm to stop")
        assert -2 * backlog <= counts(app)["F"] < -backlog


async def test_a_burst_of_cartesian_presses_moves_by_their_sum(make_test_app, wait_for, world_hold):
    """Five pagedown in a burst: 5 cm down, not 1 (each press adds to the pose the next move
    goes to, not to the pose the arm was at)."""
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: arm_still(app), what="first snapshot")
        x0, y0, z0 = app.robot.latest.pose.position_world_cm
        await press_burst(pilot, wait_for, world_hold(app), *["pagedown"] * 5)
        x1, y1, z1 = app.robot.latest.pose.position_world_cm
        assert abs(z1 - (z0 - 5.0)) < 0.2 and abs(x1 - x0) < 0.2 and abs(y1 - y0) < 0.2  # counts quantize
        assert app.robot.cartesian_trimmed_presses == 0
