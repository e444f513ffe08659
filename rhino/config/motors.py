"""The motor letters of a Rhino controller and their roles (the vendor's wiring).

>>> MOTOR_LETTERS, JOINT_MOTORS, GRIPPER_MOTORS
(('A', 'B', 'C', 'D', 'E', 'F'), ('B', 'C', 'D', 'E', 'F'), ('A',))
"""

MOTOR_LETTERS = ("A", "B", "C", "D", "E", "F")
JOINT_MOTORS = ("B", "C", "D", "E", "F")
JOINT_COUNT = 5
# The gripper's motor: every other letter drives a joint (the vendor's wiring).
GRIPPER_MOTORS = tuple(m for m in MOTOR_LETTERS if m not in JOINT_MOTORS)
