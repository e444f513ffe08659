"""Issue 15: a held jog key near a joint limit goes to the limit and says so; issue 26: the presses
waiting are summed, up to a bounded backlog (tests/functional/test_jog_burst.py has the bursts)."""

from app.lab.jog_presses import jog_backlog_counts
from app.panes.pendant import PendantRequest


def f_counts(app):
    return app.robot.latest.status.counts["F"]


async def test_a_held_key_stops_at_the_limit_and_says_so_once(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        failures = []
        app.robot.add_listener(lambda e: getattr(e, "phase", "") == "failed" and failures.append(e))
        app.robot.service.move_to({"F": 650}).result(timeout=10)  # theta1 = 148 deg
        for _ in range(80):  # a key held: the terminal repeats it faster than the arm jogs
            app.main_screen.handle_pendant(PendantRequest("jog", motor="F", counts=10))
            await pilot.pause(0.01)
        await wait_for(pilot, lambda: f_counts(app) == 704 and app.robot.latest.busy is None,
                       timeout_s=10, what="F at the theta1 limit (704 counts = 160 deg)")
        notes = [line for line in app.activity.lines if "theta1 limit 160 deg" in line]
        assert notes and "stopped at theta1 limit 160 deg" in notes[0]
        assert len(notes) <= 2  # "stopped at", then "at the limit, nothing sent": not one a press
        assert failures == []  # nothing refused by the controller


async def test_presses_while_a_jog_runs_are_summed_up_to_the_backlog(make_test_app, wait_for, world_hold):
    """Issue 26 (before: the newest press replaced the one waiting, so 80 presses moved 20):
    presses while a jog runs are summed, up to JOG_BACKLOG_S of motion still to do."""
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        world = world_hold(app)
        world.hold()
        await world.arrived(pilot)
        for _ in range(80):  # a flood, all before the first jog ends: the world stands still
            app.main_screen.handle_pendant(PendantRequest("jog", motor="F", counts=10))
        world.release()
        await wait_for(pilot, lambda: not app.robot.jogging and app.robot.latest.busy is None
                       and f_counts(app) == app.robot.service.snapshot().status.counts["F"],
                       what="the jogs to end")
        assert f_counts(app) == jog_backlog_counts(app.robot.config, "F") == 65  # not 800, nor 20
        assert app.robot.jog_trimmed_counts == 800 - 65
