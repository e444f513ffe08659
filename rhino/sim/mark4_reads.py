"""The read commands of the simulated Mark IV: each answers one value (a mixin of `Mark4Server`).

Every handler takes the command's parameters and returns what is written back
(the server adds the CR). They read the server's registers and the body; none
changes anything but `SE`, which pops the error stack.

>>> from rhino.config import load_default_config
>>> from rhino.sim.clock import VirtualClock
>>> from rhino.sim.mark4_server import Mark4Server
>>> from rhino.sim.robot import SimulatedRhino
>>> server = Mark4Server(SimulatedRhino(load_default_config(), VirtualClock()))
>>> server._rl([]), server._sc([]), server._ss([])   # at home: only G and H open; pendant mode
(192, 64, 0)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from rhino.config import MOTOR_LETTERS
from rhino.controller.mark4_protocol import (
    MARK4_MOTORS,
    SC_GENERIC,
    SC_GRIPPER_DISABLED,
    SC_HOST,
    SC_PENDANT_ENABLED,
    SC_SCARA,
    SC_XYZ,
    SS_BUSY,
    SS_DELAY,
    SS_ERROR,
    SS_NO_PENDANT,
    SS_WAIT,
)

if TYPE_CHECKING:
    from rhino.sim.robot import SimulatedRhino

VERSION = b"Rhino Mark IV (rhino-lab simulator) V 1.0 SN 0000"


class Mark4Reads:
    """`_ss`, `_pa`, `_rl` ...: the answers of the read commands."""

    # The body and the registers they read, which Mark4Server sets (declared for the type checker).
    rhino: SimulatedRhino
    errors: list[int]
    host_mode: bool
    pendant_present: bool
    gripper_enabled: bool
    robot_type: int
    xyz_mode: bool
    gripper_closed: bool
    system_speed_pct: int
    accel_pct: int
    motor_speed_pct: dict[str, int]
    motor_mode: dict[str, int]
    gains: dict[str, dict[str, int]]
    dest: dict[str, int]
    soft_home: dict[str, int]
    outputs: int
    inputs: int
    waiting_for: tuple[int, int] | None
    delay_until_ns: int
    if TYPE_CHECKING:

        def _motor(self, text: str, allowed: str = ...) -> str: ...
        @staticmethod
        def _int(text: str, low: int, high: int) -> int: ...
        def _actual(self, m: str) -> int: ...
        def _moving(self) -> list[str]: ...

    def _ss(self, args: list[str]) -> int:
        r = self.rhino
        value = SS_BUSY if self._moving() else 0
        value |= SS_ERROR if self.errors else 0
        value |= SS_DELAY if r.time_ns < self.delay_until_ns else 0
        value |= SS_WAIT if self.waiting_for is not None and not self._input_is(*self.waiting_for) else 0
        return value | (0 if self.pendant_present else SS_NO_PENDANT)

    def _sc(self, args: list[str]) -> int:
        value = (SC_HOST if self.host_mode else 0) | SC_PENDANT_ENABLED
        value |= SC_GENERIC if self.robot_type == 2 else 0
        value |= SC_SCARA if self.robot_type == 1 else 0
        value |= 0 if self.gripper_enabled and self.robot_type != 2 else SC_GRIPPER_DISABLED
        return value | (SC_XYZ if self.xyz_mode else 0)

    def _se(self, args: list[str]) -> int:
        return self.errors.pop() if self.errors else 0

    def _sa(self, args: list[str]) -> int:
        return sum(1 << MARK4_MOTORS.index(m) for m in self._moving())

    def _rl(self, args: list[str]) -> int:
        # 1 = open; G and H have no switch and read open.
        return sum(1 << i for i, m in enumerate(MARK4_MOTORS) if m not in MOTOR_LETTERS or not self.rhino.switch_closed(m))

    def _pa(self, args: list[str]) -> int:
        return self._actual(self._motor(args[0]))

    def _pw(self, args: list[str]) -> int:
        return self.dest[self._motor(args[0])]

    def _hr(self, args: list[str]) -> int:
        return self.soft_home[self._motor(args[0])]

    def _sm(self, args: list[str]) -> int:
        return self.motor_mode[self._motor(args[0])]

    def _vr(self, args: list[str]) -> int:
        return self.motor_speed_pct[self._motor(args[0])]

    def _va(self, args: list[str]) -> int:
        m = self._motor(args[0])
        return self.motor_speed_pct[m] if m in MOTOR_LETTERS and self.rhino.is_moving(m) else 0

    def _dr(self, args: list[str]) -> int:
        return self._va(args)

    def _vx(self, args: list[str]) -> int:
        return self.system_speed_pct

    def _ar(self, args: list[str]) -> int:
        return self.accel_pct

    def _gs(self, args: list[str]) -> int:
        return int(self.gripper_closed and self.gripper_enabled and self.robot_type != 2)

    def _sv(self, args: list[str]) -> bytes:
        return VERSION

    def _sp(self, args: list[str]) -> int:
        return 0

    def _su(self, args: list[str]) -> int:
        return int(self.rhino.time_ns // 60_000_000_000)

    def _sz(self, args: list[str]) -> int:
        return max(0, -(-(self.delay_until_ns - self.rhino.time_ns) // 100_000_000))

    def _xyz_read(self, args: list[str]) -> str:
        return "0.00"  # xyz registers are not simulated

    _pz = _ua = _uh = _uo = _ut = _uy = _xyz_read

    def _xr(self, args: list[str]) -> int:
        self._int(args[0], 1, 2)
        return 0

    def _gain(self, which: str, args: list[str]) -> int:
        return self.gains[which][self._motor(args[0])]

    def _ra(self, args: list[str]) -> int:
        return self._gain("A", args)

    def _rb(self, args: list[str]) -> int:
        return self._gain("B", args)

    def _rc(self, args: list[str]) -> int:
        return self._gain("C", args)

    def _limit_closed_bits(self) -> int:
        return sum(1 << i for i, m in enumerate(MOTOR_LETTERS) if self.rhino.switch_closed(m))

    def _input_is(self, bit: int, state: int) -> bool:
        field = self.inputs if bit <= 8 else self._limit_closed_bits()
        return (field >> ((bit - 1) % 8) & 1) == state

    def _ib(self, args: list[str]) -> int:
        return int(self._input_is(self._int(args[0], 1, 16), 1))

    def _ip(self, args: list[str]) -> int:
        return self.inputs

    def _ix(self, args: list[str]) -> int:
        return self._limit_closed_bits()

    def _or(self, args: list[str]) -> int:
        return self.outputs

    def _ft(self, args: list[str]) -> bytes:
        return b"%\x1a"  # no program in memory
