"""Issue 26: for a given sequence of commands and their times, the simulated world is the same
however often, and whenever, the simulator is read.

Each case runs one random script (jogs of several motors, into the tower and the table too,
moves to a block's peg and above it, grips, ungrips, hard and soft homes, stops) twice on
fresh simulators with virtual clocks, each time with its own pattern of reads in between
(none, dense, random: positions, steps to go, switches, the ground truth, the line), and
compares the ground truth at the same checkpoint times. Seeded: a failure prints its seed,
and `DETERMINISM_SEED=<seed>` reruns just that one. No wall clock anywhere.
"""

import os
import random

import pytest

from rhino.sim.clock import NS_PER_S, VirtualClock
from rhino.sim.faults import FaultInjector
from rhino.sim.link import SimLink
from rhino.sim.robot import SimulatedRhino
from rhino.tasks.hanoi_bases import default_bases, resolve_positions

SEEDS = [int(os.environ["DETERMINISM_SEED"])] if "DETERMINISM_SEED" in os.environ else list(range(12))
LINK_SEEDS = SEEDS[:4]
ARM = ("B", "C", "D", "E", "F")
READS = ("none", "dense", "random")


@pytest.fixture(scope="module")
def places(config):
    """Counts above the tower's top block, on its peg, inside the tower, and above base 2."""
    p = resolve_positions(default_bases(config.scene), config, 3)
    return {"above": p.clear[0], "peg": p.grip[0][2], "inside": p.grip[0][1], "away": p.clear[1]}


