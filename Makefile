# The two commands of the README, each doing its own set-up on a fresh machine:
#   make reproduce   creates .venv, installs ringnav, runs `ringnav reproduce --out results`
#   make test        creates .venv, installs ringnav with its test extras, lints, type-checks, tests
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
OUT    ?= results
# Extras installed for `make test`: every optional part is tested in CI.
TEST_EXTRAS ?= dev,fast,sweep,ros,ros2,live,physics,explore,browser,envs,learn
# The explorer's browser tests drive this Chromium (Debian package `chromium`);
# under `make test` they fail, not skip, when it is missing.
CHROMIUM ?= chromium

.PHONY: reproduce test test-core lint typecheck install install-test chromium clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# The reproduction needs the MuJoCo replica of the paper's robot (Section 6).
RUN_EXTRAS ?= physics

# An install is done once: its stamp, named after its extras, is newer than pyproject.toml.
# Other extras (RUN_EXTRAS=..., TEST_EXTRAS=...) or a changed pyproject.toml install again;
# the test install also stands for the run install when it holds the run extras.
comma := ,
extras = $(subst $(comma),-,$(1))
STAMP_RUN  := $(VENV)/.stamp-run-$(call extras,$(RUN_EXTRAS))
STAMP_TEST := $(VENV)/.stamp-test-$(call extras,$(TEST_EXTRAS))
RUN_IN_TEST := $(if $(filter-out $(subst $(comma), ,$(TEST_EXTRAS)),$(subst $(comma), ,$(RUN_EXTRAS))),,yes)

$(STAMP_RUN): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[$(RUN_EXTRAS)]"
	touch $@

$(STAMP_TEST): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[$(TEST_EXTRAS)]"
	touch $@ $(if $(RUN_IN_TEST),$(STAMP_RUN))

# Headless Chromium for the browser tests: installed with apt-get when run as root.
chromium:
	@if command -v $(CHROMIUM) >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null \
			&& command -v $(CHROMIUM) >/dev/null \
			|| { echo "make: apt-get did not install Chromium ('$(CHROMIUM)' not found)" >&2; exit 1; }; \
	else \
		echo "make: the browser tests need Chromium: install the Debian package 'chromium'" \
			"(sudo apt-get install chromium) or set CHROMIUM=/path/to/chromium" >&2; exit 1; \
	fi

install: $(STAMP_RUN)
install-test: $(STAMP_TEST) chromium

reproduce: install
	$(BIN)/ringnav reproduce --out $(OUT)

lint: install-test
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks

typecheck: install-test
	$(BIN)/mypy

# pytest runs in two passes: every test on PYTEST_WORKERS pytest-xdist workers (0: in one
# process), a test file's tests on one worker, then the tests marked `serial` alone
# (tests/conftest.py: the ROS 2 nodes in real time, the browser, servers in subprocesses).
PYTEST_WORKERS ?= 2
PARALLEL := -n $(PYTEST_WORKERS) --dist loadfile -m "not serial"

test: lint typecheck
	MPLBACKEND=Agg RINGNAV_BROWSER_TESTS=required RINGNAV_CHROMIUM="$$(command -v $(CHROMIUM))" \
		$(BIN)/python -m pytest -q $(PARALLEL)
	MPLBACKEND=Agg RINGNAV_BROWSER_TESTS=required RINGNAV_CHROMIUM="$$(command -v $(CHROMIUM))" \
		$(BIN)/python -m pytest -q -m serial
	$(MAKE) --no-print-directory test-core

# The test files that use an optional extra or the CLI, run again with every extra hidden
# from interpreter start-up (tests/core_only/sitecustomize.py), as in a core-only install:
# a test that needs an extra must skip, every other one must pass (docs/RELIABILITY.md).
# Left out to keep it near 2 minutes: test_batch_engine.py, whose numba cases are skipped by
# the same has_numba() mark as test_batch_kernels.py and whose other cases run in every CI run.
CORE_SKIP ?= tests/batch/test_batch_engine.py
CORE_TESTS ?= $(filter-out $(CORE_SKIP),$(shell grep -rlE 'importorskip|find_spec|has_numba|MissingExtra|ringnav\.cli|"ringnav"|exp6|exp7|mujoco' tests --include='test_*.py' | sort))

# The serial pass first here (with the extras hidden its tests skip), so that the last line
# of `make test` counts tests that ran.
test-core: install-test
	RINGNAV_HIDE_EXTRAS=all PYTHONPATH=tests/core_only MPLBACKEND=Agg \
		$(BIN)/python -m pytest -q -p no:cacheprovider -m serial $(CORE_TESTS)
	RINGNAV_HIDE_EXTRAS=all PYTHONPATH=tests/core_only MPLBACKEND=Agg \
		$(BIN)/python -m pytest -q -p no:cacheprovider $(PARALLEL) $(CORE_TESTS)

clean:
	rm -rf $(VENV) $(OUT)
