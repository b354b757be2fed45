# The two entry points: `make paper` (main job) and `make test`.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# small dense eigenproblems on 2 cores: threaded BLAS only adds contention
export OPENBLAS_NUM_THREADS ?= 1

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e ".[agents,logging,figures,sweep,opensees,dev]"
	touch $(STAMP)

venv: $(STAMP)

paper: $(STAMP)
	$(BIN)/limenv paper

# 2 workers, each test file on one worker (its module fixtures built once); the kernels are
# compiled before the workers start (tests/conftest.py, tests/warm_kernels.py)
TEST_WORKERS ?= 2
test: $(STAMP)
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile

lint: $(STAMP)
	$(BIN)/ruff check limenv agents benchmarks tests

bench: $(STAMP)
	$(BIN)/python -m benchmarks.bench_solver
	$(BIN)/python -m benchmarks.bench_env
	$(BIN)/python -m benchmarks.bench_sweep
	$(BIN)/python -m benchmarks.bench_logging

.PHONY: venv paper test lint bench
