# Set-up is two commands: `make demo` and `make test`. Both build .venv themselves.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv demo test lint format bench clean system-deps

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# Debian packages for rendering the diagram (graphviz) and the HTML replay test (chromium).
system-deps:
	@bash scripts/system_deps.sh

demo: venv system-deps
	$(BIN)/srhc run paper_fig2 --seed 0 --out out/demo --summary

lint: venv
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: venv
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

test: venv system-deps lint
	$(BIN)/python -m pytest -q

bench: venv
	$(BIN)/srhc bench --full --json out/bench/bench.json --markdown out/bench/bench.md

clean:
	rm -rf $(VENV) out build *.egg-info
