"""The arm drawn in its plane (side view) and from above (top view)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from rich.color import Color, ColorParseError
from rich.text import Text
from textual.reactive import reactive
from textual.widget import Widget

from app.widgets.canvas import BrailleCanvas
from rhino.model.arm import Arm, frame_origins_world

_COLOUR_NAMES = {"orange": "dark_orange", "purple": "medium_purple", "pink": "hot_pink", "brown": "orange4"}


def terminal_colour(name: str) -> str:
    """A colour rich can draw: the name itself, a close one, or white."""
    candidate = _COLOUR_NAMES.get(name.lower(), name.lower())
    try:
        Color.parse(candidate)
    except ColorParseError:
        return "white"
    return candidate


@dataclass(frozen=True)
class BlockDrawing:
    """A block as the views draw it: centre (world cm), edge (cm), colour, label."""

    x_cm: float
    y_cm: float
    z_cm: float
    size_cm: float
    colour: str
    label: str = ""


@dataclass(frozen=True)
class ArmScene:
    """What both views draw: reported angles, the true ones if they differ, blocks."""

    angles_deg: tuple[float, ...]
    true_angles_deg: tuple[float, ...] | None = None
    blocks: tuple[BlockDrawing, ...] = ()
    gripper_closed: bool = False


def scene_is_finite(scene: ArmScene) -> bool:
    """Every number the views draw is finite (a NaN would end the drawing with an error).

    >>> scene_is_finite(ArmScene((0.0,) * 5)), scene_is_finite(ArmScene((float("nan"),) + (0.0,) * 4))
    (True, False)
    """
    numbers = [*scene.angles_deg, *(scene.true_angles_deg or ())]
    for b in scene.blocks:
        numbers += [b.x_cm, b.y_cm, b.z_cm, b.size_cm]
    return all(math.isfinite(v) for v in numbers)


class _Projection:
    """World cm to canvas dots, keeping dots square (a Braille dot is ~square)."""

    def __init__(self, canvas: BrailleCanvas, h_range: tuple[float, float], v_range: tuple[float, float]):
        span_h = h_range[1] - h_range[0]
        span_v = v_range[1] - v_range[0]
        self.scale = min((canvas.width - 1) / span_h, (canvas.height - 1) / span_v)
        self.h0 = h_range[0] - ((canvas.width - 1) / self.scale - span_h) / 2
        self.v1 = v_range[1] + ((canvas.height - 1) / self.scale - span_v) / 2

    def __call__(self, h: float, v: float) -> tuple[float, float]:
        return (h - self.h0) * self.scale, (self.v1 - v) * self.scale


class ArmView(Widget):
    """One view of the arm; `view` is "side" or "top"."""

    scene: reactive[ArmScene | None] = reactive(None)

    def __init__(self, arm: Arm, view: str, **kwargs) -> None:
        super().__init__(**kwargs)
        self.arm = arm
        self.view = view
        base = arm.config.base_origin_cm
        self._base = np.asarray(base)

    def render(self) -> Text:
        width, height = self.size.width, self.size.height
        canvas = BrailleCanvas(width, max(1, height - 1))
        scene = self.scene
        title = "side view (arm plane)" if self.view == "side" else "top view"
        if scene is None:
            return Text(title + "\nwaiting for the controller...", style="dim")
        if not scene_is_finite(scene):  # a hostile recording or station: shown as bad, never drawn
            return Text(title + "\nworld: not finite values in this message", style="yellow")
        if self.view == "side":
            self._draw_side(canvas, scene)
        else:
            self._draw_top(canvas, scene)
        out = Text(title, style="bold")
        out.append("\n")
        out.append_text(canvas.to_text())
        return out

    # ------------------------------------------------------------ side view
    def _draw_side(self, canvas: BrailleCanvas, scene: ArmScene) -> None:
        project = _Projection(canvas, (-30.0, 65.0), (-3.0, 72.0))
        t1 = math.radians(scene.angles_deg[0])
        direction = np.array([math.cos(t1), math.sin(t1)])

        def plane(p: np.ndarray) -> tuple[float, float]:
            return project(float((p[:2] - self._base[:2]) @ direction), float(p[2]))

        x0, y0 = project(-30.0, 0.0)
        x1, _ = project(65.0, 0.0)
        canvas.line(x0, y0, x1, y0, "grey50")  # the table
        bx, by = project(-4.0, 0.0)
        bx1, by1 = project(4.0, 8.0)
        canvas.rect(bx, by, bx1, by1, "grey62")  # the base
        for block in scene.blocks:
            centre = np.array([block.x_cm, block.y_cm, block.z_cm])
            h, v = plane(centre)
            half = block.size_cm / 2 * project.scale
            rel = centre[:2] - self._base[:2]
            off_plane = abs(float(direction[0] * rel[1] - direction[1] * rel[0]))
            style = terminal_colour(block.colour) if off_plane < 6.0 else "grey35"
            canvas.rect(h - half, v - half, h + half, v + half, style)
        if scene.true_angles_deg is not None:
            self._draw_links(canvas, plane, scene.true_angles_deg, "grey42")
        self._draw_links(canvas, plane, scene.angles_deg, "bold bright_white", scene.gripper_closed)

    def _draw_links(self, canvas, to_canvas, angles_deg, style: str, closed: bool = False) -> None:
        points = frame_origins_world(self.arm, angles_deg)
        coords = [to_canvas(p) for p in points]
        styles = ["grey62", "cyan", "cyan", "yellow", "yellow"]
        for i in range(len(coords) - 1):
            link_style = style if style.startswith("grey") else styles[i]
            canvas.line(*coords[i], *coords[i + 1], link_style)
        tip_x, tip_y = coords[-1]
        canvas.label(tip_x, tip_y, "●" if closed else "○", "bold magenta" if not style.startswith("grey") else style)

    # ------------------------------------------------------------- top view
    def _draw_top(self, canvas: BrailleCanvas, scene: ArmScene) -> None:
        bx, by = float(self._base[0]), float(self._base[1])
        project = _Projection(canvas, (bx - 20.0, bx + 50.0), (by - 35.0, by + 35.0))

        def top(p: np.ndarray) -> tuple[float, float]:
            # World x to the right, world y up the screen.
            return project(float(p[0]), float(p[1]))

        cx, cy = top(self._base)
        radius = 5.0 * project.scale
        for k in range(24):
            a0, a1 = 2 * math.pi * k / 24, 2 * math.pi * (k + 1) / 24
            canvas.line(cx + radius * math.cos(a0), cy + radius * math.sin(a0),
                        cx + radius * math.cos(a1), cy + radius * math.sin(a1), "grey62")
        for block in scene.blocks:
            h, v = top(np.array([block.x_cm, block.y_cm, 0.0]))
            half = block.size_cm / 2 * project.scale
            colour = terminal_colour(block.colour)
            canvas.rect(h - half, v - half, h + half, v + half, colour, fill=True)
            if block.label:
                canvas.label(h, v, block.label, "bold black on " + colour)
        if scene.true_angles_deg is not None:
            self._draw_links(canvas, top, scene.true_angles_deg, "grey42")
        self._draw_links(canvas, top, scene.angles_deg, "bold bright_white", scene.gripper_closed)
