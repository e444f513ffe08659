"""Lab 1, step 7: a collision leaves counts and true angles apart; soft home keeps it, hard home clears it."""

import pytest


def test_table_collision_then_soft_home_then_hard_home(controller, sim, arm):
    from rhino.controller import MotorStalled

    controller.move_to(arm.counts(arm.ik(30, 11, 5, 0, 0).solution.angles_deg))
    with pytest.raises(MotorStalled):
        controller.move_to(below_the_table_counts(arm))
    assert max(abs(v) for v in sim.ground_truth().slip_counts.values()) >= 20

    controller.soft_home()
    truth = sim.ground_truth()
    assert controller.read_counts() == {m: 0 for m in "ABCDEF"}
    offset = {m: truth.true_counts[m] for m in "BCDEF"}
    assert max(abs(v) for v in offset.values()) >= 20, "soft home must not be the true home"
    home_tool = arm.fk(arm.config.home_deg).position_world_cm
    assert truth.tool_position_world_cm != pytest.approx(home_tool, abs=0.5)

    controller.hard_home()
    truth = sim.ground_truth()
    assert controller.read_counts() == {m: 0 for m in "ABCDEF"}
    assert all(abs(truth.true_counts[m]) <= 1 for m in "ABCDEF")
    assert truth.true_angles_deg == pytest.approx(arm.config.home_deg, abs=0.2)
    assert all(truth.limit_switch_closed.values())
    assert controller.status().stalled == ()


def test_hard_home_from_an_unknown_pose(controller, sim):
    controller.move_to({"F": 200, "E": 300, "D": -250, "B": 40})
    controller.hard_home()
    truth = sim.ground_truth()
    assert all(abs(truth.true_counts[m]) <= 1 for m in "ABCDEF")
    assert controller.read_counts() == {m: 0 for m in "ABCDEF"}


def test_mark3_hard_home_gives_up_within_the_joints_travel(sim, config):
    from rhino.controller import ControllerError, open_controller

    c = open_controller(sim.url("mark3"), "mark3", config)
    f = sim.rhino.motors["F"]
    f.encoder = f.true = 2000.0  # further from where the host believes it is (0) than F can travel
    excursions = []
    original = sim.rhino.add_relative

    def watch(letter, counts):
        original(letter, counts)
        if letter == "F":
            excursions.append(abs(sim.rhino.motors["F"].target - 2000.0))

    sim.rhino.add_relative = watch
    with pytest.raises(ControllerError, match="limit switch of motor F was not found"):
        c.hard_home()
    span = 320 * config.motors["F"].counts_per_deg
    assert max(excursions) <= span
    c.close()


def below_the_table_counts(arm):
    """Counts for a point 4 cm into the table: `Arm.ik` refuses it, the bare solver does not."""
    from rhino.model.kinematics import ik_solutions

    return arm.counts(ik_solutions(arm.geometry, *arm.world_to_base((30, 11, -4)), 0, 0)[0].angles_deg)
