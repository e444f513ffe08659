"""The main screen's pendant and program player (lab 1): the pendant's keys as the session's commands (a mixin).

A key of the Pendant pane (or the same command from the palette) becomes the
session's command, which records the press (`LabSession.jog`, `store_step`,
`program_control`, ...); here is what the screen says of it: a refusal, a
joint limit (said once a hold: `SaidOnce`), the slip's warning, the player's end.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from app import keymap
from app.panes.pendant import PendantPane, PendantRequest
from app.safe_text import shown, shown_name
from app.screens.messages import PlayerUpdate

if TYPE_CHECKING:
    from app.lab.program_session import ProgramSession
    from app.lab.session import LabSession, Outcome
    from app.screens.notices import SaidOnce


class PendantRoutes:
    """For `MainScreen`: reads only what it declares, and textual's `Screen` (`query_one`, `notify`).
    (Plain `on_` handlers: `@on` is not seen on a mixin.)"""

    lab: LabSession
    programs: ProgramSession
    said: SaidOnce
    log_line: Callable[..., None]
    notify_once: Callable[..., None]
    show_program: Callable[..., None]

    def on_pendant_request(self, request: PendantRequest) -> None:
        self.handle_pendant(request)

    def handle_pendant(self, request: PendantRequest) -> None:
        """A pendant key: the session's command (which records the press), then what it says."""
        action, lab = request.action, self.lab
        if action == "jog":
            self.show_jog_note(lab.jog(request.motor, request.counts))
        elif action in ("grip", "ungrip", "soft_home"):
            getattr(lab, action)()
        elif action == "hard_home":
            lab.hard_home()
            if self.query_one(PendantPane).learning:
                self.notify("hard home is not a program step (as on the pendant); soft home is")
        elif action == "store":
            self.store_step()
        elif action == "cartesian":
            self.query_one(PendantPane).show_cartesian_error(lab.cartesian_jog(request.axis, request.amount))
        elif action in ("play", "pause", "step", "stop"):
            self.player_control(action)
        else:
            lab.record_press(action, request.describe())
            if action == "acknowledge_slip":
                self.acknowledge_slip()
        if trimmed := lab.take_jog_trim_note():  # a held jog key outran the arm: once a hold
            self.log_line(f"[dim]{shown(trimmed)}[/]")

    def say(self, outcome: Outcome) -> None:
        """A command's words: a notice, and a Log line when it is to be kept (a refusal in yellow)."""
        if not outcome.text:
            return
        text = shown(outcome.text)
        if outcome.logged:
            self.log_line(text if outcome.ok else f"[yellow]{text}[/]")
        self.notify(text, severity=outcome.severity)

    def acknowledge_slip(self) -> None:
        """The slip's warning was seen: it goes; the counts stay off the arm until a hard home."""
        pendant = self.query_one(PendantPane)
        if not pendant.slip_text:
            self.notify("no slip to acknowledge")
            return
        pendant.show_slip("")
        text = (f"slip acknowledged: the counts may still be off the arm; hard home "
                f"({keymap.HARD_HOME_KEY}) re-zeroes them")
        self.log_line(f"[yellow]{text}[/]")
        self.notify(text, severity="warning")

    def toggle_go_on_after_missed_grip(self) -> None:
        """The palette's choice: a grip step that closes on nothing stops the play, or is noted."""
        programs = self.programs
        programs.go_on_after_missed_grip = not programs.go_on_after_missed_grip
        text = ("a grip step that closes on nothing is now noted in the Log and the play goes on"
                if programs.go_on_after_missed_grip else
                "a grip step that closes on nothing now stops the play (the default)")
        self.log_line(f"program: {text}")
        self.notify(text)

    def show_jog_note(self, note: str) -> None:
        """A jog stopped at a limit: said once (a held key repeats it many times a second)."""
        if self.said.new_jog_note(note):
            self.log_line(f"[yellow]{note}[/]")
        if note:
            self.notify_once(note.split(": ", 1)[1], title="Joint limit", severity="warning")

    def store_step(self) -> None:
        """Enter in learn mode: the session stores what was done last, or the counts."""
        if self.programs.loading is None and not self.query_one(PendantPane).learning:
            self.lab.record_press("store", "store")
            self.notify("learn mode is off: press l first, then enter to store a step")
            return
        outcome = self.lab.store_step()
        self.say(outcome)
        if outcome.ok:
            self.show_program()

    def arm_busy(self, asking: str) -> str | None:
        """Why `asking` may not start now (the session's arbiter: one run at a time), or None."""
        return self.lab.arm_busy(asking)

    def player_control(self, action: str) -> None:
        """play | pause | step | stop the program (the pendant's keys and the palette)."""
        self.say(self.lab.program_control(action))

    def on_player_update(self, message: PlayerUpdate) -> None:
        state = message.state  # kept and recorded by the session already
        self.show_program()
        if state.state in ("done", "stopped", "failed"):
            self.log_line(f"program {shown_name(state.name)}: {shown(state.message)}")
            if state.state == "failed":
                self.notify(shown(state.message), severity="error", timeout=8)
