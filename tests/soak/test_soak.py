"""Issue 26: the soak in `make test`: 300 seeded random lab actions on the app, every invariant
checked after each (tests/soak/driver.py). Its seed is fixed (MAKE_TEST_SEED), so `make test`
gives the same verdict on every run; `SEED=N` runs another (and reproduces a failure of it),
`SOAK_ACTIONS` changes its length. `make soak` runs 10,000 on a fresh seed."""

import os

from tests.soak.driver import APP_SIZE, soak, soak_settings, write_calibration

ACTIONS = int(os.environ.get("SOAK_ACTIONS", "300"))
MAKE_TEST_SEED = 2026


async def test_the_soak_keeps_every_invariant(make_test_app, config, tmp_path, capsys):
    seed = int(os.environ.get("SEED") or MAKE_TEST_SEED)
    app = make_test_app(**soak_settings(write_calibration(config, tmp_path / "calibration.toml")))
    async with app.run_test(size=APP_SIZE) as pilot:
        with capsys.disabled():  # the seed shows even under -q, and before a failure
            report = await soak(app, pilot, ACTIONS, seed, say=lambda line: print(f"\n[soak] {line}"))
    assert report.actions == ACTIONS
    assert sum(report.counters.values()) == ACTIONS
