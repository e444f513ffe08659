"""The application's name and version, for `--version`, recordings and user folders.

>>> APP_NAME
'rhino-lab'
>>> app_version() != ""
True
"""

from __future__ import annotations

APP_NAME = "rhino-lab"


def app_version() -> str:
    """The installed distribution's version; "unknown (not installed)" from a bare checkout."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(APP_NAME)
    except PackageNotFoundError:
        return "unknown (not installed)"
