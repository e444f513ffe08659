"""The Mark IV as the real one behaves (MarkCommander, rhinochip-os; /docs ARCHITECTURE "Protocol fidelity").

The simulator byte for byte (only reads answer, the error stack, pendant mode,
G/H, the real codes), the driver against a controller that answers only
reads, every error code's message, and the per-protocol serial settings.
"""

from dataclasses import replace

import pytest
import serial

from rhino.config import default_config_text, parse_config
from rhino.controller import ControllerError, MotorStalled, open_controller, open_port
from rhino.controller.mark4_protocol import ERRORS, describe_errors, error_text
from rhino.errors import ConfigError
from rhino.sim.clock import VirtualClock
from rhino.sim.mark4_server import Mark4Server
from rhino.sim.noisy_peer import NoisyPeer, reads
from rhino.sim.robot import SimulatedRhino

SILENT = [
    b"TX", b"TH", b"PD,F,40", b"PR,F,-4", b"MC", b"MI", b"MS,F", b"MA", b"MM,F", b"HS", b"GC", b"GO",
    b"AC,B", b"AS,50", b"VG,80", b"VS,F,50", b"CG,1", b"OB,1,1", b"OP,3", b"OT,2,0", b"WI,1,0", b"WA",
    b"DS,B,0", b"XS,1,0", b"SD,0", b"KA,B,10", b"HH",
]
READS = {
    b"SC": b"192\r", b"SA": b"0\r", b"RL": b"192\r", b"GS": b"0\r", b"PA,B": b"0\r", b"PW,F": b"0\r",
    b"HR,C": b"0\r", b"VA,D": b"0\r", b"VR,E": b"100\r", b"VX": b"100\r", b"AR": b"35\r", b"SM,A": b"1\r",
    b"SP": b"0\r", b"SU": b"0\r", b"SZ": b"0\r", b"IB,1": b"0\r", b"IP": b"0\r", b"IX": b"63\r",
    b"OR": b"0\r", b"RA,B": b"0\r", b"SS": b"0\r", b"SE": b"0\r",
}


@pytest.fixture
def body(config):
    return SimulatedRhino(config, VirtualClock())


@pytest.fixture
def server(body):
    return Mark4Server(body)


def send(server, line: bytes) -> bytes:
    return b"".join(server.receive(c) for c in line + b"\r")


def drain(server) -> list[int]:
    codes = []
    while (code := int(send(server, b"SE"))) != 0:
        codes.append(code)
    return codes


# ------------------------------------------------------------ the simulator, byte for byte
@pytest.mark.parametrize("line", SILENT, ids=lambda b: b.decode())
def test_actions_answer_nothing_at_all(server, line):
    send(server, b"TH")
    assert send(server, line) == b""
    assert drain(server) == []  # and were taken (no error pushed)


@pytest.mark.parametrize("line", list(READS), ids=lambda b: b.decode())
def test_each_read_answers_one_value_and_cr(server, line):
    send(server, b"TH")
    assert send(server, line) == READS[line]


def test_sv_is_one_text_line(server):
    reply = send(server, b"SV")
    assert reply.endswith(b"\r") and reply.count(b"\r") == 1 and b"\n" not in reply and b"V " in reply


def test_commands_are_case_insensitive(server, body):
    assert send(server, b"th") + send(server, b"pd,f,400") + send(server, b"Mc") == b""
    assert send(server, b"ss") == b"128\r" and send(server, b"pw,f") == b"400\r"
    body.advance_to_ns(5_000_000_000)
    assert send(server, b"pa,f") == b"400\r"


def test_g_and_h_are_accessory_ports_without_switches(server):
    send(server, b"TH")
    assert send(server, b"PD,G,100") == b"" and send(server, b"PW,G") == b"100\r"
    assert send(server, b"PA,H") == b"0\r"
    assert int(send(server, b"RL")) & 0xC0 == 0xC0  # bits 6 and 7 read open
    assert send(server, b"HL,G") == b""
    assert drain(server) == [50, 66]  # hard home failed: switch G not found


