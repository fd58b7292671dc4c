# The two commands of the README's contract: `make demo` and `make test` (lint, types and every test: what CI
# runs, also as `make check`); `make test-fast` leaves out the tests marked slow.
# Each creates .venv when missing and installs the package into it.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DEVSTAMP := $(VENV)/.installed-dev

.PHONY: demo test test-fast lint types check install clean browser

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# The package's bytecode is compiled once here: where PYTHONDONTWRITEBYTECODE is set (containers, CI) Python
# would otherwise compile its sources again at every start.
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	$(BIN)/python -m compileall -q src >/dev/null
	touch $@

# The tests, the robot (MuJoCo), dask, and the linters.
$(DEVSTAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	$(BIN)/python -m compileall -q src >/dev/null
	touch $@ $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/jigsolve demo --out demo

test: lint types browser
	$(BIN)/python -m pytest -q

test-fast: $(DEVSTAMP)
	$(BIN)/python -m pytest -q -m "not slow"

lint: $(DEVSTAMP)
	$(BIN)/ruff check src tests benchmarks

types: $(DEVSTAMP)
	$(BIN)/mypy src/jigsolve

check: test

# The guide's browser test drives Debian's chromium and chromium-driver: installed when missing where this runs as
# root with apt-get (CI); elsewhere the test is skipped and says why.
browser:
	@command -v chromedriver >/dev/null 2>&1 || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 && \
	  echo "make: installing chromium and chromium-driver for the browser test" && \
	  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver; } \
	  >/dev/null 2>&1; } || \
	  echo "make: chromium-driver is missing and could not be installed: the browser test will be skipped"

clean:
	rm -rf demo bench-out test-output .pytest_cache
