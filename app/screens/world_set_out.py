"""The world wizard's set-out (L): the simulator's blocks placed as lab 6's steps need them.

Step 3 (theta) needs two blocks on a line parallel to the world y axis, and the
default scene has none; `rhino.sim.lab6` says where they go, `RobotLink.set_out_lab6`
rebuilds the simulator's world through the Hanoi pane's reset-scene path (refused on
a real robot, with what to do with the arm). The wizard then waits for a frame read
wholly after the change.
"""

from __future__ import annotations

from app.lab.notes import note
from app.safe_text import shown
from rhino.errors import RhinoError
from rhino.sim.lab6 import lab6_single_blocks


class LabSetOut:
    """The set-out action of the world wizard (a mixin: `lab`, `feed`, `pairs` are the wizard's)."""

    def action_set_out(self) -> None:
        """The simulator's blocks set out for the lab's steps (refused on a robot, with what to do)."""
        problem = self.lab.robot.set_out_lab6()
        if problem:
            self.notify(shown(problem), severity="warning", timeout=10)
            note(self.lab, problem, "warning")
            return
        colour = self._colour_on()
        # Steps 3 and 4 choose blocks for where they stand, and some moved; step 2's pixels and
        # distance are still a measurement of the same camera.
        for step in ("theta", "translation"):
            self.pairs[step], self.next_slot[step] = [None, None], 0
        singles = ", ".join(f"single{i} ({x:.2f}, {y:.2f})"
                            for i, (x, y) in enumerate(lab6_single_blocks(self.lab.robot.config.scene), start=1))
        text = (f"the blocks are set out for lab 6: {singles} cm, on a line parallel to the world y axis; "
                f"the tower restacked{colour}; choose the blocks of steps 3 and 4 in the new frame")
        note(self.lab, text)
        self.action_new_frame(text)
        self.recompute()

    def _colour_on(self) -> str:
        """Colour mode on (the Vision pane's c): the yellow single1 is lost against the white
        board in grey; what was done, for the status line."""
        camera = self.lab.camera.worker
        if camera is None or camera.params.color_mode:
            return ""
        try:
            camera.set_params(color_mode=True)
        except RhinoError as exc:
            return f"; colour mode could not be turned on ({exc})"
        return "; colour mode on (the Vision pane's c) so the light blocks are found"
