"""The simulator's time grid: the world moves in whole steps at multiples of `sim.step_s`.

A read advances the world to "now", and a host reads whenever it likes (every poll,
every camera frame): if a read could cut a step short, where the steps fall, and so
where a moving link first touches a block, how far a clutch has slipped, where the
fingers stand, would depend on when the simulator happened to be read (issue 26).
So the steps fall on a fixed grid from time 0 and are never partial; the world stands
at the grid's last point at or before the time it was advanced to, and a command that
arrives between two points acts from the next step on. For a given sequence of
commands and their times the world is then the same, however often it is read.

Worked example (the default 4 ms step):

>>> from rhino.config import load_default_config
>>> grid = TimeGrid.of(load_default_config())
>>> grid.step_ns, grid.at_or_before_ns(9_999_999), grid.at_or_before_ns(12_000_000)
(4000000, 8000000, 12000000)
"""

from __future__ import annotations

from dataclasses import dataclass

from rhino.config import RobotConfig
from rhino.sim.clock import NS_PER_S


@dataclass(frozen=True)
class TimeGrid:
    """Integration steps of `step_ns` nanoseconds, on multiples of it from time 0."""

    step_ns: int

    @classmethod
    def of(cls, config: RobotConfig) -> TimeGrid:
        return cls(max(1, int(round(config.sim.step_s * NS_PER_S))))

    @property
    def step_s(self) -> float:
        """One step in seconds: the same float for every step (no step is partial)."""
        return self.step_ns / NS_PER_S

    def at_or_before_ns(self, t_ns: int) -> int:
        """The grid point at or before `t_ns`."""
        return t_ns - t_ns % self.step_ns
