"""`Simulator`: one simulated Rhino with its clock and faults, and the registry of them.

The app and the tests reach the ground truth here, apart from any controller:
`rhino.sim.get_simulator(url)` or `serial_port.simulator`.

>>> sim = create_simulator(name="doc", clock="fast")
>>> sim.url("mark4")
'rhinosim://doc?protocol=mark4'
>>> get_simulator("rhinosim://doc?protocol=mark3") is sim
True
>>> [b.lab_number for b in sim.ground_truth().blocks if b.is_tower_block]
[3, 2, 1]
>>> forget_simulator("doc")
"""

from __future__ import annotations

import itertools
import threading
from urllib.parse import urlsplit

from rhino.config import RobotConfig, load_default_config
from rhino.sim.clock import NS_PER_S, make_clock
from rhino.sim.faults import FaultInjector
from rhino.sim.link import SimLink
from rhino.sim.robot import SimulatedRhino
from rhino.sim.truth import GroundTruth
from rhino.sim.world import HanoiViolation

_REGISTRY: dict[str, Simulator] = {}
_REGISTRY_LOCK = threading.Lock()
_ANONYMOUS = itertools.count(1)


class Simulator:
    """A simulated Rhino: body and world (`rhino`), clock, fault injector, current line."""

    def __init__(self, name: str, config: RobotConfig, clock: str = "real") -> None:
        self.name = name
        self.config = config
        self.clock_kind = clock
        self.clock = make_clock(clock)
        self.rhino = SimulatedRhino(config, self.clock)
        self.faults = FaultInjector()
        self.link: SimLink | None = None

    def url(self, protocol: str = "mark3") -> str:
        return f"rhinosim://{self.name}?protocol={protocol}"

    def attach(self, protocol: str, char_s: float | None = None) -> SimLink:
        """A new line to the controller (a reconnect replaces the old one)."""
        if self.link is not None:
            self.link.close()
        self.link = SimLink(self.rhino, protocol, self.clock, self.faults, char_s)
        return self.link

    # ------------------------------------------------------------ truth
    def ground_truth(self) -> GroundTruth:
        """True joint angles, tool pose, blocks, collisions and violations, now."""
        return self.rhino.ground_truth()

    def start_hanoi(self) -> None:
        """From now on, Tower of Hanoi rule breaks are flagged (earlier flags cleared)."""
        self.rhino.start_hanoi()

    def stop_hanoi(self) -> None:
        self.rhino.stop_hanoi()

    def reset_scene(self, start_base: int, block_count: int,
                    single_blocks_world_cm: tuple[tuple[float, float], ...] | None = None) -> str | None:
        """The tower restacked at `start_base` (`block_count` blocks), the single blocks at
        `single_blocks_world_cm` (default: the scene's); why not, or None."""
        return self.rhino.reset_scene(start_base, block_count, single_blocks_world_cm)

    def hanoi_violations(self) -> tuple[HanoiViolation, ...]:
        return self.ground_truth().violations

    # ------------------------------------------------------------ time, faults
    def run_for(self, seconds: float) -> None:
        """Let time pass: instant on the virtual clock, a sleep on the real one."""
        self.clock.wait_until_ns(self.clock.now_ns() + int(seconds * NS_PER_S))
        self.rhino.ground_truth()

    def inject_faults(self, **kwargs) -> None:
        """See `FaultInjector.configure`: drop_fraction, corrupt_fraction, delay_fraction, ..."""
        self.faults.configure(**kwargs)

    def disconnect(self) -> None:
        self.faults.disconnect()

    def reconnect(self) -> None:
        self.faults.reconnect()


def _name_of(name_or_url: str) -> str:
    if "://" in name_or_url:
        parts = urlsplit(name_or_url)
        return parts.netloc or parts.path.strip("/")
    return name_or_url


def create_simulator(
    config: RobotConfig | None = None, name: str | None = None, clock: str = "real"
) -> Simulator:
    """Make and register a simulator (a name already in use is replaced)."""
    with _REGISTRY_LOCK:
        name = name or f"sim{next(_ANONYMOUS)}"
        sim = Simulator(name, config or load_default_config(), clock)
        _REGISTRY[name] = sim
        return sim


def get_simulator(name_or_url: str) -> Simulator | None:
    """The running simulator of that name (or `rhinosim://NAME...` URL), if any."""
    with _REGISTRY_LOCK:
        return _REGISTRY.get(_name_of(name_or_url))


def forget_simulator(name_or_url: str) -> None:
    with _REGISTRY_LOCK:
        _REGISTRY.pop(_name_of(name_or_url), None)


def running_simulators() -> dict[str, Simulator]:
    with _REGISTRY_LOCK:
        return dict(_REGISTRY)
