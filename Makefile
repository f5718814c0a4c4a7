# vortexfiber: every target sets itself up (Debian packages, .venv, the package) and then runs.
SHELL := /bin/bash
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.stamp-install
OUT ?= out

.PHONY: run test lint typecheck validate bench setup clean

setup: $(STAMP)

# python3 -m venv needs Debian's python3-venv on a plain Debian python; install it when missing.
$(BIN)/python:
	@if ! $(PY) -c 'import ensurepip, venv' >/dev/null 2>&1; then \
	  echo "installing Debian package python3-venv"; \
	  (apt-get update -qq && apt-get install -y -qq python3-venv) || \
	  (sudo apt-get update -qq && sudo apt-get install -y -qq python3-venv); \
	fi
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q -e '.[test]'
	@touch $(STAMP)

run: $(STAMP)
	$(BIN)/vortexfiber run -o $(OUT)

test: $(STAMP) lint typecheck
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: $(STAMP)
	$(BIN)/mypy

validate: $(STAMP)
	$(BIN)/vortexfiber validate

bench: $(STAMP)
	$(BIN)/python -m pip install -q -e '.[test,bench]'
	$(BIN)/python benchmarks/bench_statics.py

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache .mypy_cache .ruff_cache
