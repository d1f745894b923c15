# Set-up is two commands: `make demo` and `make test`. Both build .venv themselves, as does `make docs`.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv demo test test-restricted docs lint format bench clean system-deps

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

# Style (ruff), types (mypy, configured in pyproject.toml [tool.mypy]) and the import layers
# (import-linter, [tool.importlinter]); tests/test_lint.py shows the last two fail on a violation.
lint: venv
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy
	$(BIN)/lint-imports

format: venv
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

# The numerical tests once more with the host's vector code restricted: NumPy's AVX-512 loops off
# (those of the dispatch list this CPU has) and numba compiling for a generic x86-64. No test may
# depend on the last bit of a libm function (DEVELOPING.md, "Hosts"); this run shows it on the host.
NUMERICS := tests/test_engine.py tests/test_exit_problem.py tests/test_numerical_exit.py \
	tests/test_domains.py tests/test_navigation.py tests/test_conditions.py tests/test_certificate.py \
	tests/test_geometry.py
AVX512 = $(shell $(BIN)/python -c 'from numpy._core._multiarray_umath import __cpu_features__ as f; \
	print(" ".join(k for k in ("X86_V4", "AVX512_ICL", "AVX512_SPR") if f.get(k)))')

RESTRICTED = NPY_DISABLE_CPU_FEATURES="$(AVX512)" NUMBA_CPU_NAME=generic

# The suite runs on every core (pytest-xdist; a test module stays on one worker, so its
# module-scoped fixtures are built once). JOBS=1 runs it in one process.
JOBS ?= auto
XDIST = $(if $(filter 1,$(JOBS)),,-n $(JOBS) --dist loadfile)

test: venv system-deps lint
	$(BIN)/python -m pytest -q $(XDIST)
	$(RESTRICTED) $(BIN)/python -m pytest -q $(XDIST) $(NUMERICS)

test-restricted: venv
	$(RESTRICTED) $(BIN)/python -m pytest -q $(XDIST) $(NUMERICS)

# Sphinx site into docs/_build/html, warnings as errors; the notebooks run at the small size (cached).
docs: venv
	$(BIN)/python -m sphinx -W --keep-going -b html docs docs/_build/html
	@echo "open docs/_build/html/index.html"

bench: venv
	$(BIN)/srhc bench --full --json out/bench/bench.json --markdown out/bench/bench.md

clean:
	rm -rf $(VENV) out build *.egg-info docs/_build docs/api docs/notebooks
