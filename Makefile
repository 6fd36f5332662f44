# impactsim: the Makefile creates the virtual environment on first use and installs everything.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-$(shell cksum < pyproject.toml | cut -d' ' -f1)
SPEED  ?= medium
JOINT  ?= bolted
JOBS   ?= 2

.PHONY: venv fmus test lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip==24.3.1
	$(BIN)/python -m pip install -q -e '.[dev]'
	rm -f $(VENV)/.installed-*
	touch $@

venv: $(STAMP)

fmus: $(STAMP)
	$(BIN)/impactsim fmus --jobs $(JOBS)

test: fmus
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -q -n $(JOBS) tests --ignore=tests/runtime
	# serial: error-path tests of the runtime crashed inside xdist workers (issue #2, open)
	$(BIN)/python -m pytest -q tests/runtime

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

bench: fmus
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf fmus/*.fmu fmus/.build build results
