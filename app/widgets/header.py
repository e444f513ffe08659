"""The session header: which robot, where the recording goes, e-stop state."""

from __future__ import annotations

from rich.text import Text
from textual.reactive import reactive
from textual.widget import Widget


class SessionHeader(Widget):
    robot_label = reactive("")
    recording = reactive("not recording")
    estopped = reactive(False)

    def __init__(self, robot_label: str, **kwargs) -> None:
        super().__init__(**kwargs)
        self.robot_label = robot_label

    def render(self) -> Text:
        out = Text()
        out.append(" rhino-lab ", style="bold reverse")
        out.append(f"  robot: {self.robot_label}  ", style="bold")
        # The e-stop state before the (long) recording path, so it is never cut off.
        if self.estopped:
            out.append(" E-STOP ", style="bold white on red")
        else:
            out.append(" motors enabled ", style="black on green")
        out.append(f"   rec: {self.recording}")
        return out
