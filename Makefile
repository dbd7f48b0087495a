# morbench: the two set-up commands of the README.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: results results-peers test test-slow bench lint clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

## regenerate every table and figure under results/ (and the README headline table)
results: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/morbench results --out results

## the tests run on $(TEST_WORKERS) processes (pytest-xdist; `make test TEST_WORKERS=0` runs them in
## one), each with one BLAS thread; a test file stays on one worker, so its module fixtures are
## computed once
TEST_WORKERS ?= 2
PYTEST := OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MPLBACKEND=Agg $(PY) -m pytest \
	-n $(TEST_WORKERS) --dist loadfile

## run the test suite (and each benchmark once, untimed, so they cannot rot), in minutes
test: $(STAMP)
	$(PYTEST) tests benchmarks --benchmark-disable -q -m "not slow"

## the long tests (real-data loops, long Monte Carlo) that `make test` leaves out; CI runs both
test-slow: $(STAMP)
	$(PYTEST) tests benchmarks --benchmark-disable -q -m slow

## time every reducer on every case (pytest-benchmark), written to results/benchmarks.json
bench: $(STAMP)
	$(PY) -m pytest benchmarks --benchmark-only --benchmark-json=results/benchmarks.json -q
	$(PY) -m morbench.report.benchreport results/benchmarks.json results/benchmarks.md

lint: $(STAMP)
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV)

## the scale tables with pyMOR's peers (results/scale_pymor.*), in a second venv with the extra,
## and the SLICOT collection's tables (results/slicot.*; minutes, so not in `make results`)
results-peers: $(STAMP)
	test -f .venv-peers/.installed || { $(PYTHON) -m venv .venv-peers && \
	  .venv-peers/bin/python -m pip install --quiet --upgrade pip && \
	  .venv-peers/bin/python -m pip install --quiet -e '.[test,peers]' && touch .venv-peers/.installed; }
	OMP_NUM_THREADS=1 MPLBACKEND=Agg .venv-peers/bin/python -m morbench.studies.scale_results results
	OMP_NUM_THREADS=1 MPLBACKEND=Agg .venv-peers/bin/python -m morbench.report.slicot results
