"""Both drivers against the simulated Rhino through rhinosim:// (virtual clock)."""

import threading

import pytest

from rhino.config import MOTOR_LETTERS
from rhino.controller import DeviceLost, LimitRefused, MotorStalled, Stopped, open_controller


def test_move_reaches_the_counts_and_the_true_pose(controller, sim, arm):
    target = {"B": 30, "C": -50, "D": -300, "E": 400, "F": -120}
    controller.move_to(target)
    truth = sim.ground_truth()
    assert controller.read_counts() == {"A": 0, **target}
    for m, n in target.items():
        assert truth.true_counts[m] == pytest.approx(n, abs=1)
    expected = arm.angles(target)
    assert truth.true_angles_deg == pytest.approx(expected, abs=0.2)


def test_jog_moves_one_motor_by_n(controller):
    controller.move_to({"F": 50})
    controller.jog("F", -20)
    controller.jog("D", -7)
    counts = controller.read_counts()
    assert counts["F"] == 30 and counts["D"] == -7


def test_status_json_shape(controller):
    payload = controller.status().to_json()
    assert set(payload) == {"counts", "moving", "stalled", "limit_switches", "error"}
    assert list(payload["counts"]) == list(MOTOR_LETTERS)
    assert payload["limit_switches"] == {m: True for m in MOTOR_LETTERS}  # at hard home
    assert payload["error"] is None and payload["moving"] == [] and payload["stalled"] == []


def test_grip_closes_and_ungrip_opens(controller, sim, config):
    controller.grip()
    assert controller.read_counts()["A"] == config.gripper.closed_counts
    assert sim.ground_truth().gripper_opening_cm == pytest.approx(0.0, abs=0.05)
    controller.ungrip()
    assert sim.ground_truth().gripper_opening_cm == pytest.approx(config.sim.gripper_max_opening_cm, abs=0.05)


def _peg_counts(arm, block, scene, lift_cm=0.0):
    x, y, z = block.position_world_cm
    grip_z = z + scene.block_size_cm + scene.peg_height_cm / 2 + lift_cm
    return arm.counts(arm.ik(x, y, grip_z, 0, 0).solution.angles_deg)


def test_pick_a_block_by_its_peg_and_drop_it_on_another(controller, sim, arm, config):
    blocks = {b.block_id: b for b in sim.ground_truth().blocks}
    single, other = blocks["single1"], blocks["single2"]
    controller.move_to(_peg_counts(arm, single, config.scene, lift_cm=6))
    controller.move_to(_peg_counts(arm, single, config.scene))
    controller.grip()
    assert sim.ground_truth().held_block == "single1"
    controller.move_to(_peg_counts(arm, single, config.scene, lift_cm=8))
    above_other = _peg_counts(arm, other, config.scene, lift_cm=config.scene.block_size_cm + 1)
    controller.move_to(above_other)
    controller.ungrip()
    truth = sim.ground_truth()
    dropped = {b.block_id: b for b in truth.blocks}["single1"]
    assert truth.held_block is None
    assert dropped.position_world_cm[2] == pytest.approx(config.scene.block_size_cm)
    assert dropped.position_world_cm[:2] == pytest.approx(other.position_world_cm[:2], abs=0.2)


def test_a_target_beyond_a_limit_never_reaches_the_wire(controller, sim):
    written = []
    real_write = controller.port.write
    controller.port.write = lambda data: written.append(bytes(data)) or real_write(data)
    with pytest.raises(LimitRefused, match=r"motor E \(shoulder\).*theta2.*\[-35, 135\]"):
        controller.move_to({"E": -400})
    with pytest.raises(LimitRefused, match="gripper"):
        controller.move_to({"A": 80})  # beyond the closed fingers (50)
    with pytest.raises(LimitRefused, match="theta2"):
        controller.jog("E", -300)
    # Only read-back queries went out (the Mark IV guard reads positions): no move, no start.
    assert all(w.startswith(b"PA,") for w in written), written
    assert sim.ground_truth().true_counts == {m: 0 for m in MOTOR_LETTERS}
    assert "nothing sent" in controller.status().error


def test_stop_from_another_thread_halts_every_motor(config):
    from rhino.sim import create_simulator, forget_simulator

    for protocol in ("mark3", "mark4"):
        sim = create_simulator(config, clock="fast")
        c = open_controller(sim.url(protocol), protocol, config)
        # A stop that lands before the move starts is cleared by it; request it mid-move.
        original = c.line.exchange_line if protocol == "mark4" else c.line.exchange_fixed
        calls = {"n": 0}

        def counting(*args, _orig=original, _c=c, calls=calls, **kwargs):
            calls["n"] += 1
            if calls["n"] == 40:
                threading.Thread(target=_c.stop).start()
                threading.Event().wait(0.05)
            return _orig(*args, **kwargs)

        if protocol == "mark4":
            c.line.exchange_line = counting
        else:
            c.line.exchange_fixed = counting
        with pytest.raises(Stopped):
            c.move_to({"F": 600, "E": 600})
        truth = sim.ground_truth()
        assert truth.moving == ()
        assert 0 < truth.true_counts["F"] < 600
        assert c.read_counts()["F"] == pytest.approx(truth.true_counts["F"], abs=1)
        c.close()
        forget_simulator(sim.name)


