"""What a station of a lab room tells the room, eight times a second (issue 17).

Not a bus topic: the station derives it from its bus (`app.network.station`)
and publishes it on the network only, encoded by the recording's codec
(`recordings.codec`, schema "rhino.StationStatus"). It is the station's
heartbeat and everything a classroom tile shows but the camera thumbnail.

>>> s = StationStatus("bench3", "simulator", "Hanoi move 2 of 7", False, "", "s.mcap",
...                   ("joint1", "joint2"), (10.0, -20.5))
>>> s.angles_text()
'θ1 10.0  θ2 -20.5'
"""

from __future__ import annotations

from dataclasses import dataclass

from rhino.topics.messages import joint_label

STATES = ("idle", "moving", "pick and place")  # the fixed ones; "program n of m" and "Hanoi move k of m" too


@dataclass(frozen=True)
class StationStatus:
    """A station's state as a teaching assistant needs it at a glance."""

    station: str  # the station's name ("bench3")
    robot: str  # "simulator" or the controller's port
    state: str  # "idle", "moving", "program 3 of 12", "Hanoi move 2 of 7", "pick and place"
    estopped: bool
    last_error: str  # "" if none
    recording: str  # the recording's file name, "" when not recording
    joint_names: tuple[str, ...]
    angles_deg: tuple[float, ...]  # the live joint angles
    estop_by: str = ""  # who stopped it over the network ("" if nobody did)

    def angles_text(self) -> str:
        """The joint angles as the lab writes them (θ1 .. θ5, one decimal)."""
        pairs = zip(self.joint_names, self.angles_deg, strict=False)
        return "  ".join(f"{joint_label(name)} {angle_deg:.1f}" for name, angle_deg in pairs)
