"""True pixels (issue 16): the Vision pane draws through textual-image where the terminal can, text elsewhere.

No terminal here has Kitty graphics, so a test double reports the capability:
`pixel_view._support` as `detect()` would set it in Kitty, and the library's
escape-sequence writer records what it would send instead of writing it.
"""

import pytest
from textual.widgets import Static
from textual_image.renderable import tgp
from textual_image.widget import SixelImage, TGPImage

from app.panes.vision import VisionPane
from app.widgets import pixel_view
from app.widgets.image_view import PIXEL_FRAME_PERIOD_S, ImageView, cell_to_pixel, pixel_to_cell

CELL_PX = (10, 20)


class Sent(list):
    """The Kitty graphics messages the library would write, and its renderables (each frame makes one)."""

    renderables: list


@pytest.fixture
def kitty(monkeypatch):
    """The terminal reports Kitty graphics; the image messages are kept, not written."""
    sent = Sent()
    sent.renderables = []

    class Recorded(tgp.Image):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            sent.renderables.append(self)

    monkeypatch.setattr(tgp, "_send_tgp_message", lambda payload=None, **keys: sent.append(keys))
    monkeypatch.setattr(TGPImage, "_Renderable", Recorded)
    monkeypatch.setattr(pixel_view, "_support", pixel_view.PixelSupport("kitty", TGPImage, CELL_PX))
    return sent


async def open_views(app, pilot, wait_for):
    await pilot.press("f3")
    await wait_for(pilot, lambda: app.query_one(VisionPane).result is not None, what="a processed frame")
    view = app.query_one("#view-color", ImageView)
    await wait_for(pilot, lambda: view.pixel_layer is None or view.pixel_layer.image is not None,
                   what="the image given to the pixel layer")
    await pilot.pause(0.2)
    return view


