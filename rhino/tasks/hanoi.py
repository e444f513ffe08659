"""The Tower of Hanoi (lab 2): the solver, the plan as legal moves, the towers.

Blocks are numbered as the lab does: 1 on top of the starting tower, n at
the bottom. Bases are numbered 1, 2, 3. A tower is listed bottom to top.
Two rules (manual, section 2.4): blocks touch the table only at the three
bases, and no block goes on a lower-numbered one.

Worked example: two blocks from base 1 to base 3 take three moves.

>>> [m.describe() for m in solve(2, 1, 3)]
['move 1: block 1 from base 1 to base 2', 'move 2: block 2 from base 1 to base 3', 'move 3: block 1 from base 2 to base 3']
>>> towers_after(2, 1, solve(2, 1, 3))
((), (), (2, 1))
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TypeVar

from rhino.errors import RhinoError
from rhino.numbers import MAX_BLOCKS

BASES = (1, 2, 3)
# 2^20 - 1 moves is already days of robot time; more is surely a typo.

T = TypeVar("T")
Towers = tuple[tuple[int, ...], tuple[int, ...], tuple[int, ...]]


class HanoiError(RhinoError):
    """A Tower of Hanoi request or file that cannot be used, or a move that breaks a rule."""


@dataclass(frozen=True)
class HanoiMove:
    """One move of the plan: `number` is 1-based, `block` the lab's number."""

    number: int
    block: int
    from_base: int
    to_base: int

    def describe(self) -> str:
        return f"move {self.number}: block {self.block} from base {self.from_base} to base {self.to_base}"


def check_request(block_count: int, start_base: int, destination_base: int) -> None:
    """Refuse what the solver cannot do, saying what is expected.

    >>> check_request(3, 2, 2)
    Traceback (most recent call last):
    ...
    rhino.tasks.hanoi.HanoiError: the start and the destination are both base 2: choose two different bases
    """
    if isinstance(block_count, bool) or not isinstance(block_count, int) or not 1 <= block_count <= MAX_BLOCKS:
        raise HanoiError(f"blocks: expected a whole number from 1 to {MAX_BLOCKS}, got {block_count!r}")
    for what, base in (("start", start_base), ("destination", destination_base)):
        if base not in BASES:
            raise HanoiError(f"{what} base: expected 1, 2 or 3, got {base!r}")
    if start_base == destination_base:
        raise HanoiError(
            f"the start and the destination are both base {start_base}: choose two different bases"
        )


def solve(block_count: int, start_base: int, destination_base: int) -> tuple[HanoiMove, ...]:
    """The 2^n - 1 moves that carry an n-block tower from `start_base` to `destination_base`.

    Iterative (no recursion limit): block 1 moves every other turn, always the
    same way round; in between, the only legal move not involving block 1.

    >>> len(solve(5, 3, 1))
    31
    """
    check_request(block_count, start_base, destination_base)
    spare = 6 - start_base - destination_base
    # With an even count, block 1 cycles start -> spare -> destination; odd: start -> destination.
    cycle = (start_base, spare, destination_base) if block_count % 2 == 0 else (
        start_base, destination_base, spare)
    pegs: dict[int, list[int]] = {b: [] for b in BASES}
    pegs[start_base] = list(range(block_count, 0, -1))
    moves: list[HanoiMove] = []
    small_at = 0
    total = 2**block_count - 1
    while len(moves) < total:
        if len(moves) % 2 == 0:
            src, dst = cycle[small_at], cycle[(small_at + 1) % 3]
            small_at = (small_at + 1) % 3
        else:
            a, b = (base for base in BASES if base != cycle[small_at])
            top_a = pegs[a][-1] if pegs[a] else math.inf
            top_b = pegs[b][-1] if pegs[b] else math.inf
            src, dst = (a, b) if top_a < top_b else (b, a)
        block = pegs[src].pop()
        pegs[dst].append(block)
        moves.append(HanoiMove(len(moves) + 1, block, src, dst))
    return tuple(moves)


