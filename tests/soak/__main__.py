"""The long soak: `python -m tests.soak [--actions N] [--seed N]` (`make soak`, ACTIONS and SEED).

It drives the real app in a headless `run_test()`, as the 300-action test does, and prints the
seed first and the rate (actions per second of wall time) at the end.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import sys
import tempfile
from pathlib import Path

import pytest

from app.lab.settings import AppSettings
from app.main import make_app
from rhino.config import load_default_config
from tests.pilot_waits import patch_pilot_idle
from tests.soak.driver import (
    APP_SIZE,
    SoakFailure,
    seed_from_env,
    soak,
    soak_settings,
    write_calibration,
)


async def _main(actions: int, seed: int, folder: Path) -> None:
    config = load_default_config()
    settings = AppSettings(**soak_settings(write_calibration(config, folder / "calibration.toml")))
    app = make_app(config, settings)
    try:
        async with app.run_test(size=APP_SIZE) as pilot:
            await soak(app, pilot, actions, seed, say=lambda line: print(line, flush=True))
    finally:
        app.robot.controller.simulator.clock.release()  # a failure while held must not hang the close


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.soak", description=__doc__)
    parser.add_argument("--actions", type=int, default=int(os.environ.get("ACTIONS", "10000")))
    parser.add_argument("--seed", type=int, default=None, help="default: SEED, or a fresh one")
    args = parser.parse_args()
    seed = args.seed if args.seed is not None else seed_from_env()
    with tempfile.TemporaryDirectory() as folder, pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_DATA_HOME", folder)  # nothing of the user's is read or written
        patch.setenv("XDG_CONFIG_HOME", folder)
        patch_pilot_idle(patch)
        try:
            asyncio.run(_main(args.actions, seed, Path(folder)))
        except SoakFailure as failure:
            print(failure, file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
