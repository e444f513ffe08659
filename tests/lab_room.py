"""A lab room on this machine for the tests and the benchmark: a router and stations as
processes (`rhino-lab router`, `rhino-lab --station NAME ... station --demo hanoi`), on a
localhost port, with the lab's user and password (no multicast anywhere).

`LabRoom(folder, acl=True)` is the shipped room instead (docs/lab-room/router-acl.json5 and
bench1.json5, bench2.json5, classroom.json5): one user/password a member and the router's
access control, the files as shipped but for the router's address, the users' dictionary's
path and the passwords."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

SECRET = "lab-s3cret"
USER = "rhino-lab"
DOCS = Path(__file__).resolve().parents[1] / "docs" / "lab-room"
SHIPPED_LISTEN = "tcp/0.0.0.0:7447"
SHIPPED_CONNECT = "tcp/192.168.1.10:7447"
SHIPPED_USERS = "/etc/rhino-lab/users.txt"
ACL_MEMBERS = ("bench1", "bench2", "classroom")


def password(member: str) -> str:
    return f"pw-{member}-s3cret"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


HANG_S = 120.0  # processes on a loaded single core: only a hang takes this long


def wait_until(condition, timeout_s: float = HANG_S, what: str = "the condition", poll_s: float = 0.05):
    """`condition()`'s first true value; the timeout only catches a hang (shorter ones asked
    for are raised to `HANG_S`: a verdict must not depend on the machine's load)."""
    timeout_s = max(timeout_s, HANG_S)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(poll_s)
    said = what() if callable(what) else what  # a callable says what it saw at the timeout
    raise AssertionError(f"timed out after {timeout_s} s waiting for {said}")


class LabRoom:
    """Configs in `folder`, a router on a free port, stations started and killed by name."""

    def __init__(self, folder: Path, *, auth: bool = True, acl: bool = False) -> None:
        self.folder = folder
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.processes: dict[str, subprocess.Popen] = {}
        self.acl = acl
        self.member_configs: dict[str, Path] = {}
        if acl:
            self._shipped_room()
            return
        users = folder / "users.txt"
        users.write_text(f"{USER}:{SECRET}\n")
        usrpwd = f'transport: {{auth: {{usrpwd: {{user: "{USER}", password: "{SECRET}"}}}}}},' if auth else ""
        router_auth = f'transport: {{auth: {{usrpwd: {{dictionary_file: "{users}"}}}}}},' if auth else ""
        self.router_config = folder / "router.json5"
        self.router_config.write_text(f"{{ {router_auth} scouting: {{multicast: {{enabled: false}}}} }}")
        # The lab's config: what every station and the classroom are given.
        self.lab_config = folder / "lab.json5"
        self.lab_config.write_text(f'{{ {usrpwd} connect: {{endpoints: ["{self.endpoint}"]}}, '
                                   "scouting: {multicast: {enabled: false}, gossip: {enabled: false}} }")
        # The same without the credentials: a classroom that does not hold the lab's secret.
        self.no_secret_config = folder / "no-secret.json5"
        self.no_secret_config.write_text(f'{{ connect: {{endpoints: ["{self.endpoint}"]}}, '
                                         "scouting: {multicast: {enabled: false}} }")

    def _shipped_room(self) -> None:
        users = self.folder / "users.txt"
        users.write_text("".join(f"{m}:{password(m)}\n" for m in ACL_MEMBERS))
        text = (DOCS / "router-acl.json5").read_text()
        assert SHIPPED_LISTEN in text and SHIPPED_USERS in text, "the shipped router config changed its form"
        self.router_config = self.folder / "router-acl.json5"
        self.router_config.write_text(text.replace(SHIPPED_LISTEN, self.endpoint).replace(SHIPPED_USERS, str(users)))
        for member in ACL_MEMBERS:
            text = (DOCS / f"{member}.json5").read_text()
            assert SHIPPED_CONNECT in text and f"change-me-{member}" in text
            path = self.folder / f"{member}.json5"
            path.write_text(text.replace(SHIPPED_CONNECT, self.endpoint).replace(f"change-me-{member}", password(member)))
            self.member_configs[member] = path
        self.lab_config = self.member_configs["classroom"]

    def config_of(self, name: str) -> Path:
        """The Zenoh config station `name` is given (its own in the shipped room)."""
        return self.member_configs[name] if self.acl else self.lab_config

    def _spawn(self, name: str, args: list[str]) -> subprocess.Popen:
        log = open(self.folder / f"{name}.log", "ab")  # noqa: SIM115 (the process keeps it)
        process = subprocess.Popen([sys.executable, "-m", "app.cli", *args], stdout=log, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL, env=os.environ | {"PYTHONUNBUFFERED": "1"})
        self.processes[name] = process
        return process

    def start_router(self) -> None:
        listen = [] if self.acl else ["--listen", self.endpoint]  # the shipped file says where
        self._spawn("router", ["--zenoh-config", str(self.router_config), "router", *listen])
        wait_until(lambda: "listens" in self.log("router"), what="the router to listen")

    def start_station(self, name: str, demo: str = "hanoi", extra: tuple[str, ...] = (),
                      process_name: str | None = None) -> subprocess.Popen:
        return self._spawn(process_name or name, ["--station", name, "--zenoh-config", str(self.config_of(name)),
                           "--record-dir", str(self.folder / "recordings"), *extra, "station", "--demo", demo])

    def log(self, name: str) -> str:
        path = self.folder / f"{name}.log"
        return path.read_text(errors="replace") if path.exists() else ""

    def kill(self, name: str, signum: int = signal.SIGKILL) -> None:
        process = self.processes.pop(name)
        process.send_signal(signum)
        process.wait(timeout=10)

    def close(self) -> None:
        for name in [n for n in self.processes if n != "router"] + ["router"]:
            process = self.processes.pop(name, None)
            if process is None:
                continue
            process.send_signal(signal.SIGTERM)
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
