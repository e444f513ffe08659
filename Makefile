# `make run` and `make test` bootstrap .venv themselves: nothing else to install.
# `make test`: lint, type-check (mypy, configured in pyproject.toml's [tool.mypy]), then one
# pytest run on both cores: the tests, the docstrings' worked examples, and each benchmark once
# (--benchmark-disable) so that they keep working.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP_RUN := $(VENV)/.installed-run
STAMP_DEV := $(VENV)/.installed-dev
STAMP_BENCH := $(VENV)/.installed-bench

.PHONY: run test test-repeat test-loaded bench soak lint clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP_RUN): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(STAMP_DEV): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@ $(STAMP_RUN)

$(STAMP_BENCH): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev,bench]'
	touch $@ $(STAMP_DEV) $(STAMP_RUN)

run: $(STAMP_RUN)
	$(BIN)/rhino-lab $(ARGS)

lint: $(STAMP_DEV)
	$(BIN)/ruff check .

test: $(STAMP_DEV)
	$(BIN)/ruff check .
	$(BIN)/mypy
	$(BIN)/python -m pytest -q -p no:cacheprovider -n 2 --dist worksteal --doctest-modules app rhino vision recordings tests --ignore=app/cli/__main__.py --benchmark-disable

# The flake finder: the functional tests RUNS times, each in a new random order; names every
# test whose verdict changed (tests/stress/repeat.py).
RUNS ?= 5
test-repeat: $(STAMP_DEV)
	$(BIN)/python tests/stress/repeat.py --runs $(RUNS) -n 2 tests/functional

# The whole `make test` on one core, then beside a CPU hog on every core.
test-loaded: $(STAMP_DEV)
	bash tests/stress/loaded.sh

bench: $(STAMP_BENCH)
	$(BIN)/python -m pytest -q tests/benchmarks --benchmark-only --benchmark-columns=min,median,mean,ops

# Issue 26: the long soak, seeded random lab actions on the app with every invariant checked
# after each (tests/soak); prints its seed and the rate. SEED=N reproduces a run exactly.
ACTIONS ?= 10000
soak: $(STAMP_DEV)
	$(BIN)/python -m tests.soak --actions $(ACTIONS) $(if $(SEED),--seed $(SEED))

clean:
	rm -rf $(VENV) build *.egg-info .mypy_cache
