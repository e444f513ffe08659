"""A port that plays back a recorded byte exchange and checks what the driver sends."""

from __future__ import annotations


class ScriptedPort:
    """`script` is a list of (bytes the driver must write, bytes the device answers)."""

    def __init__(self, script, baudrate=9600):
        self.script = list(script)
        self.pending = bytearray()
        self.written = []
        self.timeout = 0.1
        self.baudrate = baudrate
        self.bytesize = 7
        self.parity = "E"
        self.stopbits = 2
        self.port = "scripted"

    def write(self, data):
        data = bytes(data)
        self.written.append(data)
        assert self.script, f"the driver sent {data!r} after the end of the recording"
        expected, reply = self.script.pop(0)
        assert data == expected, f"the driver sent {data!r}, the recording has {expected!r}"
        self.pending += reply
        return len(data)

    def read(self, size=1):
        out = bytes(self.pending[:size])
        del self.pending[:size]
        return out

    @property
    def in_waiting(self):
        return len(self.pending)

    def reset_input_buffer(self):
        self.pending.clear()

    def close(self):
        pass