def _script(rng: random.Random, places: dict, config) -> list[tuple[int, tuple]]:
    """(time ns, action) in time order: the same commands at the same times for every read pattern."""
    g = config.gripper
    actions: list[tuple] = []
    for _ in range(rng.randint(6, 14)):
        kind = rng.choice(["pick"] * 4 + ["jog", "jog", "grip", "ungrip", "hard home", "soft home", "stop", "to"])
        if kind == "pick":  # to the peg (or a little off it, into the block), grip, lift
            peg = {m: c + rng.choice([0, 0, rng.randint(-30, 30)]) for m, c in places["peg"].items()}
            actions += [("open", g.open_counts), ("to", places["above"]), ("to", peg), ("close", g.closed_counts),
                        ("to", places[rng.choice(["above", "away", "inside"])])]
        elif kind == "jog":
            for m in rng.sample(ARM, rng.randint(1, 3)):
                actions.append(("jog", m, rng.randint(-250, 250)))
        elif kind == "grip":
            actions.append(("close", g.closed_counts))
        elif kind == "ungrip":
            actions.append(("open", g.open_counts))
        elif kind == "to":
            actions.append(("to", places[rng.choice(list(places))]))
        else:
            actions.append((kind, rng.random() < 0.5))
    t_ns, out = rng.randint(0, NS_PER_S // 10), []
    for action in actions:
        out.append((t_ns, action))
        # Random gaps off the grid: some moves finish, some are cut short by the next command.
        t_ns += rng.choice([rng.randint(0, 20_000_000), rng.randint(0, 3 * NS_PER_S), rng.randint(3, 8) * NS_PER_S
                            + rng.randint(0, NS_PER_S)])
    return out


def _act(body: SimulatedRhino, action: tuple) -> None:
    kind = action[0]
    if kind == "to":
        for m, counts in action[1].items():
            body.set_target(m, counts)
        body.start(tuple(action[1]))
    elif kind == "jog":
        body.add_relative(action[1], action[2])
    elif kind in ("open", "close"):
        letter = body.config.gripper.motor
        body.set_target(letter, action[1])
        body.start((letter,))
    elif kind == "hard home":
        body.begin_hard_home(gripper=action[1])
    elif kind == "soft home":
        body.soft_home()
    elif kind == "stop":
        body.stop()


def _read_times(rng: random.Random, pattern: str, end_ns: int) -> list[int]:
    if pattern == "dense":  # a poll every 0.1 to 5 ms, as a busy host and camera would
        times, t = [], 0
        while t < end_ns:
            t += rng.randint(100_000, 5_000_000)
            times.append(t)
        return times
    if pattern == "random":
        return sorted(rng.randint(0, end_ns) for _ in range(rng.randint(50, 400)))
    return []


def _read(body: SimulatedRhino, rng: random.Random) -> None:
    """Any of the body's reads, of any motor: none may change the world."""
    letter = rng.choice("ABCDEFGH")
    rng.choice([body.position, body.steps_to_go, body.is_moving, body.switch_closed])(letter)
    if rng.random() < 0.3:
        body.ground_truth()


def _run(config, script, checkpoints, pattern: str, reads_seed: int, act, read, make):
    """Play `script` on a fresh body; the ground truth at each checkpoint (and the end)."""
    clock = VirtualClock()
    body, extra = make(config, clock)
    rng = random.Random(reads_seed)
    end_ns = checkpoints[-1]
    # Commands first at a shared time, then the checkpoint, then the pattern's reads (order 0, 1, 2).
    events = [(t, 0, i) for i, (t, _) in enumerate(script)] + [(t, 1, i) for i, t in enumerate(checkpoints)]
    events += [(t, 2, 0) for t in _read_times(rng, pattern, end_ns)]
    truths = []
    for t_ns, kind, i in sorted(events):
        clock.wait_until_ns(t_ns)
        if kind == 0:
            act(body, extra, script[i][1])
        elif kind == 1:
            truths.append(body.ground_truth())
        else:
            read(body, extra, rng)
    return truths, extra


def _checkpoints(rng: random.Random, script) -> list[int]:
    end_ns = script[-1][0] + 15 * NS_PER_S  # long enough for a hard home to end
    return sorted({*range(0, end_ns, NS_PER_S // 4), *(rng.randint(0, end_ns) for _ in range(40)), end_ns})


def _same_worlds(seed: int, runs: dict[str, list]) -> None:
    base_pattern, base = next(iter(runs.items()))
    for pattern, truths in runs.items():
        for a, b in zip(base, truths, strict=True):
            assert a == b, (f"seed {seed}: at {a.time_ns / 1e9:.3f} s the world read '{pattern}' differs from "
                            f"the world read '{base_pattern}' (rerun with DETERMINISM_SEED={seed})")


@pytest.mark.parametrize("seed", SEEDS)
def test_the_world_does_not_depend_on_when_it_is_read(config, places, seed):
    print(f"seed {seed}")
    rng = random.Random(seed)
    script = _script(rng, places, config)
    checkpoints = _checkpoints(rng, script)

    def make(config, clock):
        return SimulatedRhino(config, clock), None

    runs = {}
    for k, pattern in enumerate(READS):
        runs[pattern], _ = _run(config, script, checkpoints, pattern, seed * 10 + k,
                                lambda body, _, action: _act(body, action),
                                lambda body, _, r: _read(body, r), make)
    _same_worlds(seed, runs)
    step_ns = round(config.sim.step_s * NS_PER_S)
    assert all(t.time_ns % step_ns == 0 for t in runs["dense"]), "the world stands on the time grid"


@pytest.mark.skipif("DETERMINISM_SEED" in os.environ, reason="counts over all the seeds")
def test_the_scripts_reach_collisions_and_grips(config, places):
    """The property above is about something: over the seeds there are collisions, held blocks, homes."""
    collided = held = 0
    for seed in SEEDS:
        rng = random.Random(seed)
        script = _script(rng, places, config)
        truths, _ = _run(config, script, _checkpoints(rng, script), "none", seed,
                         lambda body, _, action: _act(body, action), lambda body, _, r: None,
                         lambda config, clock: (SimulatedRhino(config, clock), None))
        collided += bool(truths[-1].collisions)
        held += any(t.held_block for t in truths)
    assert collided >= len(SEEDS) // 2 and held >= len(SEEDS) // 2, (collided, held)


# ------------------------------------------------------------ through the serial line
MARK3_GRIP_CLOSE, MARK3_GRIP_OPEN = "A+50", "A-50"


def _line_commands(protocol: str, action: tuple, body: SimulatedRhino) -> list[str]:
    """The action as the host's command lines (Mark III: relative chunks of at most 95 counts)."""
    kind = action[0]
    if protocol == "mark4":
        scale = body.config.controller.mark4_count_scale
        if kind == "to":
            return [f"PD,{m},{round(c * scale)}" for m, c in action[1].items()] + ["MI"]
        if kind == "jog":
            return [f"PR,{action[1]},{action[2] * scale}", f"MS,{action[1]}"]
        return {"open": ["GO"], "close": ["GC"], "hard home": ["HH"], "soft home": ["HG"], "stop": ["MA"]}[kind]
    if kind in ("to", "jog"):
        moves = action[1].items() if kind == "to" else [(action[1], action[2])]
        out = []
        for m, counts in moves:
            counts = round(counts - body.motors[m].target) if kind == "to" else counts
            while counts:
                chunk = max(-95, min(95, counts))
                out.append(f"{m}{chunk:+d}")
                counts -= chunk
        return out
    # A Mark III has no home commands (its host homes with moves and switch reads): a reset stands in.
    return {"open": [MARK3_GRIP_OPEN], "close": [MARK3_GRIP_CLOSE], "stop": ["Q"],
            "hard home": ["Q"], "soft home": ["Q"]}[kind]


@pytest.mark.parametrize("protocol", ["mark3", "mark4"])
@pytest.mark.parametrize("seed", LINK_SEEDS)
def test_the_world_and_the_replies_do_not_depend_on_when_the_line_is_read(config, places, protocol, seed):
    """The same bytes written at the same times; the line and the truth read in different patterns."""
    print(f"seed {seed} ({protocol})")
    rng = random.Random(seed)
    script = _script(rng, places, config)
    # The Mark III host's counts come from its own plan, not the body: plan the lines once, on a quiet body.
    planner = SimulatedRhino(config, VirtualClock())
    lines = []
    for t_ns, action in script:
        lines.append((t_ns, _line_commands(protocol, action, planner)))
        _act(planner, action)
        planner.advance_to_ns(planner.time_ns + 20 * NS_PER_S)
    polls = ["SS", "PA,E", "SA"] if protocol == "mark4" else ["E?", "A?", "I"]
    script = [(t, [*(["TH"] if protocol == "mark4" and i == 0 else []), *cmds, rng.choice(polls)])
              for i, (t, cmds) in enumerate(lines)]
    checkpoints = _checkpoints(rng, script)

    def make(config, clock):
        body = SimulatedRhino(config, clock)
        return body, {"link": SimLink(body, protocol, clock, FaultInjector()), "replies": bytearray()}

    def act(body, extra, commands):
        extra["link"].write(b"".join(c.encode() + b"\r" for c in commands))

    def read(body, extra, r):
        link = extra["link"]
        choice = r.random()
        if choice < 0.4:
            extra["replies"] += link.read(link.in_waiting(), timeout_s=0)
        elif choice < 0.6:
            link.in_waiting()
        else:
            _read(body, r)

    runs, replies = {}, {}
    for k, pattern in enumerate(READS):
        runs[pattern], extra = _run(config, script, checkpoints, pattern, seed * 10 + k, act, read, make)
        extra["replies"] += extra["link"].read(10_000, timeout_s=0)
        replies[pattern] = bytes(extra["replies"])
    _same_worlds(seed, runs)
    assert len(set(replies.values())) == 1, f"seed {seed}: the replies differ with the read pattern"


@pytest.mark.parametrize("slip_counts", [37, 60, 61])
def test_a_mark3_hard_home_centres_on_the_switch_whatever_the_float_noise(slip_counts):
    """A switch's edge is on it, at any rounding of the true position: the centre found is true 0
    (with 61 counts the edge at +12 read open by float noise, so the host settled a count off)."""
    import serial

    from rhino.config import load_default_config
    from rhino.controller.mark3 import Mark3Controller

    port = serial.serial_for_url("rhinosim://?protocol=mark3&clock=fast", timeout=0.5)
    arm = Mark3Controller(port, load_default_config())
    arm.connect()
    try:
        port.simulator.rhino.add_relative("E", slip_counts)  # the host's counts still say 0
        port.simulator.run_for(1.0)
        arm.hard_home()
        assert arm.read_counts()["E"] == port.simulator.ground_truth().true_counts["E"] == 0
    finally:
        arm.close()
