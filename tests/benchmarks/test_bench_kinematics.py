"""FK and IK speed: single calls through the public API, and batched over 10^6.

Goals on the 2-core machine: single FK and IK <= 10 us; batched 10^6 FK and
IK <= 0.5 s each; single IK >= 4x faster than roboticstoolbox's fastest solver
on the same DH table (measured in the same run when the bench extra is there).
"""

import timeit

import numpy as np
import pytest

from rhino.config import load_default_config
from rhino.model.arm import Arm

ARM = Arm(load_default_config())
Q = (10.0, 40.0, -90.0, 30.0, 5.0)
POSE = ARM.fk(Q)
TARGET = (*POSE.position_world_cm, POSE.pitch_deg, POSE.roll_deg)
N_BATCH = 10**6


def _batch_inputs():
    rng = np.random.default_rng(0)
    q = rng.uniform(-170, 170, size=(N_BATCH, 5))
    q[:, 3] = rng.uniform(-85, 265, size=N_BATCH)
    positions, pitch, roll = ARM.fk_batch(q)
    return q, np.column_stack([positions, pitch, roll])


@pytest.fixture(scope="module")
def batch_inputs():
    return _batch_inputs()


SINGLE_GOAL_S = 10e-6
BATCH_GOAL_S = 0.5


def _assert_median_within(benchmark, goal_s: float, report, what: str) -> None:
    """The goal, on the measured median (`make bench`; nothing is measured under --benchmark-disable)."""
    if benchmark.disabled:
        return
    median_s = benchmark.stats.stats.median
    scale, unit = (1e3, "ms") if goal_s >= 1e-3 else (1e6, "us")
    line = f"{what}: median {median_s * scale:.2f} {unit} (goal {goal_s * scale:g} {unit})"
    report(line)
    assert median_s <= goal_s, line


def test_single_fk(benchmark, report):
    pose = benchmark(ARM.fk, Q)
    assert pose.position_world_cm == pytest.approx(POSE.position_world_cm)
    _assert_median_within(benchmark, SINGLE_GOAL_S, report, "single FK")


def test_single_ik(benchmark, report):
    result = benchmark(ARM.ik, *TARGET)
    assert result.solution.angles_deg == pytest.approx(Q)
    _assert_median_within(benchmark, SINGLE_GOAL_S, report, "single IK")


def test_batched_fk_1e6(benchmark, batch_inputs, report):
    q, targets = batch_inputs
    positions, pitch, _ = benchmark.pedantic(ARM.fk_batch, args=(q,), rounds=3, iterations=1)
    # numpy's comparison (pytest.approx walks the 3x10^6 numbers in Python: 9 s)
    np.testing.assert_allclose(positions, targets[:, :3], rtol=1e-6, atol=1e-12)
    _assert_median_within(benchmark, BATCH_GOAL_S, report, "batched FK of 10^6")


def test_batched_ik_1e6(benchmark, batch_inputs, report):
    q, targets = batch_inputs
    angles, ok = benchmark.pedantic(ARM.ik_batch, args=(targets,), rounds=3, iterations=1)
    assert ok.mean() > 0.9
    back, _, _ = ARM.fk_batch(angles[ok])
    assert np.abs(back - targets[ok, :3]).max() < 1e-6
    _assert_median_within(benchmark, BATCH_GOAL_S, report, "batched IK of 10^6")


def _per_call_s(fn, *args, number=2000):
    """Best of 7 timings: the least disturbed by the rest of the machine."""
    return min(timeit.repeat(lambda: fn(*args), number=number, repeat=7)) / number


@pytest.mark.peer
def test_single_ik_against_roboticstoolbox(benchmark, report):
    rtb = pytest.importorskip("roboticstoolbox", reason="bench extra not installed (make bench)")
    from spatialmath import SE3

    cfg = ARM.config
    robot = rtb.DHRobot(
        [
            rtb.RevoluteDH(d=r.d_cm, a=r.a_cm, alpha=np.radians(r.alpha_deg), offset=np.radians(r.theta_offset_deg))
            for r in cfg.dh.rows
        ],
        name="xr4",
    )
    q_rad = np.radians(Q)
    tool = robot.fkine(q_rad)
    assert tool.t + np.array(cfg.base_origin_cm) == pytest.approx(POSE.position_world_cm, abs=1e-9)
    ets = robot.ets()
    tep = tool.A
    # 5 DOF: ask the solvers for position and the approach axis only (mask out yaw).
    mask = np.array([1, 1, 1, 1, 1, 0], dtype=float)
    q0 = np.radians([0, 60, -80, 20, 0])

    def rtb_cpp():
        return ets.ik_LM(tep, q0=q0, mask=mask, ilimit=30, slimit=100)

    def rtb_python():
        return robot.ikine_LM(SE3(tep), q0=q0, mask=mask, ilimit=30, slimit=100)

    sol = benchmark(rtb_cpp)
    assert sol.success
    if benchmark.disabled:
        return
    ours = _per_call_s(ARM.ik, *TARGET, number=20000)
    cpp = _per_call_s(rtb_cpp)
    python = _per_call_s(rtb_python, number=20)
    fkine = _per_call_s(robot.fkine, q_rad, number=200)
    our_fk = _per_call_s(ARM.fk, Q, number=20000)
    report(
        f"ours IK {ours * 1e6:.2f} us | rtb ik_LM (C++) {cpp * 1e6:.1f} us ({cpp / ours:.1f}x) | "
        f"rtb ikine_LM {python * 1e6:.0f} us ({python / ours:.0f}x) | "
        f"ours FK {our_fk * 1e6:.2f} us vs rtb fkine {fkine * 1e6:.1f} us ({fkine / our_fk:.1f}x)"
    )
    assert min(cpp, python) / ours >= 4.0
