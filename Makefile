# One virtualenv for everything; each target sets it up on a fresh machine (only Python needed).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test test-fast report-tools clean

$(BIN)/sidplan: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

# The main job: plan the default example's maneuver (F-16 lateral at 17.5 deg alpha) into demo/.
demo: $(BIN)/sidplan
	$(BIN)/sidplan design examples/f16-lateral.toml --out demo

# One BLAS thread: the suite's matrices are small, and threads made LAPACK calls 10x slower here.
# One test process per core (at most 4: a process holds up to 1 GB), a module's tests in one process
# so that a module's flights (its fixtures) are flown once.
test: $(BIN)/sidplan report-tools
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -n auto --maxprocesses=4 --dist loadscope

# `make test` runs every test, the reports' too: they render in headless Chromium and read the PDF with
# poppler, which pip cannot install. A Debian machine gets them from apt-get (as CI does); elsewhere it
# stops here rather than let those tests skip unseen.
report-tools:
	@have() { { command -v chromium || command -v chromium-browser; } >/dev/null && command -v pdftotext >/dev/null \
	  && command -v pdfinfo >/dev/null; }; \
	have || { command -v apt-get >/dev/null && apt-get update -qq \
	  && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium poppler-utils >/dev/null; } ; \
	have || { echo "make test needs Chromium and poppler for the report tests:" \
	  "apt-get install chromium poppler-utils (Debian), or run make test-fast, which skips what is missing"; exit 1; }

test-fast: $(BIN)/sidplan
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -n auto --maxprocesses=4 --dist loadscope -m "not slow"

clean:
	rm -rf $(VENV) demo *.egg-info
