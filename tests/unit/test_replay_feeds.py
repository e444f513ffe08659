"""The replay's state at a time: what the panes rebuild from after a seek."""

from app.lab.activity_log import LOG_PANE_NAME
from app.lab.replay_feeds import ReplayIndex, hanoi_state, program_from_listing
from recordings.recorder import Recorder
from rhino.topics.bus import LOG, PROGRAM, RUN_LISTING, Bus
from rhino.topics.messages import LogLine, ProgramRun, RunListing

S = 10**9


def record(tmp_path, messages):
    bus = Bus()
    rec = Recorder(tmp_path / "s.mcap")
    rec.start(bus)
    for t, topic, msg in messages:
        bus.publish(topic, msg, t)
    return rec.stop()


def test_the_state_before_t_has_the_pane_lines_the_newest_listing_and_progress(tmp_path):
    path = record(tmp_path, [
        (1 * S, LOG, LogLine("connected", name=LOG_PANE_NAME)),
        (2 * S, LOG, LogLine("a service line the pane words its own way")),
        (3 * S, RUN_LISTING, RunListing("program", "lab1", ("move B=0 C=10", "close gripper"))),
        (4 * S, PROGRAM, ProgramRun("lab1", "step", 1, 2, "step 2 of 2 (close gripper)")),
        (5 * S, RUN_LISTING, RunListing("hanoi", "hanoi", (), 3, 1, 3)),
        (6 * S, PROGRAM, ProgramRun("hanoi", "step", 2, 7, "move 3 of 7")),
    ])
    index = ReplayIndex(path)
    try:
        assert index.missing == ""
        early = index.state_at(3 * S)  # strictly before: the listing at 3 s is not in yet
        assert [e.message.text for e in early.log] == ["connected"]
        assert early.program is None and early.hanoi is None
        late = index.state_at(7 * S)
        assert program_from_listing(late.program).steps[1].kind == "grip"
        assert late.program_run.step_index == 1
        state = hanoi_state(late.hanoi, late.hanoi_run)
        assert (state.moves_done, state.total, state.towers) == (2, 7, ((3,), (2,), (1,)))
    finally:
        index.close()


def test_an_older_recording_without_listings_replays_with_a_note(tmp_path):
    path = record(tmp_path, [(1 * S, LOG, LogLine("old line")),
                             (2 * S, PROGRAM, ProgramRun("lab1", "end", 2, 2, "done"))])
    index = ReplayIndex(path)
    try:
        assert "no /rhino/run_listing" in index.missing
        state = index.state_at(3 * S)
        assert [e.message.text for e in state.log] == ["old line"]  # no pane names: every line
        assert state.program is None and state.program_run is None
    finally:
        index.close()
