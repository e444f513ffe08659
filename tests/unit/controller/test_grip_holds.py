"""Issue 26: a grip that closes on a block holds it until an ungrip releases it.

The cause: the simulated fingers stopped at the last integration step before the
peg (0 to 0.8 counts short of it, by where the step boundary fell: by when the
simulator was read), the gripper's hard home stalled the same way short of its
closed counts (leaving motor A's true 0 a count off the host's), and the Mark III
host stops a stalled motor by sending its steps to go back (`A-12`), which in the
simulator backed the fingers off by the fraction of a count, to exactly the
release width (peg + 0.1 cm, one count): held or dropped by floating-point chance.
"""

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rhino.controller import open_controller
from rhino.errors import RhinoError
from rhino.sim import create_simulator, forget_simulator
from rhino.sim.clock import NS_PER_S, VirtualClock
from rhino.sim.robot import SimulatedRhino
from rhino.tasks.hanoi_bases import default_bases, resolve_positions
from rhino.tasks.service import RobotService

TOP_BLOCK = "tower1"  # the default tower's top block, at base 1 level 3
_HANG_S = 120  # only a hang is caught: the virtual clock makes every action quick


@pytest.fixture(scope="module")
def top_block_counts(config):
    """(above, on the peg) counts of the tower's top block, as Hanoi moves to them."""
    p = resolve_positions(default_bases(config.scene), config, 3)
    return p.clear[0], p.grip[0][2]


def test_the_fingers_stop_on_the_peg_however_the_simulator_is_read(config, top_block_counts):
    """Where the grip ends is the peg's width, whatever the step grid the reads made."""
    above, on_peg = top_block_counts
    openings = []
    for read_every_ns in (None, 1_000_000, 1_300_000, 3_700_000):
        body = SimulatedRhino(config, VirtualClock())
        for letter, counts in on_peg.items():
            body.add_relative(letter, counts)
        body.advance_to_ns(20 * NS_PER_S)
        body.add_relative("A", config.gripper.closed_counts)
        t = body.time_ns
        end = t + NS_PER_S
        while read_every_ns and t < end:
            t += read_every_ns
            body.advance_to_ns(t)  # a reader (the app, the camera) splits the steps
        body.advance_to_ns(body.time_ns + 2 * NS_PER_S)
        truth = body.ground_truth()
        assert truth.held_block == TOP_BLOCK
        openings.append(truth.gripper_opening_cm)
    assert openings == [pytest.approx(config.scene.peg_diameter_cm, abs=1e-9)] * len(openings)


def test_hard_home_then_grip_holds_through_the_mark3_stop(config, top_block_counts):
    """The reproduction in small: hard home, grip (`A+50`, then the host's `A-12`), lift: held."""
    sim = create_simulator(config, clock="fast")
    controller = open_controller(sim.url("mark3"), "mark3", config)
    try:
        controller.hard_home()
        truth = sim.ground_truth()
        assert truth.true_counts["A"] == controller.read_counts()["A"] == 0
        above, on_peg = top_block_counts
        controller.move_to(above)
        controller.move_to(on_peg)
        controller.grip()
        assert sim.ground_truth().held_block == TOP_BLOCK
        assert sim.ground_truth().gripper_opening_cm == pytest.approx(config.scene.peg_diameter_cm)
        controller.move_to(above)
        assert sim.ground_truth().held_block == TOP_BLOCK
    finally:
        controller.close()
        forget_simulator(sim.name)


# Before the grip: anything that changes motor A's counts and its true position.
_BEFORE = st.one_of(
    st.just(("hard home",)),
    st.just(("soft home",)),
    st.just(("grip",)),
    st.just(("ungrip",)),
    st.just(("estop",)),
    st.tuples(st.just("jog A"), st.integers(-50, 50)),
)
# While it holds: nothing that opens the gripper (soft home sends A to 0, opening it: a release).
_WHILE_HELD = st.one_of(
    st.just(("lift",)),
    st.just(("descend",)),
    st.just(("grip",)),
    st.just(("estop",)),
    st.tuples(st.just("jog A"), st.integers(1, 12)),
)


def _act(service, action, counts_above, counts_on_peg, config) -> None:
    kind = action[0]
    if kind == "hard home":
        service.hard_home().result(timeout=_HANG_S)
    elif kind == "soft home":
        service.soft_home().result(timeout=_HANG_S)
    elif kind == "grip":
        service.grip().result(timeout=_HANG_S)
    elif kind == "ungrip":
        service.ungrip().result(timeout=_HANG_S)
    elif kind == "estop":
        service.estop()
        service.clear_estop()
    elif kind == "lift":
        service.move_to(counts_above).result(timeout=_HANG_S)
    elif kind == "descend":
        service.move_to(counts_on_peg).result(timeout=_HANG_S)
    elif kind == "jog A":
        g = config.gripper
        now = service.controller.read_counts()[g.motor]
        low, high = sorted((g.open_counts, g.closed_counts))
        counts = max(low, min(high, now + action[1])) - now  # the jog the pendant's limits allow
        if counts:
            try:
                service.jog(g.motor, counts).result(timeout=_HANG_S)
            except RhinoError:
                pass  # a Mark IV refuses a jog of its gripper port: the state stays as it was


@given(
    protocol=st.sampled_from(["mark3", "mark4"]),
    before=st.lists(_BEFORE, max_size=5),
    while_held=st.lists(_WHILE_HELD, max_size=4),
)
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_a_grip_on_a_block_holds_until_an_ungrip(config, top_block_counts, protocol, before, while_held):
    above, on_peg = top_block_counts
    sim = create_simulator(config, clock="fast")
    service = RobotService(open_controller(sim.url(protocol), protocol, config), config, poll_s=0.05)
    service.start()
    try:
        for action in before:
            _act(service, action, above, on_peg, config)
        service.ungrip().result(timeout=_HANG_S)  # as a Hanoi run and a pick open first
        service.move_to(above).result(timeout=_HANG_S)
        service.move_to(on_peg).result(timeout=_HANG_S)
        service.grip().result(timeout=_HANG_S)
        truth = sim.ground_truth()
        assert truth.held_block == TOP_BLOCK, f"{before}: the grip closed on nothing"
        for action in while_held:
            _act(service, action, above, on_peg, config)
            assert sim.ground_truth().held_block == TOP_BLOCK, f"{before}, then {action}: let go"
        service.ungrip().result(timeout=_HANG_S)
        truth = sim.ground_truth()
        assert truth.held_block is None
        assert not any(b.held for b in truth.blocks)
    finally:
        service.close()
        forget_simulator(sim.name)
