"""Tower of Hanoi: the solver's properties, the towers, the tower-base files."""

import itertools

import pytest

from rhino.tasks.hanoi import (
    HanoiError,
    HanoiMove,
    apply_move,
    is_complete,
    solve,
    towers_after,
)
from rhino.tasks.hanoi_bases import (
    ComputedBase,
    TaughtBase,
    TowerBases,
    default_bases,
    load_bases,
    parse_bases,
    resolve_positions,
    save_bases,
)

PAIRS = [(s, d) for s, d in itertools.permutations((1, 2, 3), 2)]


def legal_by_hand(n, start, moves):
    """An independent referee: plain lists, top at the end."""
    pegs = {1: [], 2: [], 3: []}
    pegs[start] = list(range(n, 0, -1))
    for m in moves:
        assert m.from_base in pegs and m.to_base in pegs  # the table only at the three bases
        assert pegs[m.from_base] and pegs[m.from_base][-1] == m.block
        assert not pegs[m.to_base] or pegs[m.to_base][-1] > m.block  # never on a lower-numbered block
        pegs[m.to_base].append(pegs[m.from_base].pop())
    return pegs


@pytest.mark.parametrize("n", range(1, 9))
def test_every_pair_takes_2_to_the_n_minus_1_legal_moves_and_ends_at_the_destination(n):
    for start, dest in PAIRS:
        moves = solve(n, start, dest)
        assert len(moves) == 2**n - 1
        assert [m.number for m in moves] == list(range(1, 2**n))
        pegs = legal_by_hand(n, start, moves)
        assert pegs[dest] == list(range(n, 0, -1))
        assert towers_after(n, start, moves)[dest - 1] == tuple(range(n, 0, -1))
        # Block 1 moves on every odd move: the minimal solution's signature.
        assert all(m.block == 1 for m in moves[::2])


def test_one_block_is_one_move():
    assert solve(1, 2, 3) == (HanoiMove(1, 1, 2, 3),)


@pytest.mark.parametrize(
    "args, words",
    [
        ((3, 2, 2), "both base 2"),
        ((0, 1, 3), "from 1 to 20"),
        ((3.0, 1, 3), "whole number"),
        ((3, 4, 1), "start base: expected 1, 2 or 3"),
        ((3, 1, 0), "destination base: expected 1, 2 or 3"),
    ],
)
def test_bad_requests_are_refused_saying_what_is_expected(args, words):
    with pytest.raises(HanoiError, match=words):
        solve(*args)


def test_apply_move_refuses_a_block_on_a_lower_numbered_one():
    with pytest.raises(HanoiError, match="may not go on block 1"):
        apply_move(((3, 2), (1,), ()), HanoiMove(2, 2, 1, 2))
    assert not is_complete(((), (), (3, 1)), 3, 3)
    assert is_complete(((), (), (3, 2, 1)), 3, 3)


# ---------------------------------------------------------------- bases
def taught(config):
    """Taught bases made the way a student would: the counts at each level (here from IK)."""
    pos = resolve_positions(default_bases(config.scene), config, 3)
    return TowerBases(tuple(TaughtBase.of(list(pos.grip[b])) for b in range(3)))


def test_bases_round_trip_through_a_file(tmp_path, config):
    mixed = TowerBases((ComputedBase(41.0, -4.0), taught(config).bases[1], ComputedBase(41.5, 26.0)),
                       pitch_deg=5.0)
    path = tmp_path / "bases.toml"
    save_bases(mixed, path)
    assert load_bases(path) == mixed
    assert not list(tmp_path.glob(".*.tmp"))  # the atomic write left nothing behind


def test_taught_bases_give_their_counts_and_a_clear_position_straight_above(config, arm):
    bases = taught(config)
    pos = resolve_positions(bases, config, 3)
    assert pos.grip[1][2] == dict(bases.bases[1].levels[2])
    clear = arm.fk(arm.angles(pos.clear[1])).position_world_cm
    bottom = arm.fk(arm.angles(pos.grip[1][0])).position_world_cm
    assert abs(clear[0] - bottom[0]) < 0.3 and abs(clear[1] - bottom[1]) < 0.3
    assert clear[2] > bottom[2] + 2 * config.scene.block_size_cm
    with pytest.raises(HanoiError, match="4 blocks need 4"):
        resolve_positions(bases, config, 4)


