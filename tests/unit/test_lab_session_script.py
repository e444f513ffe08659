"""A lab session driven from a plain Python script, with no textual (issue 27).

The script runs in a subprocess, so `sys.modules` holds only what it imported: it makes a
`LabSession` on the simulator (virtual clock "fast", recording into tmp_path), does a hard home,
a jog to the joint limit, a two-step program and a pick and place, each waited for by its events
(threading.Event, the session's waits), never by a stretch of time.
"""

import json
import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent('''
    import json, math, sys, threading
    from pathlib import Path

    from app.lab.session import HanoiChanged, LabSession, PickAnswer, ProgramChanged
    from app.lab.settings import AppSettings
    from rhino.config import load_default_config
    from rhino.tasks.pick_checks import PLACE_TOLERANCE_CM
    from rhino.topics.bus import PENDANT

    HANG_S = 120.0  # only a hang waits this long
    SINGLE = (30.0, -8.0)  # a block of the default scene, on the table
    FREE = (34.0, 4.0)
    out = {}
    record_dir = Path(sys.argv[1])
    settings = AppSettings(sim_clock="fast", poll_s=0.05, record=True, record_dir=record_dir,
                           calibration_path=record_dir / "no-calibration.toml")
    lab = LabSession(load_default_config(), settings)
    presses = []
    lab.bus.subscribe(PENDANT, lambda env: presses.append(env.message.key))
    program_done, finals = threading.Event(), []

    def events(event):
        if isinstance(event, ProgramChanged) and event.state.state in ("done", "stopped", "failed"):
            finals.append(event.state.state)
            program_done.set()

    lab.listen(events)
    out["recording_notes"] = lab.start_recording()
    lab.start()

    # A hard home: the counts zeroed at the switches.
    lab.hard_home().result(HANG_S)
    out["homed_counts"] = dict(lab.robot.service.snapshot().status.counts)

    # A jog to the joint limit: the clamp says where it stopped.
    out["limit_note"] = lab.jog("F", 10_000)
    assert lab.wait_jogs(HANG_S)
    out["limit_counts_F"] = lab.robot.service.snapshot().status.counts["F"]
    out["next_jog_note"] = lab.jog("F", 10)

    # A two-step program: store, move, store, play; its end is an event.
    out["store_1"] = lab.store_step().ok
    lab.jog("F", -200)
    assert lab.wait_jogs(HANG_S)
    out["store_2"] = lab.store_step().ok
    out["steps"] = len(lab.programs.program.steps)
    out["play"] = lab.play().ok
    assert program_done.wait(HANG_S)
    out["program_final"] = finals[-1]

    # A pick and place at world points, waited for by the session.
    out["pick_first"] = lab.pick_place_world("pick", *SINGLE).state
    picked = lab.wait_pick_place(HANG_S)
    out["pick_final"] = picked.state, picked.message
    out["place_first"] = lab.pick_place_world("place", *FREE).state
    placed = lab.wait_pick_place(HANG_S)
    out["place_final"] = placed.state, placed.message
    final = placed.final_world_cm
    out["place_miss_cm"] = math.dist(final[:2], FREE)
    out["place_tolerance_cm"] = PLACE_TOLERANCE_CM

    lab.close()
    path, problem = lab.finish_recording()
    out["recording"] = str(path) if path else None
    out["recording_problem"] = problem
    out["presses"] = presses
    out["ui_modules"] = sorted(k for k in sys.modules if k.split(".")[0] in ("textual", "rich"))
    print(json.dumps(out))
''')


def test_a_script_drives_a_session_without_textual(tmp_path):
    run = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path)], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["ui_modules"] == []
    assert set(out["homed_counts"].values()) == {0}
    assert out["limit_note"] == "jog F +10000: stopped at theta1 limit 160 deg"
    assert out["limit_counts_F"] == 704
    assert out["next_jog_note"] == "jog F +10: at theta1 limit 160 deg, nothing sent"
    assert (out["store_1"], out["store_2"], out["steps"], out["play"]) == (True, True, 2, True)
    assert out["program_final"] == "done"
    assert out["pick_first"] == "started" and out["pick_final"][0] == "done", out["pick_final"]
    assert out["place_first"] == "started" and out["place_final"][0] == "done", out["place_final"]
    assert out["place_miss_cm"] <= out["place_tolerance_cm"]
    # Recorded like the pendant's keys: every command records its press.
    assert out["presses"][:2] == ["hard_home", "jog"] and "store" in out["presses"] and "play" in out["presses"]
    assert out["recording"] is not None and out["recording_problem"] == ""
