"""A table of a program's steps that holds a window of them, not all of them.

A legal program file has up to ~190,000 steps (4 MiB); a DataTable of all of
them took 14 s to fill and as long again to measure, on the UI loop (issue 25).
The table holds at most `WINDOW_ROWS` steps around the cursor; the `#` column
shows each step's real number, and moving the cursor past the window's edge
(arrows, page keys, home/end) moves the window. A program that fits is shown
whole, as before. A running program's step mark is updated in place.
"""

from __future__ import annotations

from textual.widgets import DataTable

from app.safe_text import shown_text
from rhino.tasks.program import Program

WINDOW_ROWS = 100  # a few screens' worth: filling it costs ~8 ms, not seconds


def window_start(n_steps: int, cursor: int, first: int, rows: int = WINDOW_ROWS) -> int:
    """The first step the table holds: `first` while `cursor` is inside its window,
    else a window with the cursor in its middle (always within the program).

    >>> window_start(150_000, 10, 0), window_start(150_000, 250, 0), window_start(150_000, 149_999, 0)
    (0, 200, 149900)
    >>> window_start(150_000, 150, 150), window_start(150_000, 149, 150), window_start(50, 40, 0)
    (150, 99, 0)
    """
    if n_steps <= rows:
        return 0
    cursor = max(0, min(cursor, n_steps - 1))
    if first <= cursor < first + rows:
        return max(0, min(first, n_steps - rows))
    return max(0, min(cursor - rows // 2, n_steps - rows))


class StepWindowTable(DataTable):
    """A row-cursor table of a program's steps, holding the window around the cursor."""

    def __init__(self, **kwargs) -> None:
        super().__init__(cursor_type="row", **kwargs)
        self.program = Program("untitled")
        self.first = 0  # the step in the table's first row
        self.current: int | None = None  # the running step's mark
        self.follow_row: int | None = None  # after a move: the step the selection follows

    def on_mount(self) -> None:
        self.add_column("#", key="n", width=3)
        self.add_column("step", key="step")

    @property
    def step_count(self) -> int:
        return len(self.program.steps)

    @property
    def selected_step(self) -> int:
        """The selected step's index in the program (0 when it is empty)."""
        return self.first + self.cursor_row if self.row_count else 0

    def _number(self, i: int) -> str:
        return f"{'▶' if self.current == i else ''}{i + 1}"

    def show(self, program: Program, current: int | None) -> None:
        """The program and its running step (None: none runs)."""
        selected = self.selected_step if self.follow_row is None else self.follow_row
        self.follow_row = None
        if program is self.program and self.row_count:
            self._mark(current)  # the same steps: only the mark moved
            return
        self.program, self.current = program, current
        self._fill(max(0, min(selected, self.step_count - 1)))

    def _mark(self, current: int | None) -> None:
        before, self.current = self.current, current
        for i in {before, current} - {None}:
            if self.first <= i < self.first + self.row_count:
                self.update_cell(str(i), "n", self._number(i))

    def _fill(self, selected: int) -> None:
        """The window of steps around `selected`, and the cursor on it."""
        self.first = window_start(self.step_count, selected, self.first)
        self.clear()
        # Wide enough for the mark and the largest number (3 columns, as before, up to 99 steps).
        self.columns["n"].width = max(3, len(str(self.step_count)) + 1)
        window = self.program.steps[self.first:self.first + WINDOW_ROWS]
        for i, step in enumerate(window, start=self.first):
            self.add_row(self._number(i), shown_text(step.describe()), key=str(i))
        if window:
            self.move_cursor(row=selected - self.first)

    def go_to(self, step: int) -> None:
        """Select `step` (clamped), moving the window when it is outside."""
        if not self.step_count:
            return
        step = max(0, min(step, self.step_count - 1))
        if self.first <= step < self.first + self.row_count:
            self.move_cursor(row=step - self.first)
        else:
            self._fill(step)

    # -------------------------------------------------- moving past the window's edges
    def _page_rows(self) -> int:
        return max(1, self.scrollable_content_region.height - 1)  # less the header row

    def action_cursor_down(self) -> None:
        if self.row_count and self.cursor_row == self.row_count - 1:
            self.go_to(self.selected_step + 1)
        else:
            super().action_cursor_down()

    def action_cursor_up(self) -> None:
        if self.row_count and self.cursor_row == 0:
            self.go_to(self.selected_step - 1)
        else:
            super().action_cursor_up()

    def action_page_down(self) -> None:
        self.go_to(self.selected_step + self._page_rows())

    def action_page_up(self) -> None:
        self.go_to(self.selected_step - self._page_rows())

    def action_first_row(self) -> None:
        self.go_to(0)

    def action_last_row(self) -> None:
        self.go_to(self.step_count - 1)
