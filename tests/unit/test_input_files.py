"""rhino.files: every input file is a regular file of bounded size, read without hanging."""

import os
import socket

import pytest
from no_hang import call_within

from rhino import files
from rhino.config import load_config
from rhino.errors import RhinoError
from rhino.files import (
    MIB,
    TEXT_FILE_MAX_BYTES,
    check_input_file,
    open_input_file,
    read_input_bytes,
    read_text_file,
)
from rhino.model.robotica import load_robotica
from rhino.tasks.hanoi_bases import load_bases
from rhino.tasks.program import load_program


def test_a_fifo_is_refused_at_once_not_opened(tmp_path):
    fifo = tmp_path / "prog.toml"
    os.mkfifo(fifo)
    outcome = call_within(5, read_text_file, fifo, "the program", "a TOML program", ValueError)
    assert str(outcome["error"]) == f"{fifo}: a named pipe (FIFO), not a file (expected a TOML program)"


def test_a_fifo_swapped_in_after_the_check_is_caught_on_the_open_descriptor(tmp_path, monkeypatch):
    fifo = tmp_path / "img.png"
    os.mkfifo(fifo)
    monkeypatch.setattr(files, "check_input_file", lambda *a, **k: None)  # lose the race
    outcome = call_within(5, open_input_file, fifo, "the image", "an image file", ValueError, MIB)
    assert "a named pipe (FIFO), not a file" in str(outcome["error"])


def test_devices_folders_and_sockets_are_named_for_what_they_are(tmp_path):
    def message(path):
        with pytest.raises(ValueError) as exc:
            read_input_bytes(path, "the image", "an image file", ValueError, MIB)
        return str(exc.value)

    assert message("/dev/zero") == "/dev/zero: a character device, not a file (expected an image file)"
    assert message(tmp_path) == f"{tmp_path}: a folder, not a file (expected an image file)"
    sock_path = tmp_path / "s.png"
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind(str(sock_path))
        assert message(sock_path).endswith("a socket, not a file (expected an image file)")
    assert "No such file or directory" in message(tmp_path / "missing.png")


def test_a_file_over_the_limit_is_refused_with_the_limit(tmp_path):
    big = tmp_path / "big.toml"
    with open(big, "wb") as f:
        f.truncate(TEXT_FILE_MAX_BYTES + MIB)  # sparse: no disk used
    with pytest.raises(ValueError) as exc:
        read_text_file(big, "the program", "a TOML program", ValueError)
    assert str(exc.value) == f"{big}: 5 MiB is too large for the program (limit 4 MiB)"
    ok = tmp_path / "ok.bin"
    ok.write_bytes(b"x" * 10)
    assert check_input_file(ok, "x", "x", ValueError, 10).st_size == 10
    with pytest.raises(ValueError, match="10 bytes is too large for x .limit 9 bytes"):
        read_input_bytes(ok, "x", "x", ValueError, 9)


def test_text_drops_a_byte_order_mark_and_reads_crlf_as_newlines(tmp_path):
    path = tmp_path / "rhino.txt"
    path.write_bytes(b"\xef\xbb\xbfDOF=5\r\nx\rend")
    assert read_text_file(path, "the DH file", "a Robotica DH file", ValueError) == "DOF=5\nx\nend"


def test_binary_data_is_not_text_even_when_it_decodes(tmp_path):
    path = tmp_path / "zeros.toml"
    path.write_bytes(b"name = 'x'\n" + b"\0" * 100)
    with pytest.raises(ValueError, match="zeros.toml: not a text file .expected a TOML program"):
        read_text_file(path, "the program", "a TOML program", ValueError)


@pytest.mark.parametrize(
    ("load", "expected"),
    [
        (load_config, "a TOML robot config"),
        (load_program, "a TOML program"),
        (load_bases, "a TOML tower bases file"),
        (load_robotica, "a Robotica DH file"),
    ],
)
def test_every_text_loader_refuses_fifos_devices_and_huge_files(tmp_path, load, expected):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    outcome = call_within(5, load, fifo)
    assert isinstance(outcome["error"], RhinoError)
    assert f"not a file (expected {expected})" in str(outcome["error"])
    with pytest.raises(RhinoError, match="/dev/zero: a character device, not a file"):
        load("/dev/zero")
    big = tmp_path / "big"
    with open(big, "wb") as f:
        f.truncate(TEXT_FILE_MAX_BYTES + 1)
    with pytest.raises(RhinoError, match="is too large"):
        load(big)


def test_a_dh_file_with_a_byte_order_mark_loads(tmp_path):
    from app.cli import main

    plain = tmp_path / "rhino.txt"
    assert main(["dh", "export", str(plain)]) == 0
    bom = tmp_path / "bom.txt"
    bom.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    assert load_robotica(bom).joints == load_robotica(plain).joints
