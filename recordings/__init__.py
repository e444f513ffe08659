"""Session recordings in MCAP: recorder, reader, recovery, replay (see docs/ARCHITECTURE.md).

What the app and the CLI call:

- `recordings.session.start_session_recording(record_dir, bus, config, SessionInfo(...))`
  -> `SessionRecording` (`.path`, `.recovered`, `.problems`, `.stop()` -> final path);
  `default_record_dir()` is the platformdirs user data folder.
- `recordings.reader.Recording.open(path)` -> `.summary`, `.iter_messages(topics, start_ns, end_ns)`,
  `.metadata()`, `.attachments()`.
- `recordings.recovery.recover_file(path)` -> `RecoveryResult`.
- `recordings.replay.ReplayClock(recording, bus)`: `seek`, `set_rate`, `play`, `pause`, `step`,
  `start`/`close` for a background thread.

Plain Python with mcap (and OpenCV for JPEG/PNG): nothing here imports textual or rich.
"""
