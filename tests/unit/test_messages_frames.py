"""Bus message helpers for the controller and simulator side, and the /tf frames."""

from types import SimpleNamespace as NS

import numpy as np
import pytest

from rhino.model.dh import chain_transforms
from rhino.model.frames import link_frames, rotation_to_quaternion_xyzw, tool_pose
from rhino.topics.messages import EncoderState, JointStates, SimWorld


def test_encoder_state_from_a_controller_status():
    status = NS(
        counts={"A": 5, "B": 0, "C": 10, "D": -20, "E": 30, "F": 40},
        moving=("E", "F"), stalled=("D",), limit_switches={"B": True, "F": False}, error="D stalled",
    )
    state = EncoderState.from_status(status)
    assert [m.letter for m in state.motors] == list("ABCDEF")
    assert state.motor("D").stalled and not state.motor("E").stalled
    assert state.motor("E").moving and state.motor("F").moving and not state.motor("A").moving
    assert state.motor("B").limit_switch_closed and not state.motor("F").limit_switch_closed
    assert state.motor("C").counts == 10 and state.error == "D stalled"
    with pytest.raises(KeyError, match="no motor 'G'"):
        state.motor("G")


def test_sim_world_from_ground_truth():
    truth = NS(
        true_angles_deg=(1, 2, 3, 4, 5), tool_position_world_cm=(30, 0, 5), pitch_deg=10, roll_deg=20,
        gripper_opening_cm=1.5, held_block=None,
        blocks=(NS(block_id="b1", position_world_cm=(30, 1, 2), colour="red", size_cm=4, held=False),),
        collisions=(NS(motor="D", obstacle="table"),), violations=(NS(message="rule 1 broken"),),
    )
    world = SimWorld.from_truth(truth)
    assert world.true_angles_deg == (1.0, 2.0, 3.0, 4.0, 5.0) and world.held_block == ""
    assert world.blocks[0].position_cm == (30.0, 1.0, 2.0) and world.blocks[0].size_cm == 4.0
    assert world.collisions == ("motor D hit table",) and world.violations == ("rule 1 broken",)


def test_joint_states_lengths_must_match():
    with pytest.raises(ValueError):
        JointStates.from_angles_deg([1, 2, 3])


def quat_to_matrix(q):
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


@pytest.mark.parametrize("angles", [[0, 90, -90, 0, 0], [10, 45, -30, 60, 90], [-150, 120, 140, -100, 300]])
def test_frames_compose_to_the_dh_chain(config, angles):
    tf = link_frames(config, angles)
    chain = chain_transforms(config.dh, angles)
    total = np.eye(4)
    for i, t in enumerate(tf.transforms[1:]):
        step = np.eye(4)
        step[:3, :3] = quat_to_matrix(t.rotation_xyzw)
        step[:3, 3] = t.translation_cm
        total = total @ step
        assert total == pytest.approx(chain[i], abs=1e-9)


def test_tool_pose_is_the_world_pose_of_the_last_frame(arm, config):
    angles = [10, 45, -30, 60, 90]
    fk = arm.fk(angles)
    pose = tool_pose(config, angles, fk.pitch_deg, fk.roll_deg)
    assert pose.position_cm == pytest.approx(fk.position_world_cm, abs=1e-9)
    assert quat_to_matrix(pose.rotation_xyzw) == pytest.approx(chain_transforms(config.dh, angles)[-1][:3, :3], abs=1e-9)
    assert pose.frame == "world" and pose.pitch_deg == fk.pitch_deg


def test_quaternion_of_a_half_turn_is_well_defined():
    q = rotation_to_quaternion_xyzw([[-1, 0, 0], [0, -1, 0], [0, 0, 1]])
    assert q == pytest.approx((0.0, 0.0, 1.0, 0.0))
    assert sum(v * v for v in q) == pytest.approx(1.0)


def test_publish_robot_state_puts_one_snapshot_on_every_robot_topic(config, arm):
    from rhino.topics.bus import Bus
    from rhino.topics.robot_state import publish_robot_state

    angles = (10.0, 45.0, -30.0, 60.0, 90.0)
    fk = arm.fk(angles)
    status = NS(counts={m: i for i, m in enumerate("ABCDEF")}, moving=("F",), stalled=(),
                limit_switches={}, error=None)
    truth = NS(true_angles_deg=angles, tool_position_world_cm=fk.position_world_cm, pitch_deg=fk.pitch_deg,
               roll_deg=fk.roll_deg, gripper_opening_cm=2.0, held_block="b1", blocks=(), collisions=(),
               violations=())
    bus = Bus(clock_ns=lambda: 77)
    envs = publish_robot_state(bus, config, NS(status=status, angles_deg=angles, pose=fk, truth=truth))
    by_topic = {e.topic: e for e in envs}
    assert set(by_topic) == {"/rhino/encoders", "/robot/joint_states", "/tf", "/robot/tool_pose", "/sim/world",
                            "/sim/scene"}
    assert {e.log_time_ns for e in envs} == {77}
    assert by_topic["/rhino/encoders"].message.motor("F").moving
    assert by_topic["/robot/joint_states"].message.angles_deg == angles
    assert by_topic["/robot/tool_pose"].message.position_cm == pytest.approx(fk.position_world_cm)
    assert by_topic["/sim/world"].message.held_block == "b1"
    envs = publish_robot_state(bus, config, NS(status=status, angles_deg=angles, pose=None, truth=None), 5)
    assert [e.topic for e in envs] == ["/rhino/encoders", "/robot/joint_states", "/tf"]
