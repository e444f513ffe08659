"""Issue 15: the layout at 80x24 shows what a student needs, and the e-stop banner moves nothing."""

from textual.geometry import Region


def _whole_on_screen(app, selector: str) -> bool:
    widget = app.query_one(selector)
    screen = Region(0, 0, *app.size)
    region = widget.region
    return widget.display and region.area > 0 and screen.contains_region(region) and \
        widget.content_size.width >= 1


async def test_at_80x24_the_panes_show_their_controls_and_help_fits(make_test_app, wait_for):
    app = make_test_app(camera="off")
    async with app.run_test(size=(80, 24)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        await pilot.press("f2")
        await pilot.pause(0.3)
        for selector in ("#fk-t4", "#fk-t5", "#fk-move"):
            assert _whole_on_screen(app, selector), selector
        app.main_screen.action_show_pane("hanoi")
        await pilot.pause(0.3)
        for selector in ("#hanoi-resume", "#hanoi-stop", "#hanoi-teach"):
            assert _whole_on_screen(app, selector), selector
            button = app.query_one(selector)
            assert button.region.width >= len(str(button.label)) + 2, selector  # the label whole
        app.action_help()
        await pilot.pause(0.3)
        body = app.screen.query_one("#help-body")
        assert body.region.width <= 80 and body.region.right <= 80


async def test_the_estop_banner_does_not_push_the_layout_down(make_test_app, wait_for):
    app = make_test_app(camera="off")
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        before = app.query_one("#panes").region
        app.main_screen.estop()
        await wait_for(pilot, lambda: app.query_one("#estop-banner").display, what="the banner")
        await pilot.pause(0.1)
        assert app.query_one("#panes").region == before
        banner = app.query_one("#estop-banner")
        assert banner.region.height == 1 and "E-STOP" in str(banner.render())
