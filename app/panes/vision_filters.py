"""The Vision pane's threshold mode, objects filter, background and block size (a mixin of VisionPane).

What the pane asks of the camera (`VisionControl`): `threshold_mode` ("t"
cycles otsu -> adaptive -> background, the last once a background is
learned), `objects` ("o": any <-> blocks), `background` (learned with "B"
from the shown frame of the empty table, saved atomically to
`vision.background.default_background_path()`; at start the saved one is
loaded, and used once a frame shows it is of the camera's size) and
`block_edge_px` (the calibration's pixels per cm times the config's
[scene] block_size_cm, while a calibration with a world model fits the frames).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from textual.message import Message
from textual.widgets import Static

from app import keymap
from app.panes.base import PaneLog
from app.panes.vision_modes import next_object_filter, next_threshold_mode
from app.safe_text import shown
from rhino.errors import RhinoError


@dataclass
class VisionControl(Message):
    """Ask the camera for new pipeline parameters (min_area_px, roi_rc, color_mode, undistort,
    threshold_mode, objects, background, block_edge_px)."""

    changes: dict


class VisionFilters:
    """The pane's state and keys for the modes; see the module docstring. Needs VisionPane's
    `result`, `calibration` and `_update_status`."""

    def _init_filters(self) -> None:
        self.threshold_mode = "otsu"
        self.objects_filter = "any"
        self.background = None  # the Background in use (learned, and of the frame's size)
        self.background_path: Path | None = None  # where "B" saves it (set by the main screen)
        self.pending_background = None  # loaded at start, used once a frame shows its size fits
        self.background_line = f"no background; {keymap.VISION_LEARN_BACKGROUND_KEY} learns the empty table"
        self.block_size_cm: float | None = None  # the config's [scene] block_size_cm
        self.block_edge_px: float | None = None  # as last sent to the camera

    def _control(self, changes: dict) -> None:
        self.post_message(VisionControl(changes))

    def _show_background_line(self, text: str) -> None:
        self.background_line = text
        self.query_one("#vision-background", Static).update(text)

    # ------------------------------------------------------------ keys
    def action_cycle_threshold(self) -> None:
        learned = self.background is not None
        self.threshold_mode = next_threshold_mode(self.threshold_mode, learned)
        self._control({"threshold_mode": self.threshold_mode})
        if not learned and self.threshold_mode == "otsu":
            self._show_background_line(
                f"background mode: learn the background first ({keymap.VISION_LEARN_BACKGROUND_KEY} "
                "with the table empty)")
        self._update_status()

    def action_toggle_objects(self) -> None:
        self.objects_filter = next_object_filter(self.objects_filter)
        self._control({"objects": self.objects_filter})
        self._update_status()

    def action_learn_background(self) -> None:
        """The shown frame becomes the empty table's: used at once, saved for the next sessions."""
        from vision.background import Background, save_background

        if self.result is None:
            self._show_background_line("[red]learn background: no frame yet (nothing learned)[/]")
            return
        background = Background.from_frame(self.result.color)
        self.background, self.pending_background = background, None
        self._control({"background": background})
        rows, cols = background.shape
        path = self.background_path
        if path is None:
            saved = "not saved (no file for it)"
        else:
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                save_background(background, path)
                saved = "saved"
            except (RhinoError, OSError) as exc:
                saved = f"[red]not saved: {shown(exc)}[/] (used until the app ends)"
        self._show_background_line(f"background: learned {cols}x{rows}, {saved}; "
                                   f"{keymap.VISION_THRESHOLD_KEY} for the background mode")
        self.post_message(PaneLog(f"vision: background learned ({cols}x{rows})"
                                  + (f", saved to {shown(path)}" if saved == "saved" else f", {saved}")))
        self._update_status()

    # ------------------------------------------------------------ at start
    def load_saved_background(self, path: Path) -> None:
        """The background saved by an earlier session, if there is one (a bad file is only reported)."""
        from vision.background import load_background

        self.background_path = path
        if not path.exists():
            return
        try:
            self.pending_background = load_background(path)
        except RhinoError as exc:
            self._show_background_line(f"[red]background not loaded: {shown(exc)}[/]; "
                                       f"{keymap.VISION_LEARN_BACKGROUND_KEY} learns it again")
            self.post_message(PaneLog(f"vision: background not loaded: {shown(exc)}"))
            return
        if self.result is not None:
            self._frame_size_known(self.result.gray.shape)

    def _frame_size_known(self, shape: tuple[int, ...]) -> None:
        """A frame of a new size: use the loaded background if it fits; the block edge again."""
        from vision.errors import VisionError

        self._send_block_edge()
        background, self.pending_background = self.pending_background, None
        if background is None:
            return
        try:
            background.check_fits(shape, f"the saved background {self.background_path}")
        except VisionError as exc:
            self._show_background_line(f"[red]background not used: {shown(exc)}[/] "
                                       f"({keymap.VISION_LEARN_BACKGROUND_KEY})")
            self.post_message(PaneLog(f"vision: background not used: {shown(exc)}"))
            return
        self.background = background
        self._control({"background": background})
        rows, cols = background.shape
        self._show_background_line(f"background: loaded {cols}x{rows}; "
                                   f"{keymap.VISION_LEARN_BACKGROUND_KEY} learns it again")
        self.post_message(PaneLog(f"vision: background loaded from {shown(self.background_path)}"))

    # ------------------------------------------------------------ the calibration's block size
    def _send_block_edge(self) -> None:
        """The blocks' edge in pixels from the calibration in use (None: none, or it does not fit)."""
        cal, edge = self.calibration, None
        fits = self.result is None or (cal is not None
                                       and (cal.rows_px, cal.cols_px) == self.result.gray.shape[:2])
        if cal is not None and cal.world is not None and self.block_size_cm and fits:
            edge = cal.block_edge_px(self.block_size_cm)
        if edge != self.block_edge_px:
            self.block_edge_px = edge
            self._control({"block_edge_px": edge})

    def filters_status(self) -> str:
        """The status line of the modes, with their keys.

        >>> f = VisionFilters(); f._init_filters(); f.filters_status()
        'threshold otsu (t), objects any (o)'
        """
        return (f"threshold {self.threshold_mode} ({keymap.VISION_THRESHOLD_KEY}), "
                f"objects {self.objects_filter} ({keymap.VISION_OBJECTS_KEY})")
