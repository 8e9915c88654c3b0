# Each user-facing target builds .venv from nothing when needed, so on a fresh
# machine `make demo` or `make test` is the only command to type.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
EXTRAS := test,c3d,lasa,bench,robot,viewer,dask
STAMP  := $(VENV)/.installed
# Extra pytest options for the test targets, e.g. `make test PYTEST_ARGS=--durations=15`.
PYTEST_ARGS ?=
LINTED := src tests benchmarks docs examples

.PHONY: demo test test-fast test-numpy lint bench docs docs-test results speed-results parallel-results clean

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

# The manual, from nothing: the same .venv with the docs extra (the other extras are not
# needed to build it); warnings are errors.
DOCS_STAMP := $(VENV)/.installed-docs
$(DOCS_STAMP): pyproject.toml Makefile
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[docs]"
	touch $@

docs: $(DOCS_STAMP)
	$(BIN)/python -m sphinx -b html -W --keep-going -q docs docs/_build/html

# The built pages in headless Chromium (after `make docs`), and the docs' own checks.
docs-test: $(STAMP)
	$(BIN)/python -m pytest -q $(PYTEST_ARGS) tests/test_docs.py tests/test_docs_browser.py

# Run the benchmarks again and refresh the JSON under docs/results/ and the tables made
# from it. Neither capture of people is bundled: POINTING_DATA names the pointing
# capture's folder (the one holding raw_data/), GRASP_DATA the reach-to-grasp one's (the
# folder holding dataset/); each benchmark is skipped, with a message, while its folder
# is unset or absent (the grasp one uses every participant folder it finds: the recorded
# run had P1-P5 only). The recorded commands name the folder DIR.
POINTING_DATA ?=
GRASP_DATA    ?=
RESULTS_TMP   := results/docs
results: $(STAMP)
	$(BIN)/phmm reproduce --out $(RESULTS_TMP)/reproduce --no-progress
	$(BIN)/python docs/results_tables.py record reproduce $(RESULTS_TMP)/reproduce/results.json \
		--command "phmm reproduce"
	$(BIN)/phmm benchmark lasa --out $(RESULTS_TMP)/lasa --no-progress
	$(BIN)/python docs/results_tables.py record lasa $(RESULTS_TMP)/lasa/results.json \
		--command "phmm benchmark lasa"
	@if [ -z "$(POINTING_DATA)" ] || [ ! -d "$(POINTING_DATA)" ]; then \
		echo "skipping the pointing benchmark: set POINTING_DATA to the pointing capture's folder"; \
	else \
		$(BIN)/phmm benchmark pointing --data $(POINTING_DATA) --out $(RESULTS_TMP)/pointing \
			--no-progress && \
		$(BIN)/python docs/results_tables.py record pointing \
			$(RESULTS_TMP)/pointing/results.json --command "phmm benchmark pointing --data DIR" && \
		$(BIN)/phmm benchmark pointing --data $(POINTING_DATA) --protocol thesis \
			--out $(RESULTS_TMP)/pointing-thesis --no-progress && \
		$(BIN)/python docs/results_tables.py record pointing-thesis \
			$(RESULTS_TMP)/pointing-thesis/results.json \
			--command "phmm benchmark pointing --data DIR --protocol thesis"; \
	fi
	@if [ -z "$(GRASP_DATA)" ] || [ ! -d "$(GRASP_DATA)" ]; then \
		echo "skipping the grasp benchmark: set GRASP_DATA to the reach-to-grasp capture's folder"; \
	else \
		$(BIN)/phmm benchmark grasp --data $(GRASP_DATA) --out $(RESULTS_TMP)/grasp && \
		$(BIN)/phmm benchmark grasp --data $(GRASP_DATA) --protocol mixed \
			--out $(RESULTS_TMP)/grasp-mixed && \
		$(BIN)/python docs/results_tables.py record grasp $(RESULTS_TMP)/grasp/results.json \
			--command "phmm benchmark grasp --data DIR" \
			--attach mixed_run $(RESULTS_TMP)/grasp-mixed/results.json \
			"phmm benchmark grasp --data DIR --protocol mixed"; \
	fi
	$(BIN)/phmm robot-demo --out $(RESULTS_TMP)/robot
	$(BIN)/python docs/results_tables.py record robot $(RESULTS_TMP)/robot/results.json \
		--command "phmm robot-demo"
	$(BIN)/python docs/results_tables.py write

# The speed scripts' figures on docs/benchmarks/speed.md: each script's full run writes
# its JSON (--out), recorded as docs/results/speed-NAME.json, then the tables are rewritten.
# The figures are of the machine that runs it; about ten minutes on two cores.
SPEED_BENCHMARKS := hmm parametric synthesis recognition dtw
speed-results: $(STAMP)
	set -e; for name in $(SPEED_BENCHMARKS); do \
		$(BIN)/python benchmarks/bench_$$name.py --out $(RESULTS_TMP)/speed/$$name.json; \
		$(BIN)/python docs/results_tables.py record speed-$$name $(RESULTS_TMP)/speed/$$name.json \
			--command "python benchmarks/bench_$$name.py"; \
	done
	$(BIN)/python docs/results_tables.py write

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_hmm.py

# The parallel page's tables: bench_parallel.py on this machine (about 10 minutes).
parallel-results: $(STAMP)
	$(BIN)/python benchmarks/bench_parallel.py --out $(RESULTS_TMP)/speed/parallel.json
	$(BIN)/python docs/results_tables.py record speed-parallel $(RESULTS_TMP)/speed/parallel.json \
		--command "python benchmarks/bench_parallel.py"
	$(BIN)/python docs/results_tables.py write

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache .hypothesis docs/_build docs/api docs/auto_examples
