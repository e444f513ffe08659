"""The footer in replay: the replay's keys (play/pause, seek, rate, step, markers, export).

A live footer shows the focused pane's keys ("H Hard home  l Learn  p Play"),
which do nothing in replay. This one shows the keys the replay answers,
whatever has the focus, in a fixed order, one key an action (the shortest,
where an action has two: `,` before `ctrl+left`).

>>> footer_label("replay('toggle')", "Replay play/pause"), footer_label("export_window", "Export window")
('Play/pause', 'Export window')
>>> footer_label("jog('F', 1)", "F+") is None
True
"""

from __future__ import annotations

from textual.app import ComposeResult
from textual.binding import Binding
from textual.widgets import Footer
from textual.widgets._footer import FooterKey  # the stock key cell (Footer's own)

# Action -> its short label, in footer order. Other `replay(...)` actions and any
# export action show too, after these, with their binding's description. (The zoom
# keys are in the help: the footer must keep room for them all at 120 columns.)
REPLAY_FOOTER_LABELS: dict[str, str] = {
    "replay('toggle')": "Play/pause",
    "replay('back')": "-5 s",
    "replay('forward')": "+5 s",
    "replay('slower')": "Slower",
    "replay('faster')": "Faster",
    "replay('step')": "Step",
    "timeline_marker(-1)": "Prev mark",
    "timeline_marker(1)": "Next mark",
    "toggle_plot": "Plot",
    "help": "Help",
    "quit": "Quit",
}


def footer_label(action: str, description: str) -> str | None:
    """The label `action` shows with in the replay footer, or None if it does not show."""
    if action in REPLAY_FOOTER_LABELS:
        return REPLAY_FOOTER_LABELS[action]
    if action.startswith("replay(") or "export" in action:
        return description or action
    return None


def _order(action: str) -> float:
    keys = list(REPLAY_FOOTER_LABELS)
    return keys.index(action) if action in keys else len(keys) - 2.5  # before help and quit


class ReplayFooter(Footer):
    """`Footer` with the replay's keys instead of the focused pane's."""

    def compose(self) -> ComposeResult:
        if not self._bindings_ready:
            return
        chosen: dict[str, tuple[Binding, bool, str]] = {}
        for _node, binding, enabled, tooltip in self.screen.active_bindings.values():
            if footer_label(binding.action, binding.description) is None:
                continue
            old = chosen.get(binding.action)
            if old is None or len(binding.key) < len(old[0].key):
                chosen[binding.action] = (binding, enabled, tooltip)
        self.styles.grid_size_columns = len(chosen)
        for action in sorted(chosen, key=_order):
            binding, enabled, tooltip = chosen[action]
            yield FooterKey(
                binding.key,
                self.app.get_key_display(binding),
                footer_label(action, binding.description) or "",
                binding.action,
                disabled=not enabled,
                tooltip=tooltip,
            ).data_bind(compact=Footer.compact)
