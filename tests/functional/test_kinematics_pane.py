"""The Kinematics pane: FK and IK entries move the arm; bad input sends nothing."""

import pytest

from rhino.model.encoders import angles_to_counts


async def set_fields(pilot, app, values: dict[str, str]):
    for selector, text in values.items():
        field = app.query_one(selector)
        field.value = text
    await pilot.pause()


def sent_moves(app):
    return [line for line in app.activity.lines if "move to theta" in line]


async def test_fk_move_sends_the_arm_to_the_expected_counts(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        await pilot.press("f2")
        angles = ["10", "60", "-100", "40", "15"]
        await set_fields(pilot, app, {f"#fk-t{i}": a for i, a in enumerate(angles, start=1)})
        result = str(app.query_one("#fk-result").render())
        pose = app.robot.arm.fk([float(a) for a in angles])
        assert f"{pose.position_world_cm[0]:.3f}" in result
        expected = angles_to_counts(app.config, [float(a) for a in angles])
        assert "  ".join(f"{m}={n}" for m, n in expected.items()) in str(app.query_one("#fk-counts").render())
        assert "A1" in str(app.query_one("#fk-matrices").render())
        await pilot.click("#fk-move")
        await wait_for(pilot, lambda: all(app.robot.latest.status.counts[m] == n for m, n in expected.items()),
                       what="arm at the FK counts")


async def test_fk_report_table_and_csv_export(make_test_app, wait_for, tmp_path):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("f2")
        await set_fields(pilot, app, {"#fk-rx": "40", "#fk-ry": "12", "#fk-rz": "30",
                                      "#fk-csv-path": str(tmp_path / "report.csv")})
        await pilot.click("#fk-add")
        await pilot.pause()
        assert app.query_one("#fk-report").row_count == 1
        await pilot.click("#fk-export")
        await pilot.pause()
        text = (tmp_path / "report.csv").read_text()
        assert text.startswith("theta1_deg,") and len(text.splitlines()) == 2
        assert "exported 1 rows" in str(app.query_one("#fk-report-error").render())


@pytest.mark.parametrize(
    ("field", "text", "message"),
    [("#fk-t2", "abc", "theta2: 'abc' is not a number"),
     ("#fk-t4", "300", "theta4 = 300 is outside [-90, 270]")],
)
async def test_bad_fk_input_shows_a_message_and_sends_nothing(make_test_app, wait_for, field, text, message):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        await pilot.press("f2")
        await set_fields(pilot, app, {field: text})
        assert message in str(app.query_one("#fk-error").render())
        before = dict(app.robot.latest.status.counts)
        await pilot.click("#fk-move")
        await pilot.pause(0.3)
        assert sent_moves(app) == []
        assert app.robot.latest.status.counts == before


async def test_ik_lists_solutions_and_moves_to_the_elbow_up_one(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        await pilot.press("f2")
        await set_fields(pilot, app, {"#ik-x": "35", "#ik-y": "15", "#ik-z": "8", "#ik-pitch": "0", "#ik-roll": "0"})
        table = app.query_one("#ik-solutions")
        assert table.row_count == 4
        assert table.get_row_at(0)[0].strip() == "★" and table.get_row_at(0)[1].strip() == "front elbow-up"
        chosen = app.robot.arm.ik(35, 15, 8, 0, 0).solution
        expected = angles_to_counts(app.config, chosen.angles_deg)
        await pilot.click("#ik-move")
        await wait_for(pilot, lambda: all(app.robot.latest.status.counts[m] == n for m, n in expected.items()),
                       what="arm at the IK counts")
        x, y, z = app.robot.latest.pose.position_world_cm
        assert abs(x - 35) < 0.3 and abs(y - 15) < 0.3 and abs(z - 8) < 0.3


async def test_unreachable_ik_target_shows_a_message_and_sends_nothing(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        await pilot.press("f2")
        await set_fields(pilot, app, {"#ik-x": "150"})
        assert "beyond reach" in str(app.query_one("#ik-error").render())
        assert app.query_one("#ik-solutions").row_count == 0
        await pilot.click("#ik-move")
        await pilot.pause(0.3)
        assert sent_moves(app) == []
        await set_fields(pilot, app, {"#ik-x": "x1"})
        assert "'x1' is not a number" in str(app.query_one("#ik-error").render())