def test_error_stack_is_lifo_24_deep_and_flags_ss_bit_6(server):
    send(server, b"TH")
    send(server, b"PD,F")  # missing parameter
    send(server, b"QQ")  # invalid command
    assert int(send(server, b"SS")) & 0x40
    assert send(server, b"SE") == b"10\r" and send(server, b"SE") == b"12\r"
    assert send(server, b"SE") == b"0\r" and not int(send(server, b"SS")) & 0x40
    for _ in range(30):
        send(server, b"QQ")
    assert len(drain(server)) == 24


def test_spoiled_too_long_and_out_of_range_lines_push_their_codes(server):
    send(server, b"TH")
    for c in b"SS\r":
        assert server.receive(c, parity_ok=c != ord("S")) == b""  # a parity error: no answer
    assert send(server, b"PA," + b"F" * 70) == b""
    assert send(server, b"PD,F,32767") + send(server, b"PD,F,-32767") == b""
    assert send(server, b"PD,F,32768") + send(server, b"PD,F,-32768") + send(server, b"PD,F,x") == b""
    assert drain(server) == [11, 11, 11, 14, 22]
    assert send(server, b"PW,F") == b"-32767\r"


def test_pendant_mode_refuses_motion_until_th(server, body):
    assert send(server, b"SC") == b"64\r"  # power up: pendant mode, pendant enabled
    assert send(server, b"PD,F,400") + send(server, b"MC") + send(server, b"HH") == b""
    assert drain(server) == [16, 16, 16] and send(server, b"PW,F") == b"0\r"
    send(server, b"TH")
    assert send(server, b"SC") == b"192\r"
    send(server, b"TX")
    assert send(server, b"SC") == b"64\r"


def test_ss_bit_7_is_set_by_the_start_itself(server):
    send(server, b"TH")
    send(server, b"PD,E,400")
    send(server, b"MC")
    assert send(server, b"SS") == b"128\r"  # what MarkCommander's `ss == "128"` loop needs
    assert send(server, b"SA") == b"16\r"


def test_mc_is_coordinated_mi_is_not(server, body, config):
    send(server, b"TH")
    send(server, b"PD,E,400")
    send(server, b"PD,F,1200")  # F has three times as far to go
    send(server, b"MC")
    done = {}
    for step in range(1, 400):
        body.advance_to_ns(step * 20_000_000)
        for m in "EF":
            if m not in done and not body.is_moving(m):
                done[m] = step
    assert abs(done["E"] - done["F"]) <= 1  # they end together


def test_mi_runs_each_motor_at_its_own_speed_and_vg_scales_them(server, body, config):
    send(server, b"TH")
    send(server, b"VG,50")
    send(server, b"PD,F,400")
    send(server, b"MI")
    body.advance_to_ns(500_000_000)
    expected = config.motors["F"].speed_counts_per_s * 0.5 * 0.5
    assert body.position("F") == pytest.approx(expected, abs=1)


def test_hard_home_closes_the_gripper_first_and_opens_it_at_the_end(server, body, config):
    send(server, b"TH")
    send(server, b"HH")
    body.advance_to_ns(100_000_000)
    assert body.motors["A"].target == config.gripper.closed_counts
    body.advance_to_ns(60_000_000_000)
    assert body.motors["A"].encoder == pytest.approx(config.gripper.open_counts)
    assert drain(server) == []


def test_hard_home_switch_not_found_stops_opens_and_pushes_50_and_60_plus_i(server, body, config):
    body.motors["E"].encoder = body.motors["E"].true = 200.0
    body.motors["B"].encoder = body.motors["B"].true = 50.0
    body.broken_switches.add("E")
    send(server, b"TH")
    send(server, b"HH")
    body.advance_to_ns(60_000_000_000)
    assert int(send(server, b"SS")) == 0x40
    assert drain(server) == [50, 64]
    assert body.position("B") == pytest.approx(50.0)  # stopped: B was never homed
    assert body.motors["A"].encoder == pytest.approx(config.gripper.open_counts)


