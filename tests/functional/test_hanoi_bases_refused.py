"""The Hanoi pane refuses bases that would collide or stand on the robot, before anything moves (issue 25).

Before, two bases 1.4 cm apart (or on one spot) ran: block 1 was carried and
placed, and block 2 collided with it at the next place.
"""

import pytest
from textual.widgets import Input

from tests.functional.test_hanoi_pane import open_pane


def _bases_file(tmp_path, base2_xy):
    path = tmp_path / "bases.toml"
    path.write_text(f"[base1]\nx_cm = 41.0\ny_cm = -4.0\n[base2]\nx_cm = {base2_xy[0]}\ny_cm = {base2_xy[1]}\n"
                    "[base3]\nx_cm = 41.0\ny_cm = 26.0\n")
    return path


@pytest.mark.parametrize("base2_xy, words", [
    ((41.0, -2.6), "not started: base 1 and base 2 are 1.4 cm apart; expected at least 8.4 cm"),
    ((41.0, -4.0), "not started: base 1 and base 2 are 0.0 cm apart"),
    ((0.0, 0.0), "not started: base 2 at (0.0, 0.0) cm puts its blocks on the robot's base"),
], ids=["1.4 cm apart", "one spot", "at (0, 0)"])
async def test_bad_bases_are_refused_at_run_and_nothing_moves(make_test_app, wait_for, tmp_path, base2_xy, words):
    app = make_test_app()
    async with app.run_test(size=(150, 45)) as pilot:
        pane = await open_pane(app, pilot, wait_for)
        app.query_one("#hanoi-bases-path", Input).value = str(_bases_file(tmp_path, base2_xy))
        await pilot.click("#hanoi-load")
        await wait_for(pilot, lambda: pane.bases.source != "the simulator's scene, through IK", what="bases loaded")
        await pilot.click("#hanoi-run")
        await wait_for(pilot, lambda: "not started" in str(app.query_one("#hanoi-message").render()),
                       what="the refusal")
        assert words in str(app.query_one("#hanoi-message").render())
        assert app.robot.hanoi is None  # no run was started
        assert all(v == 0 for v in app.robot.controller.simulator.ground_truth().true_counts.values())
