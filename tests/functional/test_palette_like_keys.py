"""Issue 27: the palette calls the lab session's commands, as the pendant's keys do, so its hard
home is recorded as a pendant action (`/rhino/pendant`) and noted by the program session."""

from app.commands import _actions
from rhino.topics.bus import PENDANT


async def test_the_palettes_hard_home_is_recorded_like_the_h_key(make_test_app, wait_for):
    app = make_test_app()
    presses = []
    async with app.run_test(size=(120, 40)) as pilot:
        app.session.bus.subscribe(PENDANT, lambda env: presses.append((env.message.key, env.message.command)))
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")

        def homes_done() -> int:
            return sum(1 for line in app.activity.lines if line == "hard home: done")

        app.main_screen.action_show_pane("pendant")
        await pilot.press("H")  # the pendant's key
        await wait_for(pilot, lambda: homes_done() == 1, what="the key's hard home")
        by_key = list(presses)
        app.programs.homed = False
        names = {name: callback for name, _, callback in _actions(app.main_screen)}
        names["Go hard home"]()  # the palette's entry
        await wait_for(pilot, lambda: homes_done() == 2, what="the palette's hard home")
        by_palette = presses[len(by_key):]
        assert by_key == [("hard_home", "hard home")]
        assert by_palette == by_key
        assert app.programs.homed  # noted: enter then stores the zeroed counts, and says so
        for name, action in (("Go soft home", "soft_home"), ("Close the gripper (grip)", "grip")):
            names[name]()
            assert presses[-1] == (action, action.replace("_", " "))
            assert app.programs.pending_step == action  # as the key: enter stores it as a step
