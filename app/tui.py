"""The Textual app. For now: the robot model summary; the panes come later."""

from __future__ import annotations

from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.widgets import DataTable, Footer, Header, Static

from rhino.arm import Arm
from rhino.config import RobotConfig


class RhinoLabApp(App[None]):
    CSS_PATH = "tui.tcss"
    TITLE = "rhino-lab"
    BINDINGS = [
        Binding("q", "quit", "Quit"),
        Binding("ctrl+q", "quit", "Quit", show=False),
    ]

    def __init__(self, config: RobotConfig) -> None:
        super().__init__()
        self.config = config
        self.arm = Arm(config)

    def compose(self) -> ComposeResult:
        yield Header()
        yield Static(f"{self.config.name}  ({self.config.source})", id="robot-name")
        yield DataTable(id="dh-table", cursor_type="none")
        yield DataTable(id="motor-table", cursor_type="none")
        yield Static(id="home-pose")
        yield Footer()

    def on_mount(self) -> None:
        self.sub_title = self.config.name
        dh = self.query_one("#dh-table", DataTable)
        dh.add_columns("joint", "a (cm)", "alpha (deg)", "d (cm)", "theta offset (deg)", "limits (deg)")
        limits = self.config.limits_deg or [None] * self.config.dh.dof
        for i, (row, lim) in enumerate(zip(self.config.dh.rows, limits, strict=True), start=1):
            lim_text = f"[{lim[0]:g}, {lim[1]:g}]" if lim else "lab ranges"
            dh.add_row(str(i), f"{row.a_cm:g}", f"{row.alpha_deg:g}", f"{row.d_cm:g}",
                       f"{row.theta_offset_deg:g}", lim_text)
        motors = self.query_one("#motor-table", DataTable)
        motors.add_columns("motor", "drives", "follows", "counts/deg", "speed (counts/s)")
        for letter, m in self.config.motors.items():
            follows = " + ".join(f"theta{j}" for j in m.follows)
            motors.add_row(letter, m.drives, follows, f"{m.counts_per_deg:g}", f"{m.speed_counts_per_s:g}")
        home = self.arm.fk(self.config.home_deg)
        x, y, z = home.position_world_cm
        self.query_one("#home-pose", Static).update(
            f"Hard home: theta = {tuple(round(a, 2) for a in self.config.home_deg)} deg; "
            f"tool at ({x:.2f}, {y:.2f}, {z:.2f}) cm (world), pitch {home.pitch_deg:.1f} deg"
        )
