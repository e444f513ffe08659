"""The optional [controller], [sim] and [scene] sections: defaults, and errors naming file and key."""

import pytest

from rhino.config import default_config_text, parse_config
from rhino.config.sections import ControllerConfig, SceneConfig, SimConfig
from rhino.errors import ConfigError


def _without_sections(text):
    for name in ("[controller]", "[sim]", "[scene]"):
        text = text.split("\n" + name)[0] if name in text else text
    return text


def test_an_older_file_without_the_sections_gets_the_defaults():
    cfg = parse_config(_without_sections(default_config_text()), "old.toml")
    assert cfg.controller == ControllerConfig()
    assert cfg.sim == SimConfig()
    assert cfg.scene == SceneConfig()


def test_shipped_file_sets_the_mark4_scale_and_three_bases(config):
    assert config.controller.mark4_count_scale == 4
    assert len(config.scene.tower_bases_world_cm) == 3


@pytest.mark.parametrize(
    "section, line, message",
    [
        ("controller", 'mark4_count_scale = "abc"', 'xr4.toml: controller.mark4_count_scale: expected a whole number, got "abc"'),
        ("controller", "reply_timeout_s = -1", "xr4.toml: controller.reply_timeout_s: expected a time greater than 0 and at most 60 s, got -1"),
        ("sim", 'slip_counts = "x"', 'xr4.toml: sim.slip_counts: expected a count greater than 0 and at most 1000000 counts, got "x"'),
        ("scene", "tower_bases_world_cm = [[1, 2]]", "xr4.toml: scene.tower_bases_world_cm: expected a list of 3 [x, y] pairs"),
        ("scene", "tower_start_base = 4", "xr4.toml: scene.tower_start_base: expected 1, 2 or 3, got 4"),
        ("scene", "tower_block_count = 0", "xr4.toml: scene.tower_block_count: expected a whole number from 1 to 20, got 0"),
        ("scene", "peg_diameter_cm = 9.0", "xr4.toml: scene.peg_diameter_cm: expected a number smaller than scene.block_size_cm"),
    ],
)
def test_bad_values_name_file_and_key(section, line, message):
    text = _without_sections(default_config_text()) + f"\n[{section}]\n{line}\n"
    with pytest.raises(ConfigError) as info:
        parse_config(text, "xr4.toml")
    assert str(info.value).startswith(message)


def test_a_section_that_is_not_a_table():
    text = 'sim = "fast"\n' + _without_sections(default_config_text())
    with pytest.raises(ConfigError, match='xr4.toml: sim: expected a table, got "fast"'):
        parse_config(text, "xr4.toml")


def test_the_tower_has_as_many_blocks_as_the_scene_says():
    from rhino.sim.world import World

    cfg = parse_config(_without_sections(default_config_text()) + "\n[scene]\ntower_block_count = 5\n", "x.toml")
    tower = World.from_scene(cfg.scene).tower_blocks()
    assert [(b.lab_number, round(b.position_world_cm[2], 1)) for b in tower] == [
        (1, 15.2), (2, 11.4), (3, 7.6), (4, 3.8), (5, 0.0)]
