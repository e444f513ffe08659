"""`/sim/scene` (issue 16): the table and blocks as a foxglove.SceneUpdate, published when they change."""

import json
from types import SimpleNamespace as NS

import jsonschema
import numpy as np
import pytest

from recordings.codec import decode, encode
from recordings.schemas import SCHEMAS
from rhino.config import load_default_config
from rhino.model.dh import tool_transform
from rhino.sim.world import World
from rhino.topics.bus import SIM_SCENE, Bus
from rhino.topics.messages import SimBlock, SimWorld
from rhino.topics.robot_state import publish_robot_state, sim_scene
from vision.sim_view import colour_bgr

ANGLES = (0.0, 90.0, -90.0, 0.0, 0.0)


def _truth(blocks, angles=ANGLES):
    return NS(true_angles_deg=angles, tool_position_world_cm=(30.0, 11.0, 10.0), pitch_deg=0.0, roll_deg=0.0,
              gripper_opening_cm=2.0, held_block="", collisions=(), violations=(),
              blocks=tuple(NS(block_id=b.block_id, position_world_cm=b.position_cm, colour=b.colour,
                              size_cm=b.size_cm, held=b.held) for b in blocks))


def _publish(bus, config, blocks, angles=ANGLES):
    status = NS(counts={m: 0 for m in "ABCDEF"}, moving=(), stalled=(), limit_switches={}, error=None)
    envs = publish_robot_state(bus, config, NS(status=status, angles_deg=angles, pose=None, truth=_truth(blocks, angles)))
    return [e for e in envs if e.topic == SIM_SCENE]


def test_the_scene_update_validates_and_lists_the_table_and_every_block():
    config = load_default_config()
    world = World.from_scene(config.scene)
    sim_blocks = tuple(SimBlock(b.block_id, b.position_world_cm, b.colour, b.size_cm) for b in world.snapshot())
    scene = sim_scene(config, SimWorld(ANGLES, (0, 0, 0), 0, 0, blocks=sim_blocks))
    data = json.loads(encode("foxglove.SceneUpdate", scene, 1_000_000_000))
    jsonschema.validate(data, SCHEMAS["foxglove.SceneUpdate"])
    assert data["deletions"] == [{"timestamp": {"sec": 1, "nsec": 0}, "type": 1, "id": ""}]
    by_id = {e["id"]: e for e in data["entities"]}
    assert set(by_id) == {"table"} | {b.block_id for b in sim_blocks}
    for b in sim_blocks:
        e = by_id[b.block_id]
        (cube,) = e["cubes"]
        assert e["frame_id"] == "world" and cube["size"]["x"] == pytest.approx(b.size_cm / 100)
        assert cube["pose"]["position"]["z"] == pytest.approx((b.position_cm[2] + b.size_cm / 2) / 100)
        blue, green, red = colour_bgr(b.colour)
        assert (cube["color"]["r"], cube["color"]["g"], cube["color"]["b"]) == pytest.approx(
            (red / 255, green / 255, blue / 255))
    table = by_id["table"]["cubes"][0]
    assert table["size"]["z"] < 0.02 and table["pose"]["position"]["z"] < 0  # a thin slab under the blocks
    back = decode("foxglove.SceneUpdate", json.dumps(data).encode())
    assert [(b.block_id, b.colour, b.frame) for b in back.blocks] == [(b.block_id, b.colour, "world") for b in sim_blocks]


def test_published_first_then_only_when_a_block_moves_or_is_picked():
    config, bus = load_default_config(), Bus(clock_ns=lambda: 5)
    red = SimBlock("red", (30.0, 0.0, 0.0), "red", 3.8)
    assert len(_publish(bus, config, [red])) == 1
    assert _publish(bus, config, [red], angles=(10.0, 80.0, -70.0, 5.0, 30.0)) == []  # the arm moved: no update
    moved = SimBlock("red", (32.0, 0.0, 0.0), "red", 3.8)
    assert len(_publish(bus, config, [moved])) == 1
    held = SimBlock("red", (33.0, 1.0, 2.0), "red", 3.8, held=True)
    (env,) = _publish(bus, config, [held])
    (block,) = env.message.blocks
    assert block.frame == "link5"
    # The cube's centre in the tool frame is where the block is in the world.
    tool = tool_transform(config.dh, ANGLES)
    world_centre = tool[:3, :3] @ block.centre_cm + tool[:3, 3] + config.base_origin_cm
    assert world_centre == pytest.approx(np.array([33.0, 1.0, 2.0 + 1.9]))
    carried = SimBlock("red", (20.0, 9.0, 12.0), "red", 3.8, held=True)
    assert _publish(bus, config, [carried], angles=(20.0, 70.0, -60.0, 0.0, 0.0)) == []  # carried: no update
    assert len(_publish(bus, config, [SimBlock("red", (20.0, 9.0, 0.0), "red", 3.8)])) == 1  # set down
