"""Lab 6: camera calibration, from pixels to the table (appendix C.3) and the lens (SH&V ch. 11).

- `intrinsics`: the camera matrix and lens distortion from chessboard views.
- `world`: pixels -> world (x_w, y_w) on the block-top plane, the lab's model or a homography.
- `lab_steps`: the lab's own procedure (beta, theta, T_x, T_y), each equation with its numbers.
- `pairs`: the `row,col,x_cm,y_cm` CSV of measured correspondences.
- `file`: the calibration file (TOML) that holds them, and the messages that record them.

Plain Python with numpy and OpenCV, like the rest of `vision`.
"""

from vision.calibration.errors import CalibrationError

__all__ = ["CalibrationError"]
