# The two commands of the README, each doing its own set-up on a fresh machine:
#   make reproduce   creates .venv, installs ringnav, runs `ringnav reproduce --out results`
#   make test        creates .venv, installs ringnav with its test extras, lints, type-checks, tests
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
OUT    ?= results
# Extras installed for `make test`: every optional part is tested in CI.
TEST_EXTRAS ?= dev,fast,sweep,ros,ros2,live,physics

.PHONY: reproduce test lint typecheck install install-test clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# The reproduction needs the MuJoCo replica of the paper's robot (Section 6).
RUN_EXTRAS ?= physics

$(VENV)/.stamp-run: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[$(RUN_EXTRAS)]"
	touch $@

$(VENV)/.stamp-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[$(TEST_EXTRAS)]"
	touch $@ $(VENV)/.stamp-run

install: $(VENV)/.stamp-run
install-test: $(VENV)/.stamp-test

reproduce: install
	$(BIN)/ringnav reproduce --out $(OUT)

lint: install-test
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks

typecheck: install-test
	$(BIN)/mypy

test: lint typecheck
	MPLBACKEND=Agg $(BIN)/python -m pytest -q

clean:
	rm -rf $(VENV) $(OUT)
