"""The simulated gripper's fingers: opening from motor A's counts, the peg's grip and release.

The fingers open linearly from `gripper.open_counts` (the full `sim.gripper_max_opening_cm`)
to `gripper.closed_counts` (0 cm). Closing on a peg stops them where they touch it: the
peg's diameter apart. A gripped peg slips out only once they open `RELEASE_SLACK_COUNTS`
past it, more than the under-a-count back-off that a Mark III host's stop of the stalled
gripper gives (it sends the steps to go back, `A-12`): with a slack of exactly one count
(0.1 cm) the block was dropped or held by floating-point chance (issue 26).

Worked example (the default XR-4: 50 counts from open to closed, 5 cm, a 1.2 cm peg):

>>> from rhino.config import load_default_config
>>> f = Fingers.of(load_default_config())
>>> f.opening_cm(38), f.counts_at(f.peg_cm), round(f.release_opening_cm, 3)
(1.2, 38.0, 1.35)
>>> f.beyond_closed(50.5), f.short_of_closed(49.0), f.short_of_closed(50.0)
(True, True, False)
"""

from __future__ import annotations

from dataclasses import dataclass

from rhino.config import RobotConfig

# Gripper counts the fingers open past a gripped peg before it slips out (see above).
RELEASE_SLACK_COUNTS = 1.5
# Closer than this to the closed counts is at them (float sums of a motion's steps).
_AT_CLOSED_COUNTS = 1e-9


@dataclass(frozen=True)
class Fingers:
    """The gripper's geometry in motor A's counts: where it is open and closed, how wide it
    opens, and the peg it closes on (`Fingers.of(config)`)."""

    open_counts: float
    closed_counts: float
    max_opening_cm: float
    peg_cm: float

    @classmethod
    def of(cls, config: RobotConfig) -> Fingers:
        g = config.gripper
        return cls(g.open_counts, g.closed_counts, config.sim.gripper_max_opening_cm, config.scene.peg_diameter_cm)

    @property
    def closing_sign(self) -> float:
        """+1 if closing adds counts, else -1."""
        return 1.0 if self.closed_counts > self.open_counts else -1.0

    def opening_cm(self, counts: float) -> float:
        """How far apart the fingers are at these counts (0 to the full opening)."""
        span = self.closed_counts - self.open_counts
        frac = 1.0 - (counts - self.open_counts) / span if span else 1.0
        return max(0.0, min(1.0, frac)) * self.max_opening_cm

    def counts_at(self, opening_cm: float) -> float:
        """The counts at which the fingers are `opening_cm` apart (`opening_cm`'s inverse)."""
        frac = opening_cm / self.max_opening_cm
        return self.open_counts + (1.0 - frac) * (self.closed_counts - self.open_counts)

    @property
    def release_opening_cm(self) -> float:
        """Wider than this, a gripped peg slips out."""
        span = abs(self.closed_counts - self.open_counts) or 1.0
        return self.peg_cm + RELEASE_SLACK_COUNTS * self.max_opening_cm / span

    def closes(self, delta_counts: float) -> bool:
        return delta_counts * self.closing_sign > 0

    def beyond_closed(self, counts: float) -> bool:
        """Past the counts where the fingers meet."""
        return (counts - self.closed_counts) * self.closing_sign > _AT_CLOSED_COUNTS

    def short_of_closed(self, counts: float) -> bool:
        """Not yet where the fingers meet."""
        return (self.closed_counts - counts) * self.closing_sign > _AT_CLOSED_COUNTS
