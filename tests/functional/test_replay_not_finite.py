"""A recording whose `/sim/world` holds NaN replays (issue 25): the bad message is said and
skipped, the arm views never draw it, the replay goes on to the end."""

import math

from app.lab.settings import AppSettings
from app.main import make_app
from tests.recording_samples import nan_world_session


async def test_a_nan_world_is_said_and_skipped_and_the_replay_goes_on(wait_for, tmp_path, config):
    path = tmp_path / "nan_world.mcap"
    nan_world_session(path)
    app = make_app(config, AppSettings(record=False, camera="off"), replay=path)
    # Every notice kept: a notice leaves the screen after 8 s, which a loaded machine can spend
    # before the replay's end is seen.
    notices: list[str] = []
    notify = app.notify
    app.notify = lambda message, **kwargs: (notices.append(str(message)), notify(message, **kwargs))[1]
    async with app.run_test(size=(160, 45)) as pilot:
        replay = app.robot.replay
        await wait_for(pilot, lambda: replay.clock.finished, what="the replay reached its end")
        await wait_for(pilot, lambda: any("not finite values in this message" in n for n in notices),
                       what="the notice")
        notice = next(n for n in notices if "not finite" in n)
        assert "/sim/world at 0.500 s: skipped" in notice
        assert replay.clock.skipped == 1 and replay.clock.published == 8
        truth = app.robot.latest.truth
        assert truth is not None and all(math.isfinite(a) for a in truth.true_angles_deg)
        await pilot.pause()
        for view in app.query("ArmView"):
            assert "not finite" not in str(view.render())
    assert app.return_code in (0, None)
