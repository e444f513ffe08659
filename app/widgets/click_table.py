"""`ChoosingTable`: a DataTable where one click on a row chooses it.

Textual's DataTable posts `RowSelected` only for a click on the row already under the
cursor (the first click just moves the cursor), so "click a row" took two clicks and the
first seemed to do nothing. Here a click on a body row moves the cursor and selects it,
as enter does; a click on the header still only posts `HeaderSelected`.
"""

from __future__ import annotations

from textual import events
from textual.widgets import DataTable


class ChoosingTable(DataTable):
    """See the module docstring."""

    async def _on_click(self, event: events.Click) -> None:
        before = self.cursor_coordinate
        meta = event.style.meta
        await super()._on_click(event)
        on_body_row = meta.get("row", -1) >= 0 and meta.get("column", -1) >= 0
        # Textual posts the selection itself when the click was on the cursor's cell.
        if on_body_row and self.show_cursor and self.cursor_type != "none" and self.cursor_coordinate != before:
            self._post_selected_message()
