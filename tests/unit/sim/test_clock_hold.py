"""A held virtual clock: the world's threads wait, the holder acts, release lets it run on.

Every wait here is on an event (a thread blocked by the hold, the hold taken); the
timeouts only catch a hang.
"""

import threading

import serial

import rhino.sim  # noqa: F401 - registers rhinosim://
from rhino.sim.clock import NS_PER_S, VirtualClock

HANG_S = 30.0


def _waiter(clock: VirtualClock, t_ns: int) -> threading.Thread:
    thread = threading.Thread(target=clock.wait_until_ns, args=(t_ns,), daemon=True)
    thread.start()
    return thread


def test_a_held_clock_blocks_other_threads_until_released():
    clock = VirtualClock()
    clock.hold()
    waiter = _waiter(clock, 5 * NS_PER_S)
    assert clock.wait_blocked(1, HANG_S)
    assert clock.now_ns() == 0  # the world stands still
    clock.release()
    waiter.join(HANG_S)
    assert not waiter.is_alive() and clock.now_ns() == 5 * NS_PER_S


def test_the_holder_steps_and_waits_itself_while_others_stay_blocked():
    clock = VirtualClock()
    clock.hold()
    waiter = _waiter(clock, 10 * NS_PER_S)
    assert clock.wait_blocked(1, HANG_S)
    clock.advance_s(1.0)
    clock.wait_until_ns(2 * NS_PER_S)  # the holder's own wait does not block on its hold
    assert clock.now_ns() == 2 * NS_PER_S and waiter.is_alive()
    clock.release()
    waiter.join(HANG_S)
    assert clock.now_ns() == 10 * NS_PER_S


def test_hold_when_runs_on_until_the_condition_then_holds():
    clock = VirtualClock()
    clock.hold_when(lambda: clock.now_ns() >= 3 * NS_PER_S)
    done = []

    def world():
        for second in range(1, 10):
            clock.wait_until_ns(second * NS_PER_S)
            done.append(second)

    thread = threading.Thread(target=world, daemon=True)
    thread.start()
    assert clock.wait_held(HANG_S)
    assert clock.wait_blocked(1, HANG_S)
    assert done == [1, 2, 3] and clock.now_ns() == 3 * NS_PER_S  # held at the first wait past it
    clock.release()
    thread.join(HANG_S)
    assert done == list(range(1, 10))


def test_release_drops_a_pending_hold_when():
    clock = VirtualClock()
    clock.hold_when(lambda: True)
    clock.release()
    _waiter(clock, NS_PER_S).join(HANG_S)
    assert not clock.held and clock.now_ns() == NS_PER_S


def test_a_serial_read_on_the_simulator_waits_while_held_and_answers_after():
    port = serial.serial_for_url("rhinosim://?protocol=mark3&clock=fast", timeout=0.5)
    clock = port.simulator.clock
    clock.hold()
    answers = []
    port.write(b"F?\r")
    reader = threading.Thread(target=lambda: answers.append(port.read(1)), daemon=True)
    reader.start()
    assert clock.wait_blocked(1, HANG_S)
    assert answers == []  # no character crossed the line: no time passed
    clock.release()
    reader.join(HANG_S)
    assert answers == [b" "]
    port.close()
