"""A full disk for the recorder: `FullDisk` stands for `recordings.recorder._os_write`.

Until `room_bytes` is set it writes everything; then it writes what fits (a short
write, as a real disk filling up does) and raises ENOSPC once nothing fits.
`writes_left` instead lets that many whole writes through first (a recording's
start is five: magic, header, metadata, two attachments). After the first refusal
the disk has `freed_bytes` of room: what the recorder's cut back to whole records
gives back (the part of the chunk that did fit).
"""

from __future__ import annotations

import errno
import os


class FullDisk:
    def __init__(self) -> None:
        self.room_bytes: int | None = None
        self.writes_left: int | None = None
        self.freed_bytes = 0
        self.refused = 0

    def __call__(self, fd: int, data) -> int:
        if self.writes_left is not None:
            if self.writes_left == 0:
                self.room_bytes, self.writes_left = 0, None
            else:
                self.writes_left -= 1
                return os.write(fd, data)
        if self.room_bytes is None:
            return os.write(fd, data)
        if self.room_bytes <= 0:
            self.refused += 1
            if self.refused == 1:
                self.room_bytes = self.freed_bytes
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        n = os.write(fd, bytes(data[: self.room_bytes]))
        self.room_bytes -= n
        return n


def install(monkeypatch) -> FullDisk:
    """The recorder's writes go through a `FullDisk` for the test."""
    import recordings.recorder as recorder_module

    disk = FullDisk()
    monkeypatch.setattr(recorder_module, "_os_write", disk)
    return disk
