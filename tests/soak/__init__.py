"""Issue 26's long-session soak: a seeded random sequence of lab actions on the real app.

`driver.py` runs it (the actions in `actions.py`, the invariants after each in `checks.py`);
`test_soak.py` is the short run in `make test`; `python -m tests.soak` is the long one
(`make soak`, `ACTIONS=10000 SEED=N`).
"""
