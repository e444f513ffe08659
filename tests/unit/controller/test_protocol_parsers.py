"""The reply parsers: exact values for good bytes, typed errors for anything else."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from rhino.controller.errors import ProtocolError, Timeout
from rhino.controller.mark3_protocol import (
    move_command,
    parse_steps,
    parse_switches,
    split_chunks,
    steps_query,
)
from rhino.controller.mark4_protocol import bitmask_letters, command, parse_bitmask, parse_decimal


def test_mark3_commands_are_byte_exact():
    assert move_command("F", 95) == b"F+95\r"
    assert move_command("B", -3) == b"B-3\r"
    assert steps_query("E") == b"E?\r"


def test_mark3_refuses_a_chunk_it_cannot_send():
    with pytest.raises(ValueError, match="at most 95"):
        move_command("F", 96)


@pytest.mark.parametrize("raw, steps", [(b" ", 0), (b"!", 1), (b"\x7f", 95)])
def test_steps_reply_is_value_minus_32(raw, steps):
    assert parse_steps(raw, "F") == steps


@pytest.mark.parametrize("raw", [b"\x00", b"\x1f", b"\x80", b"  "])
def test_a_bad_steps_reply_shows_its_bytes(raw):
    with pytest.raises(ProtocolError) as info:
        parse_steps(raw, "F")
    assert info.value.raw == raw
    assert repr(raw) in str(info.value)


def test_no_steps_reply_is_a_timeout():
    with pytest.raises(Timeout):
        parse_steps(b"", "F")


def test_switch_bits_mean_open_as_the_uiuc_host_reads_them():
    # I: C..H are bits 0..5; J: A is bit 4 (0x10), B bit 5 (0x20); the byte minus 32 is the field.
    assert parse_switches(bytes([32 + 0b000101]), "I") == {
        "C": True, "D": False, "E": True, "F": False, "G": False, "H": False,
    }
    assert parse_switches(b"P", "J") == {"A": True, "B": True}  # 80 - 32 = 0x30
    assert parse_switches(b"0", "J") == {"A": True, "B": False}  # 48 - 32 = 0x10
    assert parse_switches(b" ", "I") == dict.fromkeys("CDEFGH", False)
    for raw in (b"\x1f", b"`", b"\x7f"):  # below 32, or a seventh bit that does not exist
        with pytest.raises(ProtocolError):
            parse_switches(raw, "I")


def test_chunks_add_up_and_stay_within_95():
    chunks = split_chunks(-1000)
    assert sum(chunks) == -1000
    assert max(abs(c) for c in chunks) <= 95
    assert min(abs(c) for c in chunks) >= 90  # no tiny tail


@given(st.integers(-100_000, 100_000), st.integers(1, 95))
def test_chunks_property(total, limit):
    chunks = split_chunks(total, limit)
    assert sum(chunks) == total
    assert all(0 < abs(c) <= limit for c in chunks)


def test_mark4_commands_and_replies():
    assert command("PD", "B", -40) == b"PD,B,-40\r"
    assert command("SA") == b"SA\r"
    assert parse_decimal(b"+12\r") == 12
    assert parse_bitmask(b"33\r") == 33
    assert bitmask_letters(33) == ("A", "F")


@pytest.mark.parametrize("raw", [b"1\x002\r", b"12", b"\r", b"1 2\r", b"--1\r", b"12\r\r"])
def test_mark4_garbled_replies_are_typed_errors(raw):
    with pytest.raises((ProtocolError, Timeout)) as info:
        parse_decimal(raw, b"PA,F\r")
    assert info.value.raw == raw


def test_mark4_status_bytes_have_8_bits():
    assert parse_bitmask(b"255\r", b"RL\r") == 255  # G and H read open
    with pytest.raises(ProtocolError, match="not an 8-bit status byte"):
        parse_bitmask(b"256\r", b"SA\r")


@given(st.binary(max_size=12))
def test_fuzz_mark3_parsers_raise_only_typed_errors(raw):
    for parse in (lambda r: parse_steps(r, "A"), lambda r: parse_switches(r, "I")):
        try:
            value = parse(raw)
        except (ProtocolError, Timeout) as exc:
            assert exc.raw == raw
        else:
            assert len(raw) == 1
            assert value is not None


@given(st.binary(max_size=12))
def test_fuzz_mark4_parsers_raise_only_typed_errors(raw):
    for parse in (parse_decimal, parse_bitmask):
        try:
            value = parse(raw, b"SA\r")
        except (ProtocolError, Timeout) as exc:
            assert exc.raw == raw
        else:
            assert raw.endswith(b"\r") and int(raw[:-1]) == value