def test_hard_home_stall_pushes_50_and_100_plus_i(server, body):
    body.motors["D"].encoder = body.motors["D"].true = 300.0
    send(server, b"TH")
    send(server, b"HH")
    for step in range(1, 3000):
        body.advance_to_ns(step * 10_000_000)
        d = body.motors["D"]
        if d.moving and d.encoder < 200:
            d.moving, d.stalled = False, True  # jammed on the way to its switch
            break
    body.advance_to_ns(60_000_000_000)
    assert drain(server) == [50, 103]


def test_ha_and_hg_need_a_hard_home_and_ac_refuses_a_moving_motor(server):
    send(server, b"TH")
    assert send(server, b"HA") + send(server, b"HG") == b""
    assert drain(server) == [51, 51]
    send(server, b"PD,F,800")
    send(server, b"MS,F")
    assert send(server, b"AC,F") == b""
    assert drain(server) == [56]


def test_a_reply_reaches_the_host_as_one_chunk(sim):
    port = serial.serial_for_url(sim.url("mark4"), timeout=0.5)
    port.write(b"TH\rPD,F,400\rMC\rSS\r")
    first = port.read(1)
    assert first + port.read(port.in_waiting) == b"128\r"  # what a readAll would get
    port.close()


# ------------------------------------------------------------ the driver
def test_the_driver_sends_th_before_acting_and_pd_then_mc(sim, config):
    c = open_controller(sim.url("mark4"), "mark4", config)
    written = []
    real_write = c.port.write
    c.port.write = lambda data: written.append(bytes(data)) or real_write(data)
    c.move_to({"E": 100, "F": -50})
    sent = [w for w in written if not w.startswith((b"PA", b"SS", b"SA", b"PW"))]
    assert sent[:4] == [b"TH\r", b"PD,E,400\r", b"PD,F,-200\r", b"MC\r"]
    assert sim.ground_truth().true_counts["E"] == 100
    c.close()


def test_the_driver_drives_a_controller_that_answers_only_reads(config):
    replies = {b"SS": b"0\r", b"PA": b"0\r", b"SA": b"0\r", b"RL": b"255\r", b"SE": b"0\r"}
    with NoisyPeer(reads(replies)) as peer:
        c = open_controller(peer.url, "mark4", config)
        status = c.status()
        c.close()
    assert status.counts["F"] == 0 and status.limit_switches["E"] is False and status.error is None


def test_hard_home_failure_says_which_motor_and_what(sim, config):
    c = open_controller(sim.url("mark4"), "mark4", config)
    c.move_to({"E": 150})
    sim.rhino.broken_switches.add("E")
    with pytest.raises(ControllerError) as info:
        c.hard_home()
    assert not isinstance(info.value, MotorStalled)
    assert str(info.value) == "hard home failed: the limit switch of motor E was not found (codes 50, 64)"
    c.close()


def test_a_stalled_move_names_the_controller_code(sim, config, arm):
    from test_drivers_on_sim import below_the_table_counts

    c = open_controller(sim.url("mark4"), "mark4", config)
    c.move_to(arm.counts(arm.ik(30, 11, 5, 0, 0).solution.angles_deg))
    with pytest.raises(MotorStalled, match=r"the controller reports motor E stalled \(code 104\)"):
        c.move_to(below_the_table_counts(arm))
    c.close()


def test_the_driver_hard_homes_and_moves_at_reduced_speed(sim, config):
    c = open_controller(sim.url("mark4"), "mark4", config)
    c.move_to({"E": 200, "D": -100, "A": config.gripper.closed_counts})
    c.hard_home()
    truth = sim.ground_truth()
    assert truth.true_counts["E"] == 0 and truth.true_counts["D"] == 0
    assert c.read_counts()["A"] == config.gripper.open_counts  # opened at the end
    c.close()


# ------------------------------------------------------------ error codes
TABLE = {
    **{code: f"{text} (code {code})" for code, text in ERRORS.items()},
    **{60 + i: f"the limit switch of motor {m} was not found (code {60 + i})" for i, m in enumerate("ABCDEFGH")},
    **{80 + i: f"the limit switch of motor {m} is stuck (code {80 + i})" for i, m in enumerate("ABCDEFGH")},
    **{100 + i: f"motor {m} stalled (code {100 + i})" for i, m in enumerate("ABCDEFGH")},
    **{110 + i: f"motor {m}'s current limit circuit was activated (code {110 + i})" for i, m in enumerate("ABCDEFGH")},
}


