"""Issue 15, round 3: the panes at the lab's terminal sizes (80x24, 120x40, 200x50) show what
matters whole, read off the screen as text (the snapshots pin the look)."""

import pytest

from app.panes.hanoi_art import move_text
from rhino.tasks.hanoi import solve
from tests.functional.screen_text import cut_off, screen_text

SIZES = [(80, 24), (120, 40), (200, 50)]
SIZE_IDS = [f"{w}x{h}" for w, h in SIZES]


@pytest.mark.parametrize("size", SIZES, ids=SIZE_IDS)
async def test_the_hanoi_pane_shows_its_towers_moves_and_buttons_whole(make_test_app, wait_for, size):
    app = make_test_app(camera="off")
    async with app.run_test(size=size) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        app.main_screen.action_show_pane("hanoi")
        await wait_for(pilot, lambda: app.query_one("#hanoi-moves").row_count == 7, what="the plan")
        await pilot.pause(0.1)
        buttons = ["Run", "Pause", "Resume", "Stop", "Reset scene", "Load", "Save", "Teach here"]
        moves = [move_text(m) for m in solve(3, 1, 3)]
        assert cut_off(app, buttons + moves) == [], screen_text(app)
        towers = app.query_one("#hanoi-towers")
        art = str(towers.render()).splitlines()
        assert "base 3" in art[3] and cut_off(app, [line.rstrip() for line in art]) == [], screen_text(app)
        assert max(map(len, art)) <= towers.content_size.width  # nothing runs under the move list


async def test_the_joint_plot_at_80x24_has_rows_for_its_lines_and_labels_apart(make_test_app, wait_for):
    import re

    from textual_plot import PlotWidget

    from app.widgets.joint_plot import JointPlot

    app = make_test_app(camera="off")
    async with app.run_test(size=(80, 24)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        plot = app.query_one(JointPlot)
        await pilot.press("ctrl+g", "a", "a")
        await wait_for(pilot, lambda: plot.draws >= 2, timeout_s=10, what="the plot drawn")
        await pilot.pause(0.1)
        assert plot.query_one(PlotWidget).query_one("#plot").size.height - 2 >= 6  # rows inside the frame
        # The left margin (7 columns: the tick labels), beside the frame's left edge.
        labels = [line[:7].strip() for line in screen_text(app).splitlines() if line[7:8] in ("┫", "┃")]
        ticks = [label for label in labels if label]
        assert len(ticks) >= 2 and all(re.fullmatch(r"-?\d+", t) for t in ticks), labels  # no "--50"
        rows = [i for i, label in enumerate(labels) if label]
        assert all(b - a >= 2 for a, b in zip(rows[:-1], rows[1:], strict=True)), labels  # a row between labels


async def test_the_vision_pane_at_80x24_shows_status_histogram_noise_field_and_objects_the_rest_a_scroll_away(
        make_test_app, wait_for):
    from textual.geometry import Region

    app = make_test_app()  # the synthetic camera: a histogram to draw
    async with app.run_test(size=(80, 24)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        app.main_screen.action_show_pane("vision")
        pane = app.query_one("#vision-pane")
        await wait_for(pilot, lambda: pane.result is not None, timeout_s=10, what="a frame")
        await pilot.pause(0.2)
        screen = Region(0, 0, *app.size)
        histogram = app.query_one("#vision-histogram")
        lines = str(histogram.render()).splitlines()
        # At 80x24 the histogram is 4 rows (3 bars and the axis), so the objects table fits too.
        assert len(lines) == histogram.content_size.height == 4
        assert max(map(len, lines)) <= histogram.content_size.width  # not wrapped
        for selector in ("#vision-status", "#vision-histogram", "#vision-min-area"):
            assert screen.contains_region(app.query_one(selector).region), selector
        assert "objects" in screen_text(app) and "t=" in screen_text(app)
        # Issue 26: the objects table on screen without a scroll (it was a scroll away), its rows drawn.
        table = app.query_one("#vision-objects")
        assert table.region.height >= 4 and screen.contains_region(table.region)


async def test_at_80_columns_every_panes_footer_shows_the_estop_and_help_keys(make_test_app, wait_for):
    from app.panes.registry import PANES

    app = make_test_app(camera="off")
    async with app.run_test(size=(80, 24)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        for spec in PANES:
            app.main_screen.action_show_pane(spec.pane_id)

            def footer() -> str:
                return screen_text(app).splitlines()[-1]
            # The footer is composed again after a switch (a moment blank): wait for its keys.
            await wait_for(pilot, lambda: "E-STOP" in footer() and "? Help" in footer(), timeout_s=3,
                           what=f"E-STOP and Help in the {spec.title} footer")
