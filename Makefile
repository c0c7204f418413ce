# The one entry point: `make demo` and `make test` set up .venv themselves on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
#: Every package at the version the figures were made with, each checked by its sha256 (torch:
#: the CPU wheel, so nothing pulls a CUDA build); `make lock` re-resolves it from pyproject.toml.
LOCK := requirements.lock
LOCK_VENV := .venv-lock

.PHONY: demo test test-all bench lint format schemas lock golden clean

$(STAMP): pyproject.toml $(LOCK)
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet --require-hashes -r $(LOCK) || { \
		echo "*** $(LOCK) did not install here; falling back to pyproject.toml's ranges:" \
			"the figures may not reproduce on this environment" >&2; \
		$(BIN)/python -m pip install --quiet torch==2.13.0 '.[test]'; }
	$(BIN)/python -m pip install --quiet --no-deps -e .
	touch $(STAMP)

# pip-tools in a venv of its own, so the project's environment holds only what the lock names.
lock:
	test -x $(LOCK_VENV)/bin/python || $(PY) -m venv $(LOCK_VENV)
	$(LOCK_VENV)/bin/python -m pip install --quiet pip-tools
	$(LOCK_VENV)/bin/pip-compile --quiet --generate-hashes --extra test --strip-extras \
		--allow-unsafe --no-emit-index-url --no-emit-find-links -o $(LOCK) pyproject.toml

# The golden runs' bytes, learned here, into orchestrator/golden.json (commit it with the change).
golden: $(STAMP)
	$(BIN)/python -m orchestrator.golden --write

demo: $(STAMP)
	$(BIN)/visuomotor demo

test: $(STAMP)
	$(BIN)/python -m pytest -m "not slow" -q

test-all: $(STAMP)
	$(BIN)/python -m pytest -q

# The speed benchmarks; benchmarks/sketch_*.py take a run or seeds (see the README).
bench: $(STAMP)
	for b in bus flow sim_speed; do $(BIN)/python benchmarks/$$b.py || exit 1; done

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy schemas services sim orchestrator benchmarks tests

format: $(STAMP)
	$(BIN)/ruff format .

schemas: $(STAMP)
	$(BIN)/visuomotor schemas export docs/schemas

clean:
	rm -rf $(VENV) build *.egg-info
