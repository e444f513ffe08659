"""The proof a classroom's e-stop carries that it holds the lab's secret (issue 17).

An e-stop request is JSON: who sends it, for which key, when, a nonce, and an
HMAC-SHA256 of those made with the lab's secret (`app.network.lab_net.lab_secret`,
the password the router also checks). A station accepts it only if the MAC is
right for the key it was asked on, the time is within `MAX_AGE_S` of its own
clock and not before the station started (`started_ns`), and the nonce is new.
A recorded request cannot be sent again: not while the station runs (its nonce is
remembered) and not after it restarts (the nonces are kept in memory only, so a
request made before this start is refused, whatever its nonce).

Anything that is not such a request (not JSON, nested too deep, a time of 1e400,
a field of the wrong type) is refused with a sentence, never an exception.

>>> secret = b"lab-secret"
>>> request = make_request(secret, "rhino/bench3/station/estop", "ta-laptop", 1_000_000_000_000, "n1")
>>> checker = ProofChecker(secret)
>>> checker.check(request, "rhino/bench3/station/estop", 1_000_500_000_000)
(True, 'ta-laptop')
>>> checker.check(request, "rhino/bench3/station/estop", 1_000_500_000_000)
(False, 'refused: this request was already used (a replayed e-stop)')
>>> ProofChecker(b"other").check(make_request(secret, "rhino/*/station/estop", "x", 0, "n2"), "rhino/*/station/estop", 0)
(False, "refused: the proof of the lab's secret does not match (wrong secret in the sender's Zenoh config)")
>>> restarted = ProofChecker(secret, started_ns=1_000_200_000_000)  # the same station, restarted
>>> restarted.check(request, "rhino/bench3/station/estop", 1_000_500_000_000)[1]
'refused: the request was made before this station started (a recorded e-stop sent again)'
>>> checker.check(b'{"sender": "x", "time_ns": 1e400, "nonce": "n", "mac": "m"}', "k", 0)[1]
'refused: an e-stop request needs JSON with sender, time_ns, nonce and mac (strings, time_ns whole nanoseconds)'
"""

from __future__ import annotations

import hashlib
import hmac
import json
import secrets
import threading
from collections import deque

from rhino.files import json5_depth

MAX_AGE_S = 30.0  # a request older (or newer) than this by the station's clock is refused
MAX_REQUEST_BYTES = 4096
MAX_FIELD_CHARS = 200  # a sender's name or a nonce
_SEEN_KEPT = 4096  # nonces remembered (a request older than MAX_AGE_S is refused anyway)


def _mac(secret: bytes, key: str, sender: str, time_ns: int, nonce: str) -> str:
    text = json.dumps([key, sender, int(time_ns), nonce], separators=(",", ":"))
    return hmac.new(secret, text.encode(), hashlib.sha256).hexdigest()


def make_request(secret: bytes | None, key: str, sender: str, time_ns: int, nonce: str | None = None) -> bytes:
    """An e-stop request for `key` (one station's or the wildcard); without a secret it has no proof."""
    nonce = nonce or secrets.token_hex(8)
    body: dict[str, object] = {"sender": sender, "time_ns": int(time_ns), "nonce": nonce}
    if secret:
        body["mac"] = _mac(secret, key, sender, time_ns, nonce)
    return json.dumps(body).encode()


def _bounded_loads(payload: bytes) -> object:
    """JSON, or None when it is not (or nests deeper than the flat request it should be)."""
    # json.loads recurses: a 4 kB nest of '[' would be a RecursionError.
    if json5_depth(payload.decode("utf-8", "replace")) > 2:
        return None
    try:
        return json.loads(payload, parse_constant=lambda name: None)  # NaN, Infinity: no numbers
    except (ValueError, RecursionError):  # UnicodeDecodeError is a ValueError
        return None


def parse_request(payload: bytes) -> tuple[str, int, str, str | None] | None:
    """(sender, time_ns, nonce, mac or None) of a request, None if it is not one.

    >>> parse_request(b'{"sender": "ta", "time_ns": 5, "nonce": "n1"}')
    ('ta', 5, 'n1', None)
    >>> parse_request(b'{"sender": "ta", "time_ns": 5.0, "nonce": "n1"}') is None  # whole ns only
    True
    >>> parse_request(b"[" * 4000) is None
    True
    """
    body = _bounded_loads(payload)
    if not isinstance(body, dict):
        return None
    sender, time_ns, nonce, mac = (body.get(k) for k in ("sender", "time_ns", "nonce", "mac"))
    if not (isinstance(sender, str) and 0 < len(sender) <= MAX_FIELD_CHARS
            and isinstance(nonce, str) and 0 < len(nonce) <= MAX_FIELD_CHARS):
        return None
    if type(time_ns) is not int or not (mac is None or isinstance(mac, str)):
        return None  # (bool is an int's subclass: `type(...) is int` keeps true and false out)
    return sender, time_ns, nonce, mac


class ProofChecker:
    """A station's check of e-stop requests (thread-safe: the queryable's callbacks run on Zenoh's threads)."""

    def __init__(self, secret: bytes | None, started_ns: int = 0) -> None:
        self.secret = secret
        self.started_ns = started_ns  # the station's start by its clock: nothing older is taken
        self._seen: deque[str] = deque(maxlen=_SEEN_KEPT)
        self._lock = threading.Lock()

    def check(self, payload: bytes | None, key: str, now_ns: int) -> tuple[bool, str]:
        """(True, sender) or (False, why it is refused)."""
        if self.secret is None:
            return False, ("refused: this station has no lab secret (give it --zenoh-config with "
                           "metadata.rhino_lab.estop_secret, docs/lab-room/bench1.json5)")
        if not payload or len(payload) > MAX_REQUEST_BYTES:
            return False, "refused: an e-stop request needs a JSON body with the proof of the lab's secret"
        fields = parse_request(payload)
        if fields is None:
            return False, ("refused: an e-stop request needs JSON with sender, time_ns, nonce and mac "
                           "(strings, time_ns whole nanoseconds)")
        sender, time_ns, nonce, mac = fields
        if mac is None:
            return False, "refused: no proof of the lab's secret (unauthenticated)"
        if not hmac.compare_digest(mac, _mac(self.secret, key, sender, time_ns, nonce)):
            return False, ("refused: the proof of the lab's secret does not match (wrong secret in the "
                           "sender's Zenoh config)")
        if abs(now_ns - time_ns) > MAX_AGE_S * 1e9:
            return False, f"refused: the request's time is more than {MAX_AGE_S:g} s from this station's clock"
        if time_ns < self.started_ns:
            return False, "refused: the request was made before this station started (a recorded e-stop sent again)"
        with self._lock:
            if nonce in self._seen:
                return False, "refused: this request was already used (a replayed e-stop)"
            self._seen.append(nonce)
        return True, sender
