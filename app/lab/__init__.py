"""The lab session, textual-free: the robot link, programs, calibration, the bus and its recording, the log, the camera."""
