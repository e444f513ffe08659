"""Starting the terminal app: one `make_app()` for the CLI and the tests."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rhino.config import RobotConfig

if TYPE_CHECKING:
    from app.cli.context import CliContext
    from app.tui import RhinoLabApp


def make_app(config: RobotConfig) -> RhinoLabApp:
    """The app for a robot config; everything it drives is passed in here."""
    from app.tui import RhinoLabApp

    return RhinoLabApp(config=config)


def run_app(ctx: CliContext) -> int:
    app = make_app(ctx.config)
    app.run()
    return app.return_code or 0
