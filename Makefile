# Each user-facing target builds .venv from nothing when needed, so on a fresh
# machine `make demo` or `make test` is the only command to type.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
EXTRAS := test,c3d,lasa,bench,robot,viewer,dask
STAMP  := $(VENV)/.installed
# Extra pytest options for the test targets, e.g. `make test PYTEST_ARGS=--durations=15`.
PYTEST_ARGS ?=
LINTED := src tests benchmarks docs

.PHONY: demo test test-fast test-numpy lint bench clean

$(STAMP): pyproject.toml Makefile
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[$(EXTRAS)]"
	touch $@

demo: $(STAMP)
	$(BIN)/phmm demo --out results/demo

test: $(STAMP)
	$(BIN)/python -m pytest -q $(PYTEST_ARGS)

# Everything but the tests marked slow (whole experiments, full-size models):
# under two minutes on two cores, for a check while working.
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow" $(PYTEST_ARGS)

# The core again on the pure-NumPy kernels (as where numba is unavailable).
test-numpy: $(STAMP)
	PARAMETRIC_HMM_BACKEND=numpy $(BIN)/python -m pytest -q $(PYTEST_ARGS) tests/test_kernels.py \
		tests/test_hmm.py tests/test_grid.py tests/test_parametric.py tests/test_evaluation.py

lint: $(STAMP)
	$(BIN)/ruff check $(LINTED)
	$(BIN)/ruff format --check $(LINTED)

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_hmm.py

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache .hypothesis
