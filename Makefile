# paper-repro: `make figures` regenerates every figure, `make test` runs the tests and nbval.
# Both create the virtual environment (.venv, python3 -m venv) and install the package when it
# is missing or older than pyproject.toml.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

SIZE    ?= 128
SAMPLES := paper mix pynchon eco crumpled tile bluebook brushed towel

.PHONY: help install test test-fast figures data bench clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*##' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-10s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)  ## create .venv and install the package with its test extras

test: $(STAMP)  ## pytest (tests/) and nbval over every notebook
	$(BIN)/python -m pytest tests
	$(BIN)/python -m pytest --nbval --nbval-current-env --nbval-sanitize-with notebooks/sanitize.cfg -p no:cacheprovider notebooks

test-fast: $(STAMP)  ## the unit tests only
	$(BIN)/python -m pytest -x -q tests

figures: $(STAMP)  ## execute every notebook in order, writing figures/ (PNG and PDF)
	$(BIN)/python -m paper_repro.notebooks

data: $(STAMP)  ## simulate every sample into data/NAME_$(SIZE).zarr (existing stores are kept)
	@mkdir -p data
	@for s in $(SAMPLES); do \
	  if [ -d data/$${s}_$(SIZE).zarr ]; then echo "data/$${s}_$(SIZE).zarr exists"; \
	  else $(BIN)/paper-repro simulate $$s --size $(SIZE) --out data/$${s}_$(SIZE).zarr || exit 1; fi; \
	done
	$(BIN)/paper-repro data verify --size $(SIZE)

bench: $(STAMP)  ## benchmarks, report in figures/benchmark.json
	$(BIN)/python -m paper_repro.bench --out figures/benchmark.json

clean:  ## remove generated figures, caches and the virtual environment
	rm -f figures/*.png figures/*.pdf
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
