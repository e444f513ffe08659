"""The soak drives the app as the functional tests do (their fixtures, their waits)."""

from tests.functional.conftest import _pilot_waits_for_events, make_test_app  # noqa: F401
