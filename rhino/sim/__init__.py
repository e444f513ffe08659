"""The simulated Rhino: a device that answers the real Mark III / Mark IV bytes.

Importing this package registers the `rhinosim://` pyserial URL handler.

Public API:
- `create_simulator(config, name, clock)`, `get_simulator(name_or_url)`,
  `forget_simulator`, `running_simulators`: the registry.
- `Simulator.ground_truth()` -> `GroundTruth` (true angles, tool pose, blocks,
  collisions, Hanoi violations); `start_hanoi()` / `stop_hanoi()`.
- `Simulator.inject_faults(drop_fraction=, corrupt_fraction=, delay_fraction=,
  delay_s=, direction=, seed=)`, `disconnect()`, `reconnect()`;
  `Simulator.faults.injected` logs every fault.
- `Simulator.run_for(seconds)`: step the virtual clock (or sleep on the real one).
"""

from __future__ import annotations

import rhino.sim.urlhandlers  # noqa: E402, F401 - registers rhinosim:// with pyserial
from rhino.sim.faults import FaultInjector, InjectedFault
from rhino.sim.robot import SimulatedRhino
from rhino.sim.simulator import (
    Simulator,
    create_simulator,
    forget_simulator,
    get_simulator,
    running_simulators,
)
from rhino.sim.truth import CollisionEvent, GroundTruth
from rhino.sim.world import BlockState, HanoiViolation

__all__ = [
    "BlockState",
    "CollisionEvent",
    "FaultInjector",
    "GroundTruth",
    "HanoiViolation",
    "InjectedFault",
    "SimulatedRhino",
    "Simulator",
    "create_simulator",
    "forget_simulator",
    "get_simulator",
    "running_simulators",
]
