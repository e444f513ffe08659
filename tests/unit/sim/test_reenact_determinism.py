"""Issue 26: a re-enactment gives the same world and replies every time, however the world is read.

A session recorded on this simulator (its commands at their times, its replies and worlds)
is re-enacted twice on fresh simulators, each reading the ground truth at other commands
(after every one; after every seventh): both must match the recording exactly, replies and
worlds. And, where the shared repro recording is at hand, its re-enactment twice gives the
same report.
"""

import json
import os
import random
from pathlib import Path

import pytest

from app.cli import main
from rhino.controller import controller_class, open_port
from rhino.sim import create_simulator, forget_simulator
from rhino.tasks.hanoi_bases import default_bases, resolve_positions
from rhino.tasks.reenact import RecordedCommand, RecordedWorld, Reenactor, Tolerances, is_query
from rhino.topics.messages import SimWorld

MS = 1_000_000
SEED = 26
REPRO = "repro/grip-after-collision.mcap"


class Capturing(Reenactor):
    """A re-enactor that keeps every reply it got (the last one of each command is what counts)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.replies: list[tuple[str, str]] = []

    def _exchange(self, text: str) -> str:
        reply = super()._exchange(text)
        self.replies.append((text, reply))
        return reply


def _session(config, rng: random.Random) -> list[tuple[int, str]]:
    """A Mark III host's traffic: moves to the tower's top block (some into it), grips, lifts, polls."""
    p = resolve_positions(default_bases(config.scene), config, 3)
    at = dict.fromkeys("BCDEF", 0)
    out, t = [], 0
    for _ in range(3):
        peg = {m: c + rng.choice([0, rng.randint(-40, 40)]) for m, c in p.grip[0][2].items()}
        for goal in (p.clear[0], peg, "grip", p.clear[rng.randint(0, 1)], "ungrip"):
            lines = []
            if goal in ("grip", "ungrip"):
                lines.append("A+50" if goal == "grip" else "A-50")
            else:
                for m, c in goal.items():
                    counts, at[m] = round(c) - at[m], round(c)
                    while counts:
                        chunk = max(-95, min(95, counts))
                        lines.append(f"{m}{chunk:+d}")
                        counts -= chunk
            for line in lines:
                out.append((t, line))
                t += rng.randint(2, 9) * MS
            for _ in range(rng.randint(20, 60)):  # polls while it moves, as a host's would
                out.append((t, rng.choice(["A?", "B?", "C?", "D?", "E?", "F?", "I", "J"])))
                t += rng.randint(5, 40) * MS + rng.randint(0, MS)
    return out


def _reenact(config, commands, worlds, sync_s: float = 2.0):
    sim = create_simulator(config, clock="fast")
    controller = controller_class("mark3")(open_port(sim.url("mark3"), "mark3", config), config)
    try:
        truth = lambda: SimWorld.from_truth(sim.ground_truth())  # noqa: E731
        r = Capturing(controller.line, sim.clock, "mark3", truth, config.scene, Tolerances(0.0, 0.0), sync_s)
        report = r.run(commands, worlds, paced=True)
        return report, r.replies, sim.ground_truth()
    finally:
        controller.close()
        forget_simulator(sim.name)


def test_a_recorded_session_reenacts_exactly_however_the_world_is_read(config):
    print(f"seed {SEED}")
    traffic = _session(config, random.Random(SEED))
    # The "recording": the traffic played once, with its replies and the world after every command.
    first = [RecordedCommand(t, text, "") for t, text in traffic]
    _, replies, _ = _reenact(config, first, [], sync_s=0.0)
    recorded_replies = [reply for _, reply in replies]
    assert len(recorded_replies) == len(first)
    commands = [RecordedCommand(c.offset_ns, c.text, reply) for c, reply in zip(first, recorded_replies, strict=True)]
    sim = create_simulator(config, clock="fast")
    controller = controller_class("mark3")(open_port(sim.url("mark3"), "mark3", config), config)
    worlds = []
    try:
        start = sim.clock.now_ns()
        for i, c in enumerate(commands):
            sim.clock.wait_until_ns(start + c.offset_ns)
            command = c.text.encode() + b"\r"
            got = controller.line.exchange_fixed(command, 1) if is_query(c.text, "mark3") else controller.line.send(command)
            assert (got or b"").decode() == c.reply, f"{i}: {c.text} answered {got!r}, first {c.reply!r}"
            worlds.append(RecordedWorld(i, c.offset_ns, SimWorld.from_truth(sim.ground_truth())))
    finally:
        controller.close()
        forget_simulator(sim.name)
    assert any(w.world.held_block for w in worlds), "the session grips a block"
    results = []
    for every in (1, 7):
        report, replies, truth = _reenact(config, commands, worlds[::every])
        assert report.replies_differed == 0, report.first_reply_difference
        assert report.worlds_differed == 0 and not report.final_differences, report.differences
        assert [reply for _, reply in replies] == recorded_replies  # no query had to be asked again
        results.append(truth)
    assert results[0] == results[1]


def _repro() -> Path | None:
    roots = [os.environ.get("RHINO_LAB_SHARED", ""), str(Path(__file__).resolve().parents[3].parent / "shared")]
    return next((Path(r) / REPRO for r in roots if r and (Path(r) / REPRO).is_file()), None)


@pytest.mark.skipif(_repro() is None, reason=f"the shared {REPRO} is not at hand (RHINO_LAB_SHARED)")
def test_the_repro_reenacts_the_same_twice(capsys):
    reports = []
    for _ in range(2):
        main(["--sim-clock", "fast", "--no-record", "replay", str(_repro()), "--reenact", "--json"])
        reports.append(json.loads(capsys.readouterr().out))
    assert reports[0] == reports[1]
    assert reports[0]["commands_sent"] > 10_000