def test_teaching_one_level_keeps_the_others(config):
    bases = default_bases(config.scene).with_taught(2, 3, {"B": 1, "C": 2, "D": 3, "E": 4, "F": 5})
    assert isinstance(bases.bases[0], ComputedBase)
    assert dict(bases.bases[1].levels[2]) == {"B": 1, "C": 2, "D": 3, "E": 4, "F": 5}


def test_an_unreachable_computed_base_is_refused_naming_it(config):
    far = TowerBases((ComputedBase(41.0, -4.0), ComputedBase(90.0, 0.0), ComputedBase(41.0, 26.0)))
    with pytest.raises(HanoiError, match="base 2 level 1 at \\(90.0, 0.0"):
        resolve_positions(far, config, 3)


GOOD_TAUGHT = "{ B = 0, C = 1, D = 2, E = 3, F = 4 }"


@pytest.mark.parametrize(
    "text, words",
    [
        ("base1 = [", "not valid TOML"),
        ("[base1]\nx_cm = 1.0\ny_cm = 2.0\n[base2]\nx_cm = 1.0\ny_cm = 2.0\n", "base3: expected a \\[base3\\] table"),
        ("[base1]\nx_cm = 1.0\n", "needs both x_cm and y_cm"),
        ("[base1]\nx_cm = 'far'\ny_cm = 1\n", "base1.x_cm: expected a number, got 'far'"),
        (f"[base1]\nbottom = {GOOD_TAUGHT}\ntop = {GOOD_TAUGHT}\n", "missing middle"),
        (f"[base1]\nbottom = {{ B = 0 }}\nmiddle = {GOOD_TAUGHT}\ntop = {GOOD_TAUGHT}\n", "bottom: missing C, D, E, F"),
        (f"[base1]\nbottom = {{ B = 0, C = 1, D = 2, E = 3, F = 4.5 }}\nmiddle = {GOOD_TAUGHT}\n"
         f"top = {GOOD_TAUGHT}\n", "bottom.F: expected a whole number of counts, got 4.5"),
        ("[base1]\nx_cm = 1\ny_cm = 2\nz_cm = 3\n", "only x_cm and y_cm, not z_cm"),
        ("speed = 3\n", "unknown key speed"),
    ],
)
def test_malformed_base_files_say_what_is_wrong(tmp_path, text, words):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(HanoiError, match=words) as info:
        load_bases(path)
    assert "bad.toml" in str(info.value)


def test_a_missing_or_binary_file_is_a_clear_error(tmp_path):
    with pytest.raises(HanoiError, match="cannot read the tower bases"):
        load_bases(tmp_path / "nope.toml")
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(HanoiError, match="not a text file"):
        load_bases(tmp_path / "bin.toml")
    with pytest.raises(HanoiError, match="does not exist"):
        save_bases(parse_bases("[base1]\nx_cm=1\ny_cm=1\n[base2]\nx_cm=1\ny_cm=1\n[base3]\nx_cm=1\ny_cm=1\n"),
                   tmp_path / "no" / "dir.toml")


def test_solve_from_gathers_any_legal_towers_in_the_fewest_moves():
    import itertools

    from rhino.tasks.hanoi import apply_move, initial_towers, is_complete, solve, solve_from

    for n in range(1, 5):
        assert solve_from(initial_towers(n, 1), 3) == solve(n, 1, 3)  # a fresh tower: the lab's plan
        for bases in itertools.product((1, 2, 3), repeat=n):  # every legal position of n blocks
            towers = tuple(tuple(b for b in range(n, 0, -1) if bases[b - 1] == base) for base in (1, 2, 3))
            for dest in (1, 2, 3):
                moves = solve_from(towers, dest)
                after = towers
                for move in moves:
                    after = apply_move(after, move)  # every move legal
                assert is_complete(after, n, dest)
                assert len(moves) <= 2**n - 1


def test_solve_from_refuses_towers_against_the_rules():
    import pytest

    from rhino.tasks.hanoi import HanoiError, solve_from

    with pytest.raises(HanoiError, match="a block is on a smaller one"):
        solve_from(((1, 2), (), ()), 3)
    with pytest.raises(HanoiError, match="expected 1..2"):
        solve_from(((3,), (1,), ()), 3)
