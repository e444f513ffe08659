"""The proof a classroom's e-stop carries that it holds the lab's secret (issue 17).

An e-stop request is JSON: who sends it, for which key, when, a nonce, and an
HMAC-SHA256 of those made with the lab's secret (`recordings.lab_net.lab_secret`,
the password the router also checks). A station accepts it only if the MAC is
right for the key it was asked on, the time is within `MAX_AGE_S` of its own
clock, and the nonce is new (a recorded request cannot be sent again).

>>> secret = b"lab-secret"
>>> request = make_request(secret, "rhino/bench3/station/estop", "ta-laptop", 1_000_000_000_000, "n1")
>>> checker = ProofChecker(secret)
>>> checker.check(request, "rhino/bench3/station/estop", 1_000_500_000_000)
(True, 'ta-laptop')
>>> checker.check(request, "rhino/bench3/station/estop", 1_000_500_000_000)
(False, 'refused: this request was already used (a replayed e-stop)')
>>> ProofChecker(b"other").check(make_request(secret, "rhino/*/station/estop", "x", 0, "n2"), "rhino/*/station/estop", 0)
(False, "refused: the proof of the lab's secret does not match (wrong secret in the sender's Zenoh config)")
"""

from __future__ import annotations

import hashlib
import hmac
import json
import secrets
import threading
from collections import deque

MAX_AGE_S = 30.0  # a request older (or newer) than this by the station's clock is refused
MAX_REQUEST_BYTES = 4096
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


class ProofChecker:
    """A station's check of e-stop requests (thread-safe: the queryable's callbacks run on Zenoh's threads)."""

    def __init__(self, secret: bytes | None) -> None:
        self.secret = secret
        self._seen: deque[str] = deque(maxlen=_SEEN_KEPT)
        self._lock = threading.Lock()

    def check(self, payload: bytes | None, key: str, now_ns: int) -> tuple[bool, str]:
        """(True, sender) or (False, why it is refused)."""
        if self.secret is None:
            return False, ("refused: this station has no lab secret (give it --zenoh-config with the "
                           "lab's transport.auth.usrpwd user and password)")
        if not payload or len(payload) > MAX_REQUEST_BYTES:
            return False, "refused: an e-stop request needs a JSON body with the proof of the lab's secret"
        try:
            body = json.loads(payload)
            sender, time_ns, nonce = str(body["sender"]), int(body["time_ns"]), str(body["nonce"])
            mac = body.get("mac")
        except (ValueError, TypeError, KeyError, AttributeError):
            return False, "refused: an e-stop request needs JSON with sender, time_ns, nonce and mac"
        if not isinstance(mac, str):
            return False, f"refused: no proof of the lab's secret (from {sender[:40]!r}, unauthenticated)"
        if not hmac.compare_digest(mac, _mac(self.secret, key, sender, time_ns, nonce)):
            return False, ("refused: the proof of the lab's secret does not match (wrong secret in the "
                           "sender's Zenoh config)")
        if abs(now_ns - time_ns) > MAX_AGE_S * 1e9:
            return False, f"refused: the request's time is more than {MAX_AGE_S:g} s from this station's clock"
        with self._lock:
            if nonce in self._seen:
                return False, "refused: this request was already used (a replayed e-stop)"
            self._seen.append(nonce)
        return True, sender
