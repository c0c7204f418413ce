# The one entry point: `make demo` and `make test` set up .venv themselves on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-all bench lint format schemas clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	# torch first and pinned, so pip takes the CPU wheel and nothing pulls a CUDA build
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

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