async def test_with_kitty_graphics_the_views_draw_the_full_frame_through_the_library_and_p_switches(
        kitty, make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        view = await open_views(app, pilot, wait_for)
        result = app.query_one(VisionPane).result
        rows, cols = result.gray.shape
        assert (rows, cols) == (480, 640)
        for v in app.query(ImageView):
            assert v.pixels and isinstance(v.pixel_layer, TGPImage)
        layer = view.pixel_layer
        # The library gets the whole frame, not a mosaic: it scales it to the terminal's pixels.
        assert layer.image.size == (cols, rows)
        drawn = kitty.renderables
        assert drawn and all((r._image_data.width, r._image_data.height) == (cols, rows) for r in drawn)
        # It sits on the fitted cells (aspect kept with the cell's real size), placed there.
        fit = view.fit
        assert fit.height_px == 2 * fit.height
        assert (layer.region.x - view.content_region.x, layer.region.y - view.content_region.y) == (fit.x0, fit.y0)
        assert layer.region.size == (fit.width, fit.height)
        assert abs(fit.width * CELL_PX[0] / (fit.height * CELL_PX[1]) - cols / rows) < 0.1
        # Sent to the terminal (PNG) and placed on exactly those cells.
        assert any(m.get("f") == 100 for m in kitty)
        assert (fit.width, fit.height) in {(m["c"], m["r"]) for m in kitty if m.get("a") == "p"}
        # The text strips are blank: no half blocks under the image.
        assert "▀" not in "".join(strip.text for strip in view.build_strips())

        # A click maps to the pixel under it (a cell-only report: the cell's centre) ...
        camera = app.main_screen.camera
        camera.pause()  # on one frame: the click and its mark need no new ones (nor their waits)
        await pilot.pause(0.2)
        vp = app.query_one(VisionPane)
        obj = vp.result.objects[0]
        cell = pixel_to_cell(fit, *obj.centroid_rc)
        row, col = cell_to_pixel(fit, *cell)
        await pilot.click("#view-color", offset=(cell[0] + 1, cell[1] + 1))  # +1: the border
        await pilot.pause()
        assert f"(row {row}, col {col})" in vp.last_click
        # ... and the mark is drawn into the image at that pixel, not as a glyph over a cell.
        assert view.marker_rc == (row, col)
        assert "╋" not in view.render_line(cell[1]).text
        assert view.pixel_layer.image.getpixel((col + fit.cols_px // fit.width, row)) == (255, 0, 255)

        # New frames reach the library at most every PIXEL_FRAME_PERIOD_S (each costs an encoding).
        camera.resume()
        made, shown = len(kitty.renderables), vp.shown_count
        await pilot.pause(1.0)
        per_view = (len(kitty.renderables) - made) / 4
        assert vp.shown_count > shown and per_view <= 1.0 / PIXEL_FRAME_PERIOD_S + 2
        camera.pause()

        # p: the text views; p again: true pixels.
        await pilot.press("p")
        await pilot.pause(0.2)
        assert all(not v.pixels and v.pixel_layer is None for v in app.query(ImageView))
        assert not view.query(TGPImage)
        assert "▀" in "".join(strip.text for strip in view.build_strips())
        await pilot.press("p")
        await pilot.pause(0.2)
        assert all(isinstance(v.pixel_layer, TGPImage) for v in app.query(ImageView))
        assert view.pixel_layer.image.size == (640, 480)


async def test_sixel_draws_through_the_librarys_sixel_widget(monkeypatch, make_test_app, wait_for):
    monkeypatch.setattr(pixel_view, "_support", pixel_view.PixelSupport("sixel", SixelImage, CELL_PX))
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        view = await open_views(app, pilot, wait_for)
        assert isinstance(view.pixel_layer, SixelImage)
        assert view.pixel_layer.image.size == (640, 480)


async def test_without_the_capability_the_views_stay_text_and_p_says_why(monkeypatch, make_test_app, wait_for):
    monkeypatch.setattr(pixel_view, "_support", None)
    monkeypatch.setattr(pixel_view, "_reason", "")
    assert pixel_view.detect({"TMUX": "/tmp/tmux-0/default,1,0", "TERM": "tmux-256color",
                              "KITTY_WINDOW_ID": "1"}) is None
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        view = await open_views(app, pilot, wait_for)
        app.main_screen.camera.pause()  # one frame is enough here
        assert not view.pixels and not view.query(TGPImage)
        assert "▀" in "".join(strip.text for strip in view.build_strips())
        await pilot.press("p")
        await pilot.pause(0.2)
        assert not any(v.pixels for v in app.query(ImageView))
        notes = [str(n.message) for n in app._notifications]
        assert any("true pixels are not available here: inside tmux or screen, which" in n for n in notes), notes
        assert app.query_one("#vision-problem", Static).content == ""


def test_detect_uses_the_library_when_asked(monkeypatch):
    monkeypatch.setattr(pixel_view, "_support", None)
    monkeypatch.setattr(pixel_view, "_reason", "")
    found = pixel_view.detect({"RHINO_LAB_PIXELS": "kitty", "TMUX": "x"})  # asked for, even in tmux
    assert found is pixel_view.support()
    assert found.protocol == "kitty" and found.widget is TGPImage
    assert all(v > 0 for v in found.cell_px)
    found = pixel_view.detect({"RHINO_LAB_PIXELS": "sixel"})
    assert found.widget is SixelImage


def test_detect_falls_back_and_says_why(monkeypatch):
    monkeypatch.setattr(pixel_view, "_support", None)
    monkeypatch.setattr(pixel_view, "_reason", "")
    # Not a terminal (the test's output is captured): the library is not even asked.
    assert pixel_view.detect({"TERM": "xterm-kitty"}) is None
    assert pixel_view.reason() == "the output is not a terminal"
    assert pixel_view.detect({"RHINO_LAB_PIXELS": "on"}) is None
    assert pixel_view.reason() == "RHINO_LAB_PIXELS=on: expected one of auto, kitty, sixel, off (text views used)"
    assert pixel_view.detect({"RHINO_LAB_PIXELS": "off", "KITTY_WINDOW_ID": "3"}) is None
