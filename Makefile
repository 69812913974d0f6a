# One virtualenv for everything; each target sets it up on a fresh machine (only Python needed).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test test-fast bench clean

$(BIN)/sidplan: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

# The main job: the default design example (until `sidplan design` exists, a simulated F-16 maneuver).
demo: $(BIN)/sidplan
	$(BIN)/sidplan simulate --aircraft f16 --maneuver examples/lateral-baseline.toml --out demo/f16-lateral.csv

test: $(BIN)/sidplan
	$(BIN)/python -m pytest -q

test-fast: $(BIN)/sidplan
	$(BIN)/python -m pytest -q -m "not slow"

clean:
	rm -rf $(VENV) demo *.egg-info
