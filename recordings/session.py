"""Starting and stopping the recording of one session: what the app and the CLI call.

`start_session_recording(record_dir, bus, config, info)` recovers any
unfinished recording left in the folder by a crash, then records every
message of the bus into `record_dir/rhino-YYYYmmdd-HHMMSS.mcap`. With
`record_dir=None` (`--no-record`) it records nothing. `stop()` returns the
final path (None when nothing was recorded).

>>> import tempfile, pathlib
>>> from rhino.topics.bus import Bus
>>> from rhino.config import load_default_config
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> rec = start_session_recording(folder, Bus(), load_default_config(), SessionInfo(protocol="sim"))
>>> rec.path.parent == folder, rec.stop().suffix
(True, '.mcap')
>>> start_session_recording(None, Bus(), load_default_config(), SessionInfo()).stop() is None
True
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

from recordings.codec import DEFAULT_IMAGES, ImageOptions
from recordings.errors import RecordingError, RecordingNameTaken
from recordings.recorder import Attachment, Recorder, part_path
from recordings.recovery import RecoveryResult, recover_folder
from rhino.about import APP_NAME, app_version
from rhino.config import RobotConfig, default_config_text
from rhino.model.urdf import URDF_FILE_NAME, URDF_MEDIA_TYPE, urdf_text
from rhino.topics.bus import Bus


def default_record_dir() -> Path:
    """The per-user data folder (platformdirs), e.g. ~/.local/share/rhino-lab/recordings."""
    from platformdirs import user_data_path

    return user_data_path(APP_NAME, appauthor=False) / "recordings"


@dataclass(frozen=True)
class SessionInfo:
    """What the session's Metadata record says: protocol (mark3, mark4, sim) and port."""

    protocol: str = ""
    port: str = ""
    command: str = ""
    extra: dict[str, str] = field(default_factory=dict)

    def metadata(self, config: RobotConfig) -> dict[str, str]:
        out = {
            "app": APP_NAME,
            "app_version": app_version(),
            "robot": config.name,
            "robot_config": config.source,
            "protocol": self.protocol,
            "port": self.port,
            "command": self.command,
            "started": datetime.now().astimezone().isoformat(timespec="seconds"),
        }
        out.update({str(k): str(v) for k, v in self.extra.items()})
        return out


_NAME_TRIES = 20


def new_recording_path(folder: Path, now: float | None = None) -> Path:
    """A fresh `rhino-YYYYmmdd-HHMMSS[-N].mcap` in `folder` (neither it nor its .part exists)."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(now))
    for i in range(1, 1000):
        name = f"rhino-{stamp}.mcap" if i == 1 else f"rhino-{stamp}-{i}.mcap"
        p = folder / name
        if not p.exists() and not part_path(p).exists():
            return p
    raise RecordingError(f"{folder}: no free recording name for {stamp}")


class SessionRecording:
    """A running (or disabled) session recording; `stop()` once at the end."""

    def __init__(
        self,
        recorder: Recorder | None,
        recovered: tuple[RecoveryResult, ...] = (),
        problems: tuple[str, ...] = (),
    ) -> None:
        self.recorder = recorder
        self.recovered = recovered
        self.problems = problems
        self._final: Path | None = None
        self._stopped = False

    @property
    def active(self) -> bool:
        return self.recorder is not None and not self._stopped

    @property
    def problem(self) -> str:
        """Why the recording stopped early ("disk full (...)"), or "" while it records whole."""
        return self.recorder.error if self.recorder is not None else ""

    @property
    def label(self) -> str:
        """What a station's tile shows: the file's name, "stopped, disk full" after a failed
        write, "" when not recording."""
        if self.recorder is None or self._stopped:
            return ""
        if self.problem:
            return f"stopped, {self.problem.split(' (', 1)[0]}"
        return self.recorder.path.name

    @property
    def path(self) -> Path | None:
        """Where the finished file will be (the app shows it); None when not recording."""
        return self.recorder.path if self.recorder is not None else None

    def stop(self) -> Path | None:
        """Finish the file and return its path; later calls return the same path.

        After `problem` the file holds what was written before it; RecordingError
        if even that could not be finished (the `.part` stays, readable)."""
        if not self._stopped:
            self._stopped = True
            if self.recorder is not None:
                self._final = self.recorder.stop()
        return self._final


def start_session_recording(
    record_dir: Path | str | None,
    bus: Bus,
    config: RobotConfig,
    info: SessionInfo,
    *,
    images: ImageOptions = DEFAULT_IMAGES,
    recover: bool = True,
    on_error: Callable[[str], None] | None = None,
) -> SessionRecording:
    """Record every message on `bus` into a new file in `record_dir` (None: record nothing).

    First recovers the folder's stale `.part` files (the results are in
    `.recovered`, failures in `.problems`). The session Metadata record has
    app version, robot, protocol and port; the robot config (TOML) is
    attached as `robot.toml`, and its URDF (metres, radians) as `robot.urdf`, so a viewer
    of the file can draw the arm from its joint states. Raises RecordingError if the file
    cannot be made. `on_error(text)` is told, in the recorder's thread, when a write
    fails (a full disk): the recording stops there, the session goes on.
    """
    if record_dir is None:
        return SessionRecording(None)
    folder = Path(record_dir).expanduser()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RecordingError(f"{folder}: cannot create the recordings folder: {exc.strerror or exc}") from None
    recovered: tuple[RecoveryResult, ...] = ()
    problems: tuple[str, ...] = ()
    if recover:
        results, issues = recover_folder(folder)
        recovered, problems = tuple(results), tuple(issues)
    toml = (config.raw_text or default_config_text()).encode()
    # Two sessions started in the same second into one folder (the lab room's stations) may
    # choose the same name: the one that creates it second takes the next free name.
    metadata = info.metadata(config)
    attachments = (
        Attachment("robot.toml", "application/toml", toml),
        Attachment(URDF_FILE_NAME, URDF_MEDIA_TYPE, urdf_text(config).encode()),
    )
    for _ in range(_NAME_TRIES):
        recorder = Recorder(new_recording_path(folder), metadata=metadata, attachments=attachments,
                            images=images, library=f"{APP_NAME} {app_version()}", on_error=on_error)
        try:
            recorder.start(bus)
        except RecordingNameTaken:
            continue
        return SessionRecording(recorder, recovered, problems)
    raise RecordingError(f"{folder}: {_NAME_TRIES} recording names were taken while choosing one: "
                         "too many sessions start at once in this folder")
