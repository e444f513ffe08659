"""Re-enacting a recorded session: its controller commands sent again, with their timing.

The recorded `/rhino/command` exchanges go out on a raw line (`SerialLine`)
to a fresh simulator (on its virtual clock: no waiting) or, when the user
asks for it, to a robot. Each command goes at its recorded time from the
first one. A host decides what to send next from the last reply it read
("steps to go: 0", so grip now): when a query that such a decision follows
answers otherwise than it did in the recording, it is asked again, a few ms
of controller time apart, until it answers as recorded (at most
`sync_s`), so the world reaches the same state before the next command.

After each command the recorded `/sim/world` messages that followed it are
compared with the simulator's ground truth: block positions and held
blocks, the true joint angles; the report says where they differ beyond
the tolerances.

>>> is_query("F?", "mark3"), is_query("F+95", "mark3"), is_query("PA,F", "mark4"), is_query("PD,F,10", "mark4")
(True, False, True, False)
>>> from rhino.topics.messages import SimBlock, SimWorld
>>> a = SimWorld((0.0, 90.0), (0, 0, 0), 0, 0, blocks=(SimBlock("tower1", (41.0, -4.0, 0.0), "red"),))
>>> b = SimWorld((0.0, 92.0), (0, 0, 0), 0, 0, blocks=(SimBlock("tower1", (41.0, -1.0, 0.0), "red"),))
>>> world_differences(a, b, Tolerances())
('tower1 is 3.00 cm from its recorded place (41.0, -1.0, 0.0 instead of 41.0, -4.0, 0.0)', 'joint 2 is 92.00 deg, recorded 90.00 (2.00 deg off)')
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from rhino.config.sections import SceneConfig
from rhino.controller.errors import ControllerError, ProtocolError, Timeout
from rhino.controller.line import SerialLine
from rhino.controller.mark3_protocol import SWITCH_GROUPS
from rhino.controller.mark4_protocol import READ_COMMANDS
from rhino.tasks.hanoi import towers_from_blocks
from rhino.topics.messages import SimWorld

NS_PER_S = 1_000_000_000
CR = b"\r"


@dataclass(frozen=True)
class Tolerances:
    """How far the re-enacted world may be from the recorded one and still match."""

    position_cm: float = 0.5
    angle_deg: float = 1.0


@dataclass(frozen=True)
class RecordedCommand:
    """One recorded exchange: when (ns from the first command), the command and its reply (no CR)."""

    offset_ns: int
    text: str
    reply: str


@dataclass(frozen=True)
class RecordedWorld:
    """A recorded `/sim/world`, after recorded command `after` (-1: before any)."""

    after: int
    offset_ns: int
    world: SimWorld


@dataclass(frozen=True)
class Difference:
    offset_ns: int
    text: str


@dataclass(frozen=True)
class ReenactReport:
    commands_sent: int
    replies_differed: int
    first_reply_difference: str
    worlds_checked: int
    worlds_differed: int
    differences: tuple[Difference, ...]  # the first few, in time order
    final_differences: tuple[str, ...]
    recorded_towers: tuple[tuple[int, ...], ...] | None = None
    reenacted_towers: tuple[tuple[int, ...], ...] | None = None
    stopped: str = ""  # why it stopped early ("" when every command was sent)
    start_differences: tuple[str, ...] = field(default=())

    @property
    def matches(self) -> bool:
        """The world at the end is the recorded one, within the tolerances, and nothing stopped it."""
        return not self.final_differences and not self.stopped and self.recorded_towers == self.reenacted_towers


def is_query(text: str, protocol: str) -> bool:
    """A command the controller answers (and that changes nothing)."""
    if protocol == "mark4":
        return text[:2] in READ_COMMANDS
    return text.endswith("?") or text in SWITCH_GROUPS


def line_time_s(commands: Sequence[RecordedCommand], protocol: str, char_s: float) -> float:
    """The least time the recorded traffic took on the line (characters x character time)."""
    reply_cr = 1 if protocol == "mark4" else 0
    return char_s * sum(len(c.text) + 1 + (len(c.reply) + reply_cr if c.reply else 0) for c in commands)


def on_fast_clock(commands: Sequence[RecordedCommand], protocol: str, char_s: float) -> bool:
    """True when the recording went faster than its line could carry it: a simulator on its fast clock.

    Its log times are then no guide to the simulator's time; the line's own
    pace is (the fast clock moves by the traffic).

    >>> cs = [RecordedCommand(i * 1000, "F?", " ") for i in range(100)]
    >>> on_fast_clock(cs, "mark3", 11 / 9600), on_fast_clock(cs[:2], "mark3", 11 / 9600)
    (True, False)
    """
    if len(commands) < 10:
        return False
    recorded_s = (commands[-1].offset_ns - commands[0].offset_ns) / NS_PER_S
    return line_time_s(commands, protocol, char_s) > 1.5 * recorded_s


def behind(text: str, reply: str, recorded: str, protocol: str) -> bool:
    """Whether waiting can make `reply` the `recorded` one: on a Mark III `m?` answers the steps
    still to go, which only fall while the motor runs; any other answer may simply change.

    >>> behind("F?", "b", "a", "mark3"), behind("F?", "a", "b", "mark3"), behind("SS", "128", "0", "mark4")
    (True, False, True)
    """
    if protocol == "mark3" and text.endswith("?") and len(reply) == 1 and len(recorded) == 1:
        return ord(reply) > ord(recorded)
    return True


def world_differences(recorded: SimWorld, reenacted: SimWorld, tol: Tolerances) -> tuple[str, ...]:
    """What differs beyond `tol`, one sentence each: blocks (place, held, missing), joint angles."""
    out = []
    mine = {b.block_id: b for b in reenacted.blocks}
    for b in recorded.blocks:
        other = mine.pop(b.block_id, None)
        if other is None:
            out.append(f"{b.block_id} is missing")
            continue
        d = math.dist(b.position_cm, other.position_cm)
        if not d <= tol.position_cm:  # a NaN is never within a tolerance
            out.append(f"{b.block_id} is {d:.2f} cm from its recorded place "
                       f"({_xyz(other.position_cm)} instead of {_xyz(b.position_cm)})")
        if b.held != other.held:
            out.append(f"{b.block_id} is {'held' if other.held else 'not held'}; recorded "
                       f"{'held' if b.held else 'not held'}")
    out.extend(f"{block_id} was not in the recorded world" for block_id in mine)
    for i, (want, got) in enumerate(zip(recorded.true_angles_deg, reenacted.true_angles_deg, strict=False), 1):
        if not abs(got - want) <= tol.angle_deg:  # a NaN is never within a tolerance
            out.append(f"joint {i} is {got:.2f} deg, recorded {want:.2f} ({abs(got - want):.2f} deg off)")
    return tuple(out)


def _xyz(v: Sequence[float]) -> str:
    return ", ".join(f"{x:.1f}" for x in v)


def scene_for(world: SimWorld, scene: SceneConfig) -> SceneConfig:
    """The scene whose fresh world looks like `world`: its tower at the base it stands on, its single blocks.

    >>> from rhino.topics.messages import SimBlock, SimWorld
    >>> w = SimWorld((0.0,) * 5, (0, 0, 0), 0, 0, blocks=(SimBlock("tower2", (41.0, 26.0, 3.8), "g"),
    ...     SimBlock("tower1", (41.0, 26.0, 7.6), "r"), SimBlock("single1", (20.0, 5.0, 0.0), "y")))
    >>> s = scene_for(w, SceneConfig())
    >>> s.tower_start_base, s.tower_block_count, s.single_blocks_world_cm
    (3, 2, ((20.0, 5.0),))
    """
    towers = [b for b in world.blocks if b.block_id.startswith("tower")]
    singles = sorted((b for b in world.blocks if b.block_id.startswith("single")), key=lambda b: _number(b.block_id))
    out = replace(scene, single_blocks_world_cm=tuple((b.position_cm[0], b.position_cm[1]) for b in singles),
                  tower_block_count=0)
    if towers:
        low = min(towers, key=lambda b: b.position_cm[2])
        bases = scene.tower_bases_world_cm
        base = min(range(len(bases)), key=lambda i: math.dist(bases[i], low.position_cm[:2]))
        out = replace(out, tower_start_base=base + 1, tower_block_count=len(towers))
    return out


def _number(block_id: str) -> int:
    digits = "".join(ch for ch in block_id if ch.isdigit())
    return int(digits) if digits else 0


def towers_of(world: SimWorld, scene: SceneConfig) -> tuple[tuple[int, ...], ...] | None:
    """The Hanoi towers `world` shows (None when it has no tower blocks)."""
    from types import SimpleNamespace

    blocks = [SimpleNamespace(lab_number=_number(b.block_id), held=b.held, position_world_cm=b.position_cm)
              for b in world.blocks if b.block_id.startswith("tower")]
    if not blocks:
        return None
    towers, _ = towers_from_blocks(blocks, scene.tower_bases_world_cm, scene.base_tolerance_cm)
    return tuple(tuple(t) for t in towers)


class Reenactor:
    """Sends `commands` on `line` by `clock`; `truth()` (None on a robot) gives the world to compare.

    `line` is a `rhino.controller.line.SerialLine`; `clock` has `now_ns()` and
    `wait_until_ns()` (the simulator's, or a real one). `stop_event` ends the
    run between two commands.
    """

    MAX_DIFFERENCES = 10
    SYNC_STEP_S = 0.005

    def __init__(self, line: SerialLine, clock: Any, protocol: str, truth: Callable[[], SimWorld] | None,
                 scene: SceneConfig, tolerances: Tolerances = Tolerances(), sync_s: float = 2.0,
                 stop_event: threading.Event | None = None) -> None:
        self.line = line
        self.clock = clock
        self.protocol = protocol
        self.truth = truth
        self.scene = scene
        self.tol = tolerances
        self.sync_s = sync_s
        self.stop_event = stop_event or threading.Event()

    def _wait_until(self, t_ns: int) -> None:
        """The clock's wait; on a real clock in slices, so that a stop ends a long recorded pause."""
        if getattr(self.clock, "is_virtual", False):
            self.clock.wait_until_ns(t_ns)
            return
        while not self.stop_event.is_set() and self.clock.now_ns() < t_ns:
            self.clock.wait_until_ns(min(t_ns, self.clock.now_ns() + NS_PER_S // 10))

    def _exchange(self, text: str) -> str:
        command = text.encode("ascii", "backslashreplace") + CR
        if not is_query(text, self.protocol):
            self.line.send(command)
            return ""
        try:
            if self.protocol == "mark4":
                raw = self.line.exchange_line(command)
            else:
                raw = self.line.exchange_fixed(command, 1)
        except (ProtocolError, Timeout) as exc:  # garbled or late: what came is the reply; a lost line raises
            raw = exc.raw
            try:
                self.line.resync()  # a late answer must not be read as the next one's
            except ControllerError:
                pass
        return raw.decode("ascii", "backslashreplace").rstrip("\r")

    def run(self, commands: Sequence[RecordedCommand], worlds: Sequence[RecordedWorld],
            paced: bool = True) -> ReenactReport:
        """Send `commands`; `paced`: each at its recorded time (else as fast as the line carries them)."""
        start_ns = self.clock.now_ns()
        by_command: dict[int, list[RecordedWorld]] = {}
        for w in worlds:
            by_command.setdefault(w.after, []).append(w)
        diffs: list[Difference] = []
        counts = {"replies": 0, "checked": 0, "worlds": 0}
        first_reply = ""
        start_differences: tuple[str, ...] = ()
        if self.truth is not None and by_command.get(-1):
            start_differences = world_differences(by_command[-1][0].world, self.truth(), self.tol)
        stopped = ""
        sent = 0
        for i, cmd in enumerate(commands):
            if self.stop_event.is_set():
                stopped = f"stopped after {sent} of {len(commands)} commands"
                break
            if paced:
                self._wait_until(start_ns + cmd.offset_ns)
            reply = self._exchange(cmd.text)
            sent += 1
            if is_query(cmd.text, self.protocol) and reply != cmd.reply:
                decides = i + 1 < len(commands) and not is_query(commands[i + 1].text, self.protocol)
                deadline = self.clock.now_ns() + int(self.sync_s * NS_PER_S)
                while decides and reply != cmd.reply and behind(cmd.text, reply, cmd.reply, self.protocol) \
                        and self.clock.now_ns() < deadline and not self.stop_event.is_set():
                    self._wait_until(self.clock.now_ns() + int(self.SYNC_STEP_S * NS_PER_S))
                    reply = self._exchange(cmd.text)
                if reply != cmd.reply:
                    counts["replies"] += 1
                    if not first_reply:
                        first_reply = (f"at {cmd.offset_ns / NS_PER_S:.3f} s: {cmd.text} answered {reply!r}, "
                                       f"recorded {cmd.reply!r}")
            if self.truth is not None and i in by_command:
                now = self.truth()
                for w in by_command[i]:
                    counts["checked"] += 1
                    found = world_differences(w.world, now, self.tol)
                    if found:
                        counts["worlds"] += 1
                        if len(diffs) < self.MAX_DIFFERENCES:
                            diffs.append(Difference(w.offset_ns, "; ".join(found)))
        final: tuple[str, ...] = ()
        recorded_towers = reenacted_towers = None
        if self.truth is not None and worlds:
            last = worlds[-1]
            # The recording's last world came this long after its last command: let the arm settle as long.
            if commands and paced:
                self._wait_until(start_ns + max(last.offset_ns, commands[-1].offset_ns))
            now = self.truth()
            final = world_differences(last.world, now, self.tol)
            recorded_towers, reenacted_towers = towers_of(last.world, self.scene), towers_of(now, self.scene)
        return ReenactReport(sent, counts["replies"], first_reply, counts["checked"], counts["worlds"],
                             tuple(diffs), final, recorded_towers, reenacted_towers, stopped, start_differences)


def report_lines(report: ReenactReport) -> list[str]:
    """The report as a person reads it."""
    lines = [f"sent {report.commands_sent} recorded commands"
             + (f"; {report.replies_differed} replies differed (first {report.first_reply_difference})"
                if report.replies_differed else "; every reply as recorded")]
    if report.stopped:
        lines.append(report.stopped)
    for s in report.start_differences:
        lines.append(f"at the start (the fresh simulator cannot stand as recorded): {s}")
    if report.worlds_checked:
        lines.append(f"compared {report.worlds_checked} recorded /sim/world states: "
                     + (f"{report.worlds_differed} differ" if report.worlds_differed else "all match"))
        lines.extend(f"  at {d.offset_ns / NS_PER_S:.3f} s: {d.text}" for d in report.differences)
        if report.worlds_differed > len(report.differences):
            lines.append(f"  ... and {report.worlds_differed - len(report.differences)} more")
    if report.recorded_towers is not None:
        def show(towers) -> str:
            return "; ".join(f"base {i}: {' '.join(map(str, t)) or '(empty)'}" for i, t in enumerate(towers, 1))

        lines.append(f"recorded towers:   {show(report.recorded_towers)}")
        lines.append(f"re-enacted towers: {show(report.reenacted_towers or ())}")
    if report.final_differences:
        lines.append("at the end the re-enacted world differs: " + "; ".join(report.final_differences))
    elif report.worlds_checked:
        lines.append("at the end the re-enacted world matches the recorded one")
    return lines