@pytest.mark.parametrize("code", sorted(TABLE))
def test_every_code_of_the_reference_has_its_message(code):
    assert error_text(code) == TABLE[code]


def test_the_reference_table_is_complete():
    reference = {10, 11, 12, 13, 14, 16, 20, 21, 22, 23, 24, 25, 26, 27, 30, 32, 34, 40, 41, 42, 43, 44, 45,
                 *range(50, 60), *range(60, 68), 69, 70, *range(80, 88), *range(91, 98), *range(100, 108),
                 *range(110, 120)}
    assert reference == set(TABLE)
    assert error_text(1) == "unknown error code (code 1)" and error_text(15) == "unknown error code (code 15)"
    assert error_text(105) == "motor F stalled (code 105)"
    assert error_text(11) == "parameter out of bounds (code 11)"


def test_codes_together_read_as_one_message():
    assert describe_errors([50, 64]) == "hard home failed: the limit switch of motor E was not found (codes 50, 64)"
    assert describe_errors([50, 104]) == "hard home failed: motor E stalled (codes 50, 104)"
    assert describe_errors([105, 12]) == "motor F stalled (code 105); missing parameter (code 12)"


# ------------------------------------------------------------ serial settings
def _with(section: str) -> str:
    return default_config_text().split("\n[controller.mark3]")[0] + "\n" + section + "\n" + \
        "[sim]" + default_config_text().split("\n[sim]", 1)[1]


def test_default_serial_settings_per_protocol(config):
    assert config.controller.line("mark3").pyserial_options() == {
        "baudrate": 9600, "bytesize": 7, "parity": "E", "stopbits": 2, "rtscts": False}
    assert config.controller.line("mark4").pyserial_options()["rtscts"] is True
    assert config.controller.line("mark4").parity == "even"


def test_odd_parity_is_accepted_and_used_by_open_port(config):
    cfg = parse_config(_with('[controller.mark4]\nparity = "odd"'), "xr4.toml")
    assert cfg.controller.mark4_line.parity == "odd" and cfg.controller.mark4_line.rts_cts is True
    assert cfg.controller.mark3_line.parity == "even"
    port = open_port("loop://", "mark4", cfg)
    assert (port.parity, port.rtscts, port.bytesize, port.stopbits) == ("O", True, 7, 2)
    port.close()


@pytest.mark.parametrize(
    "section, message",
    [
        ('[controller.mark4]\nparity = "none"',
         'xr4.toml: controller.mark4.parity: expected "even" or "odd", got "none"'),
        ('[controller.mark3]\nflow_control = "xon"',
         'xr4.toml: controller.mark3.flow_control: expected "none" or "rts_cts", got "xon"'),
        ("[controller.mark4]\nbaud_rate = 9601",
         "xr4.toml: controller.mark4.baud_rate: expected one of 1200, 2400, 4800, 9600, 19200, got 9601"),
        ("[controller.mark4]\nstop_bits = 1",
         "xr4.toml: controller.mark4.stop_bits: unknown key; expected one of baud_rate, parity, flow_control"),
    ],
)
def test_a_bad_serial_setting_is_refused_clearly(section, message):
    with pytest.raises(ConfigError) as info:
        parse_config(_with(section), "xr4.toml")
    assert str(info.value) == message


def test_the_noise_message_names_the_configured_settings(config):
    from rhino.sim.noisy_peer import flood

    odd = replace(config, controller=replace(config.controller, reply_timeout_s=0.1,
                                             mark4_line=replace(config.controller.mark4_line, parity="odd")))
    with NoisyPeer(flood(b"\x13")) as peer, pytest.raises(ControllerError) as info:
        open_controller(peer.url, "mark4", odd)
    assert "(is it a Rhino controller, at 9600 baud 7O2 with RTS/CTS?)" in str(info.value)
