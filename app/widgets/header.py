"""The session header: which robot, where the recording goes, e-stop state."""

from __future__ import annotations

import os
from pathlib import Path

from rich.text import Text
from textual.reactive import reactive
from textual.widget import Widget

from rhino.text import visible, visible_name


def short_path(text: str, width: int) -> str:
    """`text` in at most `width` columns; a path loses its folders first, never its name.

    >>> home = os.path.expanduser("~")
    >>> short_path(f"{home}/.local/share/rhino-lab/recordings/rhino-1.mcap", 50)
    '~/.local/share/rhino-lab/recordings/rhino-1.mcap'
    >>> short_path("/var/lab/recordings/rhino-20261216-161404.mcap", 45)
    '.../recordings/rhino-20261216-161404.mcap'
    >>> short_path("/var/lab/recordings/rhino-20261216-161404.mcap", 20)
    'rhino-20261216-16...'
    """
    if len(text) <= width:
        return text
    home = os.path.expanduser("~")
    if text.startswith(home + os.sep):
        text = "~" + text[len(home):]
        if len(text) <= width:
            return text
    parts = Path(text).parts
    for keep in range(len(parts) - 1, 0, -1):
        candidate = os.path.join("...", *parts[-keep:])
        if len(candidate) <= width:
            return candidate
    name = parts[-1] if parts else text
    return name if len(name) <= width else name[: max(1, width - 3)] + "..."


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
        out.append(f"  robot: {visible_name(self.robot_label)}  ", style="bold")
        # The e-stop state before the (long) recording path, so it is never cut off.
        if self.estopped:
            out.append(" E-STOP ", style="bold white on red")
        else:
            out.append(" motors enabled ", style="black on green")
        label = "   rec: "
        room = max(8, self.size.width - len(out.plain) - len(label))
        out.append(label + short_path(visible(self.recording), room))
        return out
