"""A line-by-line Python port of the UIUC ECE 470 Mark III host code (rhino.c, D. Herring 2003-2005).

Written by us from what the sources were found to do (docs/ARCHITECTURE.md, "Protocol fidelity"), not from their text:
the routines keep the original's names, order of bytes, constants and return values, so a
test can assert what the real program concludes. The Windows version (WIN) is the reference;
`ros=True` selects the ROS port's open sequence (rhino_ros: no `Q`, one setting per call).

Deviations (each for a reason, none changes what goes over the line):
- the ROS port's inquiry ignores timeouts (its `read` shadows POSIX read); we port WIN's
  semantics: a missing byte is -1, never "35 steps to go";
- WIN drains the input after `Q` with 1.5 s reads until one comes back empty; we drain until
  nothing comes for DRAIN_TIMEOUT_S (the suite must stay fast; the bytes sent are the same),
  waiting with select rather than changing the port's timeout (a reconfiguration, row 9);
- every loop keeps the original's exit conditions, plus a cap (MAX_PASSES) so a regression
  in the simulator fails the test instead of hanging it.
"""

from __future__ import annotations

import select
import termios

import serial

FORWARD = "+"
REVERSE = "-"
STALL = 10  # send/receive cycles without motion that signal a stall
CLOSE_A = 50  # the gripper's "closed" target: 50 clicks from its homed (open) zero
JOINTS = 5  # B..F; ignores the gripper and the "extra" motors G and H
MOTORS = "ABCDEFGH"
OFFSET = 32  # every reply byte is 32 + value
READ_TIMEOUT_S = 0.6  # WIN: 100 ms per byte + 500 ms
DRAIN_TIMEOUT_S = 0.1
MAX_PASSES = 5000
MAX_PROBES = 60  # rhino_home's 20-step probes: 1200 counts, more than any joint's travel
# rhino_switch: (command, bit of byte - 32); 1 = open.
SWITCH_BITS = {
    "A": ("J", 0x10), "B": ("J", 0x20),
    "C": ("I", 0x01), "D": ("I", 0x02), "E": ("I", 0x04), "F": ("I", 0x08), "G": ("I", 0x10), "H": ("I", 0x20),
}  # fmt: skip


