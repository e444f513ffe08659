"""What the arm does over time: the robot service and the runs it carries out.

`service` (`RobotService`: one thread that owns the controller, queues actions
and polls), `snapshots` (`RobotSnapshot`, the one `SnapshotPublisher` and the
`RobotLink` protocol the live service and the replay both satisfy), `run` (the
one run engine: states, pause, resume, stop, single-step), `program` and
`player` (teach-pendant programs), `hanoi`, `hanoi_bases` and `hanoi_runner`
(lab 2). Pick and place (lab 6) comes here next, on the same engine.
"""
