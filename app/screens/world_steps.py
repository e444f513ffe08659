"""The world wizard's six steps as widgets (the screen, `world_wizard.py`, switches between them)."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.widgets import DataTable, Input, Static

from app import keymap
from app.safe_text import shown
from app.screens.world_model import Pick, block_under
from app.widgets.field import NumberField
from rhino.numbers import parse_decimal
from vision.calibration.errors import CalibrationError
from vision.calibration.lab_steps import (
    beta_step,
    theta_line_problem,
    theta_step,
    translation_problem,
    translation_step,
)

# The wizard's letter keys a number field hands on (a key meant as a command is never eaten
# by a field); not the jog keys (a mistyped letter must not move the arm) nor A (it does).
COMMANDS = (keymap.WIZARD_MODEL_KEY + keymap.WIZARD_NEW_FRAME_KEY + keymap.WIZARD_RULER_KEY + keymap.WIZARD_ADD_POINT_KEY
            + keymap.WIZARD_SET_OUT_KEY)


def compose_steps() -> ComposeResult:
    """One container a step, ids `step-<name>` as in `world_model.STEPS`."""
    with VerticalScroll(id="step-model"):
        yield Static("", id="model-text")
    with Vertical(id="step-beta"):
        yield Static(
            "Two blocks on the table, a measured distance apart. Choose them in the table "
            "(1 and 2, or enter / click on a row), then type the distance between their "
            "centres as the ruler gives it. On the simulator, "
            f"{keymap.WIZARD_SET_OUT_KEY} first sets out two blocks that serve steps 2 to 4 (see step 3).",
            classes="step-help")
        yield Static("", id="beta-pair", classes="pair")
        yield NumberField(placeholder="ruler distance between the centres, cm", id="beta-distance", commands=COMMANDS)
        yield Static("", id="beta-equation", classes="equation")
    with Vertical(id="step-theta"):
        yield Static(
            "Two blocks on a line parallel to the world y axis (figure 6.1): the same x_w. The camera's "
            "axes are turned by θ, so the line runs slanted across the image (figure 6.2). "
            "Choose them in the table (1 and 2). On the simulator "
            f"{keymap.WIZARD_SET_OUT_KEY} sets the blocks out so (single2 moves onto single1's line; "
            "`rhino-lab sim scene --lab6` lists them); on the robot, place them with the arm.",
            classes="step-help")
        yield Static("", id="theta-pair", classes="pair")
        yield Static("", id="theta-equation", classes="equation")
        yield Static("", id="theta-warning", classes="equation")
    with Vertical(id="step-translation"):
        yield Static(
            "Measure the world coordinates of two blocks' centres (from the robot's base "
            "frame). Choose the blocks (1 and 2), type x_w and y_w of each; the two model "
            "equations, with β and θ known, give T_x and T_y.", classes="step-help")
        yield Static("", id="translation-pair", classes="pair")
        with Horizontal(classes="inputs"):
            yield NumberField(placeholder="x_w 1 (cm)", id="t-x1", commands=COMMANDS)
            yield NumberField(placeholder="y_w 1 (cm)", id="t-y1", commands=COMMANDS)
            yield NumberField(placeholder="x_w 2 (cm)", id="t-x2", commands=COMMANDS)
            yield NumberField(placeholder="y_w 2 (cm)", id="t-y2", commands=COMMANDS)
        yield Static("", id="translation-equation", classes="equation")
        yield Static("", id="translation-warning", classes="equation")
    with VerticalScroll(id="step-inverse"):
        yield Static("", id="inverse-text")
    with Vertical(id="step-fit"):
        yield Static(
            "Any number of blocks: choose one in the table, type its world x, y (enter "
            f"adds it, or {keymap.WIZARD_ADD_POINT_KEY}), or jog the gripper over its peg and press "
            f"{keymap.WIZARD_RULER_KEY}: the robot is the ruler. "
            f"delete removes a point; {keymap.WIZARD_AUTO_KEY} calibrates automatically "
            "on the robot (escape stops).", classes="step-help")
        with Horizontal(classes="inputs"):
            yield NumberField(placeholder="x_w (cm)", id="fit-x", commands=COMMANDS)
            yield NumberField(placeholder="y_w (cm)", id="fit-y", commands=COMMANDS)
        yield DataTable(id="fit-points", cursor_type="row", zebra_stripes=True)
        yield Static("", id="fit-result", classes="equation")


class LabSteps:
    """The lab's steps 2 to 4 from the wizard's fields: each a `LabStep`, or the reason it is not one."""

    def _pair(self, step: str) -> tuple[Pick, Pick] | str:
        """The step's two blocks, or what is missing."""
        a, b = self.pairs[step]
        if self.frame is None:
            return "waiting for a camera frame"
        if a is None or b is None:
            return f"choose block {1 if a is None else 2} in the table (key {1 if a is None else 2})"
        if a.label == b.label or (a.row, a.col) == (b.row, b.col):
            return f"blocks 1 and 2 are the same block ({a.describe()}): choose two different blocks"
        return a, b

    def _pair_line(self, step: str) -> str:
        a, b = self.pairs[step]
        return f"block 1: {a.describe() if a else '-'}    block 2: {b.describe() if b else '-'}"

    def _number(self, field_id: str, name: str) -> float | str:
        text = self.query_one(f"#{field_id}", Input).value
        if not text.strip():
            return f"type {name}"
        try:
            return parse_decimal(text, name)
        except ValueError as exc:
            return str(exc)

    def _beta(self):
        pair = self._pair("beta")
        distance = self._number("beta-distance", "the distance between the centres (cm)")
        if isinstance(pair, str):
            return pair
        if isinstance(distance, str):
            return distance
        try:
            return beta_step((pair[0].row, pair[0].col), (pair[1].row, pair[1].col), distance)
        except CalibrationError as exc:
            return str(exc)

    def _theta(self):
        pair = self._pair("theta")
        if isinstance(pair, str):
            return pair
        try:
            return theta_step((pair[0].row, pair[0].col), (pair[1].row, pair[1].col))
        except CalibrationError as exc:
            return str(exc)

    def _translation(self):
        if "beta" not in self.results or "theta" not in self.results:
            return "β and θ first (steps 2 and 3)"
        pair = self._pair("translation")
        if isinstance(pair, str):
            return pair
        world = []
        for i in (1, 2):
            x = self._number(f"t-x{i}", f"x_w of block {i} (cm)")
            y = self._number(f"t-y{i}", f"y_w of block {i} (cm)")
            for v in (x, y):
                if isinstance(v, str):
                    return v
            world.append((x, y))
        beta = self.results["beta"].values["beta_px_per_cm"]
        theta = self.results["theta"].values["theta_deg"]
        origin = (self.frame.rows_px / 2, self.frame.cols_px / 2)
        pixels = [(p.row, p.col) for p in pair]
        self.translation_points = (tuple(pixels), tuple(world))
        try:
            return translation_step(beta, theta, origin, pixels, world)
        except CalibrationError as exc:
            return str(exc)


    # ------------------------------------------------------------ the steps' assumptions
    def _world_of(self, pick: Pick) -> tuple[float, float] | None:
        """A chosen block's world point where it is known: the simulator's world (through its
        true camera), else the x_w, y_w typed for the same block in step 4."""
        robot = self.lab.robot
        truth = robot.latest.truth if robot.latest is not None else None
        if truth is not None and getattr(robot.controller, "simulator", None) is not None and self.frame is not None:
            from vision.sim_view import simulated_camera

            camera = simulated_camera(robot.config, self.frame.rows_px, self.frame.cols_px)
            return block_under(pick, [b for b in truth.blocks if not b.held], camera,
                               robot.config.scene.block_size_cm)
        for slot, chosen in enumerate(self.pairs["translation"], start=1):
            if chosen is not None and (chosen.row, chosen.col) == (pick.row, pick.col):
                x = self._number(f"t-x{slot}", "x")
                y = self._number(f"t-y{slot}", "y")
                if not isinstance(x, str) and not isinstance(y, str):
                    return x, y
        return None

    def theta_warning(self) -> str:
        """Step 3's warning when the chosen blocks are known not to be on a line parallel to y."""
        pair = self._pair("theta")
        if isinstance(pair, str) or "theta" not in self.results:
            return ""
        world = [self._world_of(p) for p in pair]
        if None in world:
            return ""
        problem = theta_line_problem(*world)
        if problem and getattr(self.lab.robot.controller, "simulator", None) is not None:
            problem += f"; {keymap.WIZARD_SET_OUT_KEY} sets the simulator's blocks out so"
        return problem

    def translation_warning(self) -> str:
        """Step 4's warning when its two blocks disagree about T (so beta or theta is off)."""
        step = self.results.get("translation")
        return translation_problem(step) if step is not None else ""

    def show_warnings(self) -> None:
        for step, text in (("theta", self.theta_warning()), ("translation", self.translation_warning())):
            widget = self.query_one(f"#{step}-warning", Static)
            widget.update(f"[yellow]warning: {shown(text)}[/]" if text else "")
            widget.display = bool(text)  # no blank line under the equation when all is well
