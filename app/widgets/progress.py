"""A progress bar drawn the same whether or not it was on screen when it moved.

Textual's bar rounds its fill to the half cells of the width it has when the
progress is set; a bar set while its pane was never laid out (width 0) keeps
the exact fraction and draws half a cell more than one set on screen. A replay
sets the Hanoi and program bars while their panes are hidden, so without this
the same progress would look different live and in replay.
"""

from __future__ import annotations

from textual import events
from textual.widgets import ProgressBar
from textual.widgets._progress_bar import Bar


class SteadyProgressBar(ProgressBar):
    """`ProgressBar` whose fill is rounded again to the width it is drawn at."""

    def on_resize(self, event: events.Resize) -> None:
        for bar in self.query(Bar):
            bar.percentage = self.percentage  # rounded again, to the new width
