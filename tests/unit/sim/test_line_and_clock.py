"""The emulated line: character timing, the virtual clock, faults, and the URL handler."""

import time

import pytest
import serial

import rhino.sim  # noqa: F401 - registers rhinosim://
from rhino.sim import create_simulator, forget_simulator, get_simulator
from rhino.sim.clock import VirtualClock, make_clock
from rhino.sim.link import char_time_s

LINE_7E2 = {"baudrate": 9600, "bytesize": 7, "parity": "E", "stopbits": 2}


def test_9600_7e2_is_about_1_15_ms_a_character():
    assert char_time_s(9600, 7, "E", 2) == pytest.approx(1.1458e-3, rel=1e-3)


def test_virtual_clock_jumps_and_never_goes_back():
    clock = VirtualClock()
    clock.wait_until_ns(5_000)
    clock.wait_until_ns(1_000)
    assert clock.now_ns() == 5_000
    with pytest.raises(ValueError, match="cannot go back"):
        clock.advance_s(-1)
    with pytest.raises(ValueError, match='"real" or "fast"'):
        make_clock("slow")


def test_a_poll_costs_four_characters_of_virtual_time():
    port = serial.serial_for_url("rhinosim://?protocol=mark3&clock=fast", timeout=0.5, **LINE_7E2)
    clock = port.simulator.clock
    start = clock.now_ns()
    port.write(b"F?\r")
    assert port.read(1) == b" "
    assert (clock.now_ns() - start) / 1e9 == pytest.approx(4 * char_time_s(), rel=1e-6)
    port.write(b"f?\r")  # lower case: the same answer
    assert port.read(1) == b" "
    port.close()


def test_real_clock_answers_at_the_line_rate():
    port = serial.serial_for_url("rhinosim://?protocol=mark3&clock=real", timeout=0.5, **LINE_7E2)
    t0 = time.perf_counter()
    for _ in range(10):
        port.write(b"A?\r")
        assert port.read(1) == b" "
    elapsed = time.perf_counter() - t0
    assert elapsed >= 40 * char_time_s() * 0.99
    port.close()


def test_motion_waits_for_time_on_the_virtual_clock(config):
    sim = create_simulator(config, clock="fast")
    port = serial.serial_for_url(sim.url("mark3"), timeout=0.5)
    port.write(b"F+90\r")
    sim.run_for(0.1)
    mid = sim.ground_truth().true_counts["F"]
    assert 0 < mid < 90  # 130 counts/s: about 13 after 0.1 s
    sim.run_for(1.0)
    assert sim.ground_truth().true_counts["F"] == 90
    port.close()
    forget_simulator(sim.name)


def test_named_simulators_are_found_again(config):
    sim = create_simulator(config, name="bench-a", clock="fast")
    port = serial.serial_for_url("rhinosim://bench-a?protocol=mark4", timeout=0.5)
    assert port.simulator is sim and get_simulator("rhinosim://bench-a") is sim
    port.write(b"PA,F\r")
    assert port.read(3) == b"0\r"
    port.close()
    forget_simulator("bench-a")
    assert get_simulator("bench-a") is None


@pytest.mark.parametrize(
    "url, message",
    [
        ("rhinosim://?protocol=mark9", "mark3"),
        ("rhinosim://?clock=slow", "real"),
        ("rhinosim://?colour=red", "unknown option"),
        ("rhinosim://?corrupt=2", "between 0 and 1"),
    ],
)
def test_bad_urls_say_what_is_expected(url, message):
    with pytest.raises(serial.SerialException, match=message):
        serial.serial_for_url(url)


def test_corruption_turns_host_bytes_into_nul_and_logs_it(config):
    sim = create_simulator(config, clock="fast")
    port = serial.serial_for_url(sim.url("mark3"), timeout=0.2)
    sim.inject_faults(corrupt_fraction=1.0, direction="to_host", seed=3)
    port.write(b"A?\r")
    assert port.read(1) == b"\x00"
    assert [f.kind for f in sim.faults.injected] == ["corrupt"]
    sim.inject_faults(corrupt_fraction=1.0, direction="to_device")
    port.write(b"F+9\r")
    sim.run_for(1.0)
    assert sim.ground_truth().true_counts["F"] == 0  # a spoiled line is ignored
    sim.faults.clear()
    port.close()
    forget_simulator(sim.name)


def test_dropped_bytes_never_arrive(config):
    sim = create_simulator(config, clock="fast")
    port = serial.serial_for_url(sim.url("mark4"), timeout=0.2)
    sim.inject_faults(drop_fraction=1.0, direction="to_host")
    port.write(b"SA\r")
    assert port.read(3) == b""
    port.close()
    forget_simulator(sim.name)
