"""1% corrupted bytes on the line: no wrong motion, and every fault is reported."""

import pytest

from rhino.controller import ControllerError, open_controller


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_one_percent_corruption_moves_right_or_reports(sim, protocol, config, seed):
    c = open_controller(sim.url(protocol), protocol, config)
    sim.inject_faults(corrupt_fraction=0.01, seed=seed)
    plan = [{"F": 150, "E": 200}, {"D": -180, "B": 60}, {"F": -90, "C": 40}, {"E": 120, "D": -60}]
    reported = 0
    for target in plan:
        before_faults = len(c.fault_log)
        try:
            c.move_to(target)
        except ControllerError:
            reported += 1
            # A refused chunk is never re-sent: the arm is where the host says it is.
            truth = sim.ground_truth()
            counts = c.read_counts()
            for m in "BCDEF":
                assert truth.true_counts[m] == pytest.approx(counts[m], abs=2)
            continue
        truth = sim.ground_truth()
        for m, n in target.items():
            assert truth.true_counts[m] == pytest.approx(n, abs=1), f"{m} moved wrongly"
        reported += len(c.fault_log) - before_faults
    injected = sim.faults.injected
    assert len(injected) >= 5, "the test must actually inject faults"
    # Every fault is reported. Faults within one recovery (a resync waits a reply
    # timeout, 0.5 s) spoil the same exchange, so they count once.
    times = [f.time_ns for f in injected]
    episodes = sum(1 for i, t in enumerate(times) if i == 0 or t - times[i - 1] > 600_000_000)
    assert len(c.fault_log) >= episodes
    c.close()


def test_delayed_replies_are_timeouts_and_queries_recover(sim, protocol, config):
    c = open_controller(sim.url(protocol), protocol, config)
    sim.inject_faults(delay_fraction=0.05, delay_s=0.8, direction="to_host", seed=4)
    c.move_to({"F": 120})
    assert sim.ground_truth().true_counts["F"] == pytest.approx(120, abs=1)
    assert any("raw bytes so far" in f for f in c.fault_log)
    c.close()
