"""`call_within`: run a call that must not block, and fail (not hang the suite) if it does."""

import threading


def call_within(seconds, fn, *args, **kwargs):
    """fn(*args, **kwargs) on a daemon thread; {"value": ...} or {"error": exc}."""
    outcome = {}

    def run():
        try:
            outcome["value"] = fn(*args, **kwargs)
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            outcome["error"] = exc

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), f"{getattr(fn, '__name__', fn)} blocked for {seconds} s"
    return outcome
