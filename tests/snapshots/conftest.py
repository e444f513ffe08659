"""Snapshot tests wait for events as the functional tests do (tests/pilot_waits.py).

Except the replay timeline's: its picture (pinned with Textual's idle waits) comes out
different under the event waits in a detail not yet tracked down (the header's replay
position is the same), so it keeps Textual's own waits until that is understood.
"""

import pytest

from tests.pilot_waits import patch_pilot_idle

KEEPS_TEXTUAL_WAITS = ("tests.snapshots.test_timeline_snapshot", "test_timeline_snapshot")


@pytest.fixture(autouse=True)
def _pilot_waits_for_events(request, monkeypatch):
    if request.module.__name__ not in KEEPS_TEXTUAL_WAITS:
        patch_pilot_idle(monkeypatch)