def test_a_lost_device_is_a_typed_error_and_reconnect_works(sim, protocol, config):
    c = open_controller(sim.url(protocol), protocol, config)
    c.move_to({"F": 40})
    sim.disconnect()
    with pytest.raises(DeviceLost, match="disconnected"):
        c.move_to({"F": 80})
    sim.reconnect()
    c.reconnect()
    assert c.read_counts()["F"] == 40  # Mark IV: the controller's counts; Mark III: the host's
    c.move_to({"F": 0})
    assert sim.ground_truth().true_counts["F"] == 0
    c.close()


def test_move_into_the_table_stalls(controller, sim, arm):
    controller.move_to(arm.counts(arm.ik(30, 11, 5, 0, 0).solution.angles_deg))
    with pytest.raises(MotorStalled) as info:
        controller.move_to(below_the_table_counts(arm))
    truth = sim.ground_truth()
    assert truth.collisions and truth.collisions[-1].obstacle == "the table"
    assert truth.tool_position_world_cm[2] >= -0.01
    assert set(info.value.motors) <= {"D", "E", "C"}
    assert controller.status().stalled == tuple(sorted(info.value.motors))


def test_snapshot_shows_a_move_in_progress_without_the_line(controller):
    seen = []
    name = "exchange_line" if controller.protocol == "mark4" else "exchange_fixed"
    original = getattr(controller.line, name)

    def spying(*args, **kwargs):
        if len(seen) < 200:
            seen.append(controller.snapshot())
        return original(*args, **kwargs)

    setattr(controller.line, name, spying)
    controller.move_to({"F": 300})
    mid = [s for s in seen if "F" in s.moving and 0 < s.counts["F"] < 300]
    assert mid, "a snapshot taken during the move shows F moving part way"
    assert controller.snapshot().moving == () and controller.snapshot().counts["F"] == 300


def below_the_table_counts(arm):
    """Counts for a point 4 cm into the table: `Arm.ik` refuses it, the bare solver does not."""
    from rhino.model.kinematics import ik_solutions

    return arm.counts(ik_solutions(arm.geometry, *arm.world_to_base((30, 11, -4)), 0, 0)[0].angles_deg)


def test_mark4_stop_sends_its_halt_between_two_exchanges_of_a_running_move(config):
    """Issue 25: the e-stop's `MA` does not wait for the move to look at its flag: it goes
    on the line at once (between two of the move's exchanges), from the stopping thread."""
    from rhino.sim import create_simulator, forget_simulator

    sim = create_simulator(config, clock="fast")
    c = open_controller(sim.url("mark4"), "mark4", config)
    sent: list[tuple[str, bytes]] = []
    c.line.on_exchange = lambda command, reply: sent.append((threading.current_thread().name, command))
    original, calls, halted_by_stop = c.line.exchange_line, {"n": 0}, []

    def stop_in_the_middle(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 40:  # mid-move: the move holds the controller's lock
            stopper = threading.Thread(target=c.stop, name="e-stop")
            stopper.start()
            stopper.join(30)  # returns at once: it waits for no move (a hang fails below)
            halted_by_stop.append(("e-stop", b"MA\r") in sent)
        return original(*args, **kwargs)

    c.line.exchange_line = stop_in_the_middle
    with pytest.raises(Stopped, match="every motor halted"):
        c.move_to({"F": 600, "E": 600})
    assert halted_by_stop == [True]
    truth = sim.ground_truth()
    assert truth.moving == ()
    assert 0 < truth.true_counts["F"] < 600
    c.close()
    forget_simulator(sim.name)


def test_mark3_stop_while_a_poll_holds_the_controller_sends_q_at_once_but_never_mid_move(config):
    """Issue 25: an e-stop during a status poll is not lost (Q goes out between two
    exchanges); with steps in flight it is left to the move's own halt, which keeps the
    host's counts exact (a Q would lose the steps still to go)."""
    from rhino.sim import create_simulator, forget_simulator

    sim = create_simulator(config, clock="fast")
    c = open_controller(sim.url("mark3"), "mark3", config)
    sent: list[bytes] = []
    c.line.on_exchange = lambda command, reply: sent.append(command)
    for in_flight, expected in ((False, [b"Q"]), (True, [])):
        sent.clear()
        c.moves_in_flight = in_flight
        with c.lock:  # as a poll on the service's thread holds it
            stopper = threading.Thread(target=c.stop, name="e-stop")
            stopper.start()
            stopper.join(30)
            assert not stopper.is_alive()
            assert [s.strip() for s in sent] == expected
    c.close()
    forget_simulator(sim.name)
