# The two entry points: `make paper` (main job) and `make test`.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e ".[agents,logging,figures,sweep,dev]"
	touch $(STAMP)

venv: $(STAMP)

paper: $(STAMP)
	$(BIN)/limenv paper

test: $(STAMP)
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check limenv agents benchmarks tests

bench: $(STAMP)
	$(BIN)/python -m benchmarks.run_all

.PHONY: venv paper test lint bench
