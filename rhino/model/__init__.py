"""The arm as mathematics: DH tables, closed-form kinematics, encoders, frames.

`dh` (A_i, T_0^i and the Jacobian for any table), `kinematics` (closed-form FK
and IK for any Rhino-shaped table, single and batched), `encoders` (angles <->
counts, lab ranges, joint limits), `arm` (`Arm`: a config bound to its world
frame, limits and chosen solution), `frames` (`/tf` and the tool pose),
`symbolic` (sympy, on demand), `robotica` (Robotica DH files) and `report` (the
lab 3 table). Pure functions of a `RobotConfig`; nothing here talks to a robot.
"""
