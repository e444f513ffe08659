"""The Vision pane's walk-through of the labeling (lab 5): its crop and its text (a mixin of `VisionPane`).

The crop starts where the algorithm has something to show (`best_crop`), follows
the arrows and clicks (`moved_crop`) and grows with the room (`crop_size`).
"""

from __future__ import annotations

from textual.widgets import ContentSwitcher, Static

from app import keymap
from app.panes.vision_walk import best_crop, crop_size, moved_crop
from app.safe_text import shown
from app.widgets.vision_text import crop_around, walkthrough_text
from rhino.errors import RhinoError
from vision.pipeline import VisionResult


class VisionWalkthrough:
    """For `VisionPane`: uses its `result`, `walk_crop`, `crop_center_rc` and `_show_views`."""

    def _walk_crop(self, r: VisionResult) -> tuple[int, int, int, int]:
        """The crop shown: chosen (a click, the arrows), else the one with the most to show."""
        width = self.query_one("#vision-left").size.width or 78
        rows, cols = crop_size(width)
        crop = self.walk_crop
        if crop is not None and (crop[2] - crop[0] + 1, crop[3] - crop[1] + 1) != (rows, cols):
            crop = crop_around(((crop[0] + crop[2]) / 2, (crop[1] + crop[3]) / 2), r.gray.shape, rows, cols)
        if crop is None and self.crop_center_rc is not None:
            crop = crop_around(self.crop_center_rc, r.gray.shape, rows, cols)
        if crop is None:
            crop = best_crop(r, rows, cols)
        self.walk_crop = crop
        return crop

    def _update_walkthrough(self) -> None:
        out = self.query_one("#vision-walk-text", Static)
        r = self.result
        if r is None:
            out.update("no frame yet")
            return
        try:
            text = walkthrough_text(r.walkthrough(self._walk_crop(r)))
        except RhinoError as exc:
            out.update(shown(exc))
            return
        text.append("\narrows move the crop (shift: a crop's width), a click on a scan centres it there, "
                    f"a click on a view chooses it; {keymap.VISION_WALK_KEY} returns to the views", "dim")
        out.update(text)

    def _walking(self) -> bool:
        return self.query_one("#vision-switcher", ContentSwitcher).current == "vision-walk"

    def move_walk_crop(self, d_rows: int, d_cols: int) -> None:
        """The arrows in the walk-through: the crop moves by (d_rows, d_cols) pixels."""
        if self.result is None or self.walk_crop is None:
            return
        self.walk_crop = moved_crop(self.walk_crop, d_rows, d_cols, self.result.gray.shape)
        self._update_walkthrough()

    def action_toggle_walkthrough(self) -> None:
        switcher = self.query_one("#vision-switcher", ContentSwitcher)
        if switcher.current == "vision-walk":
            switcher.current = "vision-views"
            if self.result is not None:
                self._show_views(self.result)
        else:
            switcher.current = "vision-walk"
            self._update_walkthrough()
