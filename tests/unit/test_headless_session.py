"""app/lab/headless.py's `open_session`: a failure inside the `with` block still stops the runs,
closes the service, finishes the recording and forgets the session's own simulator."""

import contextlib

import pytest

from app.lab.headless import open_session, own_simulator, wait_for
from app.lab.settings import AppSettings
from rhino.config import load_default_config
from rhino.sim import get_simulator


class Boom(Exception):
    pass


def _settings(tmp_path, **kw):
    return AppSettings(sim_clock="fast", poll_s=0.05, record_dir=tmp_path, camera="off",
                       calibration_path=tmp_path / "none.toml", **kw)


def test_a_failure_inside_still_closes_the_service_finishes_the_recording_and_forgets_the_simulator(tmp_path):
    config = load_default_config()
    with pytest.raises(Boom), open_session(config, _settings(tmp_path, record=True)) as opened:
        lab, sim = opened.lab, opened.simulator
        assert sim is not None and get_simulator(sim.name) is sim  # its own simulator, served by name
        assert lab.jog("F", 20) == "" and lab.wait_jogs(60.0) and lab.robot.jog_error is None
        assert lab.session_bus.recording_path is not None
        raise Boom
    service = lab.robot.service
    assert service._closing.is_set() and not service._thread.is_alive()  # closed, its thread ended
    path, problem = opened.recorded
    assert problem == "" and path is not None and path.suffix == ".mcap" and path.exists()
    assert list(tmp_path.glob("*.part")) == []  # finished, not left half-written
    assert get_simulator(sim.name) is None


def test_the_callers_recorder_and_watcher_are_left_in_order(tmp_path):
    config = load_default_config()
    events = []

    @contextlib.contextmanager
    def recorder(lab):
        events.append("recording")
        try:
            yield
        finally:
            events.append(f"recording finished, service closed: {lab.robot.service._closing.is_set()}")

    class Watch:
        def __init__(self, stop):
            self.stop, self.signum = stop, None

        def __enter__(self):
            events.append("signals")
            return self

        def __exit__(self, *exc):
            events.append("signals put back")

    own = own_simulator(config, _settings(tmp_path))
    with pytest.raises(Boom), open_session(config, _settings(tmp_path), simulator=own, recorder=recorder,
                                           watcher=Watch) as opened:
        assert opened.simulator is own and opened.signum is None
        opened.watch.stop()  # what a stop signal does: the arm halted, nothing more
        assert wait_for(opened.lab.soft_home()) is None
        raise Boom
    assert events == ["signals", "recording", "recording finished, service closed: True", "signals put back"]
    assert get_simulator(own.name) is None
    assert list(tmp_path.iterdir()) == []  # the caller's recorder recorded; the session's own did not


def test_a_robot_that_cannot_be_opened_forgets_the_simulator_made_for_it(tmp_path):
    config = load_default_config()
    own = own_simulator(config, _settings(tmp_path))
    from rhino.errors import RhinoError

    with pytest.raises(RhinoError), open_session(config, _settings(tmp_path, protocol="mark9"), simulator=own):
        pass
    assert get_simulator(own.name) is None
