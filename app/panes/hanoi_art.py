"""The Hanoi pane's drawing: the towers as text art, in words, and a move's line.

Pure text (rich Text) and one widget; the pane (app/panes/hanoi.py) feeds them.
"""

from __future__ import annotations

from rich.text import Text
from textual.widgets import Static

from rhino.tasks.hanoi import HanoiMove, Towers

COLUMN_WIDTH = 24  # a base's column at its widest, in cells


def describe_towers(towers: Towers) -> str:
    """The towers in words, bottom to top.

    >>> describe_towers(((3,), (), (2, 1)))
    'base 1: [3], base 2: [], base 3: [2, 1]'
    """
    return ", ".join(f"base {i}: {list(t)}" for i, t in enumerate(towers, start=1))


def draw_towers(towers: Towers, held: int | None = None, height: int | None = None,
                column_width: int = COLUMN_WIDTH - 6) -> str:
    """The three towers as text, bottom row on the table, each base `column_width` wide.

    A block is wider the bigger its number, as far as the column lets it be (an 80-column
    terminal gives each base 14 characters).

    >>> print(draw_towers(((2, 1), (), ()), height=2))
          [ 1 ]
         [  2  ]
    ======base 1============base 2============base 3======
    >>> print(draw_towers(((), (), (3, 2, 1)), column_width=11))
                             [ 1 ]
                            [  2  ]
                           [   3   ]
    ===base 1=====base 2=====base 3==
    """
    rows = max(height or 0, *(len(t) for t in towers), 1)
    lines = []
    for level in range(rows, 0, -1):
        cells = []
        for tower in towers:
            if len(tower) >= level:
                n = tower[level - 1]
                pad = " " * max(0, min(n, 9, (column_width - 2 - len(str(n))) // 2))
                cells.append(f"[{pad}{n}{pad}]".center(column_width))
            else:
                cells.append(" " * column_width)
        lines.append("".join(cells).rstrip())
    lines.append("".join(f"base {i}".center(column_width, "=") for i in (1, 2, 3)))
    if held is not None:
        lines.append(f"held by the gripper: block {held}")
    return "\n".join(lines)


def move_text(move: HanoiMove) -> str:
    """A move as the move list shows it (short: the list shares 80 columns with the towers).

    >>> move_text(HanoiMove(1, 1, 1, 3))
    'block 1: base 1 → base 3'
    """
    return f"block {move.block}: base {move.from_base} → base {move.to_base}"


class TowersArt(Static):
    """The towers drawn to the width the layout gives them (narrower bases at 80 columns)."""

    def __init__(self, **kwargs) -> None:
        super().__init__("", markup=False, **kwargs)
        self.drawn: tuple[Towers, int | None, str] = ((), None, "")

    def show(self, towers: Towers, held: int | None, source: str) -> None:
        if (towers, held, source) != self.drawn:
            self.drawn = (towers, held, source)
            self.refresh(layout=True)

    def render(self) -> Text:
        towers, held, source = self.drawn
        if not towers:
            return Text("")
        n = sum(map(len, towers)) + (held is not None)
        column = max(8, min(COLUMN_WIDTH - 6, self.content_size.width // 3))
        text = draw_towers(towers, held, height=n, column_width=column) + f"\n({source})"
        # A rich Text keeps the leading spaces that place each block over its base.
        return Text(text, no_wrap=True)