class UiucRhino:
    """The host's state (its own step counts for A..H) and the routines of rhino.c."""

    def __init__(self) -> None:
        self.positions = [0] * 8
        self.port: serial.Serial | None = None
        self.messages: list[str] = []  # what the program prints
        self.ignored_setting_errors = 0  # ROS open: tcsetattr failures its library ignores

    def printf(self, text: str) -> None:
        self.messages.append(text)

    # ------------------------------------------------------------ rhino_opencomm
    def rhino_opencomm(self, path: str, ros: bool = False) -> int:
        if ros:
            # rhino_ros: a port built with library defaults, then each setting one after
            # another (wjwwood serial reconfigures the port at each; issue 14 row 9). That
            # library ignores tcsetattr's result, so a refused setting is counted, not fatal.
            self.port = serial.Serial(path, 9600, timeout=READ_TIMEOUT_S)
            for name, value in (("baudrate", 9600), ("bytesize", 7), ("parity", "E"), ("stopbits", 2)):
                try:
                    setattr(self.port, name, value)
                except termios.error:
                    self.ignored_setting_errors += 1
            self.port.reset_input_buffer()  # "reset the controller and the input buffer"
            self.port.reset_output_buffer()
            self.printf("in out buffer flushed")
        else:
            # WIN: "9600,e,7,2" in one DCB, no flow control.
            self.port = serial.Serial(path, 9600, bytesize=7, parity="E", stopbits=2, timeout=READ_TIMEOUT_S)
            self.port.write(b"Q\r")  # "Reset the controller"
            while select.select([self.port.fd], [], [], DRAIN_TIMEOUT_S)[0]:  # drain; nothing is parsed
                self.port.read(max(1, self.port.in_waiting))
        self.rhino_inquire("A")  # warm-up: A and B are ignored
        self.rhino_inquire("B")
        if self.rhino_inquire("C") < 0:
            self.printf("Connection not established.")
            return -1
        if not ros:
            self.rhino_home("A")  # "Auto-synch the gripper commands"
        self.printf("Connection established.")
        return 0

    def rhino_closecomm(self) -> None:
        if self.port is not None:
            self.port.close()
            self.port = None

    def rhino_init(self) -> None:
        self.positions = [0] * 8

    # ------------------------------------------------------------ the wire
    def _write(self, text: str) -> bool:
        data = text.encode("ascii")
        return self.port.write(data) == len(data)

    def rhino_inquire(self, motor: str) -> int:
        """Steps still to go for `motor` (0..95), or -1 (illegal motor, I/O failure, timeout)."""
        if motor not in MOTORS:
            self.printf("Illegal motor")
            return -1
        if not self._write(f"{motor}?\r"):
            return -1
        reply = self.port.read(1)
        if len(reply) == 0:
            return -1
        return reply[0] - OFFSET  # "Fix the communications offset"

    def rhino_switch(self, motor: str) -> int:
        """1 if the motor's limit switch is closed, 0 if open, -1 on failure."""
        if motor not in SWITCH_BITS:
            self.printf("Illegal motor")
            return -1
        command, bit = SWITCH_BITS[motor]
        if not self._write(command + "\r"):
            return -1
        reply = self.port.read(1)
        if len(reply) == 0:
            return -1
        value = reply[0] - OFFSET
        return int(not (value & bit))  # "An open switch is a '1'."

    # ------------------------------------------------------------ moves
    def rhino_move(self, motor: str, dest: int) -> int:
        """Move one motor to `dest` (host counts); B..F go through rhino_ammove ("QUICK FIX")."""
        if motor not in MOTORS:
            self.printf("Illegal motor")
            return -1
        index = MOTORS.index(motor)
        if "B" <= motor <= "F":
            dests = self.positions[1 : 1 + JOINTS]
            dests[index - 1] = dest
            return self.rhino_ammove(dests)
        to_move = dest - self.positions[index]
        if to_move < 0:
            sign, cmd, to_move = -1, REVERSE, -to_move
        else:
            sign, cmd = 1, FORWARD
        error = self.rhino_inquire(motor)
        old_error, no_move, passes = error, 0, 0
        while self.positions[index] != dest and no_move < STALL and passes < MAX_PASSES:
            passes += 1
            if error < 0:
                no_move += 1
                error = self.rhino_inquire(motor)
                continue
            increment = min(95 - error, to_move)
            to_move -= increment
            if not self._write(f"{motor}{cmd}{increment}\r"):
                return -1
            moved = old_error - error
            self.positions[index] += sign * moved
            old_error = error + increment
            no_move = no_move + 1 if moved == 0 else 0
            error = self.rhino_inquire(motor)
        if no_move >= STALL:
            # Clear the stall: send the backlog back once; the position is not adjusted.
            sign, cmd = -sign, REVERSE if cmd == FORWARD else FORWARD
            if not self._write(f"{motor}{cmd}{old_error}\r"):
                return -1
            no_move, passes = 0, 0
            while no_move < STALL and error != 0 and passes < MAX_PASSES:
                passes += 1
                temp = self.rhino_inquire(motor)
                if error != 0 and error == temp:
                    no_move += 1
                else:
                    error, no_move = temp, 0
                if no_move == STALL:
                    self.printf(f"Could not clear the stall on motor {motor}")
        return dest - self.positions[index]

    def rhino_mmove(self, b: int, c: int, d: int, e: int, f: int) -> int:
        return self.rhino_ammove([b, c, d, e, f])

    def rhino_ammove(self, dest: list[int]) -> int:
        """Move B..F together to `dest` (host counts): 0 on success (or a cleared stall), -1."""
        dest = list(dest)
        motors = [chr(ord("B") + j) for j in range(JOINTS)]
        to_move, sign, cmd = [0] * JOINTS, [1] * JOINTS, [FORWARD] * JOINTS
        for j in range(JOINTS):
            to_move[j] = dest[j] - self.positions[j + 1]
            if to_move[j] < 0:
                sign[j], cmd[j], to_move[j] = -1, REVERSE, -to_move[j]
        error = [self.rhino_inquire(m) for m in motors]
        old_error = list(error)
        no_move = [0] * JOINTS
        stalled, passes = False, 0
        while not stalled and any(dest[j] != self.positions[j + 1] for j in range(JOINTS)):
            passes += 1
            if passes > MAX_PASSES:
                return -1
            for j, m in enumerate(motors):
                if no_move[j] > STALL:
                    if error[j] < 10 and abs(dest[j] - self.positions[j + 1]) < 10:
                        dest[j] = self.positions[j + 1]  # "ignore the stall if we are essentially there"
                    else:
                        self.printf(f"Error: motor {m} stalled.")
                        stalled = True
                if error[j] < 0:
                    no_move[j] += 6
                    error[j] = self.rhino_inquire(m)
                    continue
                increment = min(95 - error[j], to_move[j])
                to_move[j] -= increment
                if not self._write(f"{m}{cmd[j]}{increment}\r"):  # sent even when 0
                    return -1
                moved = old_error[j] - error[j]
                self.positions[j + 1] += sign[j] * moved
                old_error[j] = error[j] + increment
                if moved <= 0 and dest[j] != self.positions[j + 1]:
                    no_move[j] += 1  # "catch both no motion and negative motion"
                else:
                    no_move[j] = 0
                error[j] = self.rhino_inquire(m)
        if not stalled:
            for j in range(JOINTS):  # the "small epsilons"
                self.positions[j + 1] += sign[j] * error[j]
            return 0
        # "Return the motors to the last pre-stall position"
        for j, m in enumerate(motors):
            sign[j], cmd[j] = -sign[j], REVERSE if cmd[j] == FORWARD else FORWARD
            if not self._write(f"{m}{cmd[j]}{old_error[j]}\r"):
                return -1
            no_move[j] = 0
        stalled, errors, passes = False, 1, 0
        while not stalled and errors != 0 and passes < MAX_PASSES:
            passes += 1
            errors = 0
            for j, m in enumerate(motors):
                temp = self.rhino_inquire(m)
                if temp < 0:
                    no_move[j] += 6
                elif error[j] != 0 and error[j] == temp:
                    no_move[j] += 1
                else:
                    error[j], no_move[j] = temp, 0
                if no_move[j] > 10:
                    self.printf(f"Could not clear the stall on motor {m}")
                    stalled = True
                errors += error[j]
        return -1 * stalled

    # ------------------------------------------------------------ homing, gripper
    def rhino_home(self, motor: str) -> int:
        if motor not in MOTORS:
            self.printf("Invalid motor")
            return -1
        index = MOTORS.index(motor)
        self.rhino_move(motor, 0)  # soft home first, "to improve switch finding"
        if motor == "A":
            self.rhino_move("A", 200)  # "this has to stall"
            self.positions[index] = 0
            self.rhino_move("A", -CLOSE_A)  # "open the gripper its default distance"
            self.positions[index] = 0
        elif "B" <= motor <= "F":
            found = self.rhino_switch(motor) > 0
            delta, probes = 20, 0
            while not found and probes < MAX_PROBES:
                probes += 1
                if self.rhino_move(motor, delta) != 0:
                    delta = -delta
                self.positions[index] = 0  # each probe is a fresh relative move
                found = self.rhino_switch(motor) > 0
            # "Center the switch": an empty step in the original.
            self.positions[index] = 0
        return 0

    def rhino_softhome(self) -> int:
        return self.rhino_ammove([0] * JOINTS)

    def rhino_hardhome(self) -> int:
        self.rhino_ungrip()  # "Don't drag things around with us."
        for motor in "EDBCFA":  # "The sequence used by the Rhino people"
            self.rhino_home(motor)
        self.rhino_init()
        return 0

    def rhino_grip(self) -> int:
        """Close the gripper; the width of the object in clicks."""
        self.rhino_move("A", CLOSE_A)
        return CLOSE_A - self.positions[0]

    def rhino_ungrip(self) -> int:
        return self.rhino_move("A", 0)
