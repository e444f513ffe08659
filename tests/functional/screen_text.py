"""The screen as the user sees it, as text: what is cut off or hidden shows as missing."""

from __future__ import annotations

import io

from rich.console import Console


def screen_text(app) -> str:
    """The whole screen, composited (every layer), one line a row."""
    width, height = app.size
    console = Console(width=width, height=height, record=True, file=io.StringIO(), color_system=None,
                      legacy_windows=False)
    console.print(app.screen._compositor.render_update(full=True))
    return console.export_text()


def cut_off(app, texts) -> list[str]:
    """Those of `texts` that the screen does not show whole (on one row)."""
    shown = screen_text(app)
    return [text for text in texts if text not in shown]