def solve_from(towers: Towers, destination_base: int) -> tuple[HanoiMove, ...]:
    """The fewest legal moves that gather the towers as they stand onto `destination_base`.

    For a run that starts where a stopped one left the blocks: the largest
    block not yet home goes to the destination once everything smaller sits on
    the spare base (the standard recursion, from any legal position). Towers
    against the rules (a block on a smaller one) raise HanoiError.

    >>> [m.describe() for m in solve_from(((2,), (1,), ()), 3)]
    ['move 1: block 2 from base 1 to base 3', 'move 2: block 1 from base 2 to base 3']
    >>> solve_from(((), (), (2, 1)), 3)
    ()
    """
    if destination_base not in BASES:
        raise HanoiError(f"destination base: expected 1, 2 or 3, got {destination_base!r}")
    where: dict[int, int] = {}
    for base, tower in zip(BASES, towers, strict=True):
        if list(tower) != sorted(tower, reverse=True):
            raise HanoiError(f"base {base} holds {list(tower)}: a block is on a smaller one, "
                             "which no legal move undoes")
        where.update(dict.fromkeys(tower, base))
    block_count = len(where)
    if sorted(where) != list(range(1, block_count + 1)):
        raise HanoiError(f"the towers hold blocks {sorted(where)}: expected 1..{block_count}")
    plan: list[tuple[int, int, int]] = []

    def gather(block: int, target: int) -> None:
        """Blocks 1..block onto `target`: blocks already home are skipped (depth <= block count)."""
        for k in range(block, 0, -1):
            if where[k] != target:
                spare = 6 - where[k] - target
                gather(k - 1, spare)
                plan.append((k, where[k], target))
                where[k] = target
                gather(k - 1, target)
                return

    gather(block_count, destination_base)
    return tuple(HanoiMove(i, block, src, dst) for i, (block, src, dst) in enumerate(plan, start=1))


def three(items: Sequence[T]) -> tuple[T, T, T]:
    """One thing per base, as a tuple of exactly three (ValueError for any other count).

    >>> three([(), (2, 1), ()])
    ((), (2, 1), ())
    """
    first, second, third = items
    return first, second, third


def initial_towers(block_count: int, start_base: int) -> Towers:
    """The tower at its start, bottom to top: n .. 1."""
    towers: list[tuple[int, ...]] = [(), (), ()]
    towers[start_base - 1] = tuple(range(block_count, 0, -1))
    return three(towers)


def apply_move(towers: Towers, move: HanoiMove) -> Towers:
    """The towers after one move; a move against the rules raises HanoiError saying which rule.

    >>> apply_move(((2, 1), (), ()), HanoiMove(1, 2, 1, 2))
    Traceback (most recent call last):
    ...
    rhino.tasks.hanoi.HanoiError: move 1: block 2 is not on top of base 1 (the top block there is 1)
    """
    if move.from_base not in BASES or move.to_base not in BASES:
        raise HanoiError(f"move {move.number}: blocks may touch the table only at bases 1, 2 and 3")
    src = towers[move.from_base - 1]
    dst = towers[move.to_base - 1]
    if not src or src[-1] != move.block:
        top = f"the top block there is {src[-1]}" if src else "it is empty"
        raise HanoiError(f"move {move.number}: block {move.block} is not on top of base {move.from_base} ({top})")
    if dst and dst[-1] < move.block:
        raise HanoiError(
            f"move {move.number}: block {move.block} may not go on block {dst[-1]} "
            "(no block on a lower-numbered one)"
        )
    out = list(towers)
    out[move.from_base - 1] = src[:-1]
    out[move.to_base - 1] = (*dst, move.block)
    return three(out)


def towers_after(block_count: int, start_base: int, moves: Iterable[HanoiMove]) -> Towers:
    """The towers as they stand after `moves` (checked one by one)."""
    towers = initial_towers(block_count, start_base)
    for move in moves:
        towers = apply_move(towers, move)
    return towers


def is_complete(towers: Towers, block_count: int, destination_base: int) -> bool:
    """The whole tower stands at the destination, n at the bottom, 1 on top."""
    return towers[destination_base - 1] == tuple(range(block_count, 0, -1)) and sum(map(len, towers)) == block_count


def towers_from_blocks(
    blocks: Sequence, bases_world_cm: Sequence[tuple[float, float]], tolerance_cm: float
) -> tuple[Towers, tuple[int, ...]]:
    """The towers the simulator's world shows, and the tower blocks at no base (held or astray).

    `blocks` are `rhino.sim.BlockState`-like: `lab_number`, `held`, `position_world_cm`.

    >>> from types import SimpleNamespace as B
    >>> blocks = [B(lab_number=1, held=False, position_world_cm=(0, 5, 3.8)),
    ...           B(lab_number=2, held=False, position_world_cm=(0, 5, 0.0)),
    ...           B(lab_number=3, held=True, position_world_cm=(9, 9, 9.0))]
    >>> towers_from_blocks(blocks, [(0, 0), (0, 5), (0, 10)], 1.5)
    (((), (2, 1), ()), (3,))
    """
    stacks: list[list[tuple[float, int]]] = [[], [], []]
    astray: list[int] = []
    for b in blocks:
        if b.lab_number is None:
            continue
        x, y, z = b.position_world_cm
        distances = [math.hypot(x - bx, y - by) for bx, by in bases_world_cm]
        nearest = min(range(3), key=distances.__getitem__)
        if b.held or distances[nearest] > tolerance_cm:
            astray.append(b.lab_number)
        else:
            stacks[nearest].append((z, b.lab_number))
    towers = three([tuple(n for _, n in sorted(s)) for s in stacks])
    return towers, tuple(sorted(astray))
