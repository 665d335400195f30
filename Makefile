# paper-repro: `make figures` regenerates every figure, `make test` runs the tests and nbval.
# Both create the virtual environment (.venv, python3 -m venv) and install the package when it
# is missing or older than pyproject.toml.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

SIZE    ?= 128
SAMPLES := paper paper_laptop mix pynchon eco crumpled tile bluebook brushed towel satin plastic copper layered

# the small workspace of make test's notebooks: paper_repro.figures.notebooks.NBVAL_ENV under this directory
# (tests/test_packaging.py keeps the two equal). Absolute, since nbval's kernels run in notebooks/.
NBVAL_ENV := PAPER_REPRO_SIZE=32 PAPER_REPRO_DATA=$(CURDIR)/build/nbval/data PAPER_REPRO_RESULTS=$(CURDIR)/build/nbval/results PAPER_REPRO_FIGURES=$(CURDIR)/build/nbval/figures

.PHONY: help install test test-fast figures notebooks lab data bench accuracy clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*##' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-10s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)  ## create .venv and install the package with its test extras

# pytest and nbval in PYTEST_WORKERS processes (pytest-xdist), each test file (each notebook) in one
PYTEST_WORKERS ?= 2
XDIST := -n $(PYTEST_WORKERS) --dist loadfile

test: $(STAMP)  ## pytest (tests/), then nbval over every notebook on small data it builds in build/nbval
	$(BIN)/python -m pytest $(XDIST) tests
	$(NBVAL_ENV) $(BIN)/python -m paper_repro.pipeline
	$(NBVAL_ENV) $(BIN)/python -m pytest $(XDIST) --nbval --nbval-current-env --nbval-sanitize-with notebooks/sanitize.cfg -p no:cacheprovider notebooks

test-fast: $(STAMP)  ## the unit tests only
	$(BIN)/python -m pytest -x -q tests

figures: $(STAMP)  ## simulate, calibrate, fit and render at SIZE (default 128), then run every notebook, writing figures/
	PAPER_REPRO_SIZE=$(SIZE) $(BIN)/python -m paper_repro.pipeline
	PAPER_REPRO_SIZE=$(SIZE) $(BIN)/python -m paper_repro.figures.notebooks

notebooks: $(STAMP)  ## refresh the outputs nbval compares (notebooks/*.ipynb, run on the small workspace)
	$(NBVAL_ENV) $(BIN)/python -m paper_repro.pipeline
	$(BIN)/python -m paper_repro.figures.notebooks --reference

# extra options for make lab (e.g. LAB_ARGS="--no-browser --port 8899"); as root (containers), Jupyter
# refuses to start without --allow-root
LAB_ARGS ?=
lab: $(STAMP)  ## open JupyterLab on the notebooks
	$(BIN)/jupyter lab notebooks $(if $(filter 0,$(shell id -u)),--allow-root) $(LAB_ARGS)

data: $(STAMP)  ## simulate every sample into data/NAME_$(SIZE).zarr (existing stores are kept)
	@mkdir -p data
	@for s in $(SAMPLES); do \
	  if [ -d data/$${s}_$(SIZE).zarr ]; then echo "data/$${s}_$(SIZE).zarr exists"; \
	  else $(BIN)/paper-repro simulate $$s --size $(SIZE) --out data/$${s}_$(SIZE).zarr || exit 1; fi; \
	done
	$(BIN)/paper-repro data verify --size $(SIZE)

bench: $(STAMP)  ## benchmarks, report in figures/benchmark.json
	$(BIN)/python -m paper_repro.bench --out figures/benchmark.json

accuracy: $(STAMP)  ## the accuracy table at 256 (the six datasets and four materials outside the model's family, fitted and scored with their floors), figures/accuracy_256.json
	$(BIN)/python -m paper_repro.accuracy --size 256 --out figures/accuracy_256.json

clean:  ## remove generated figures, fits, caches and the virtual environment (data/ is kept)
	rm -f figures/*.png figures/*.pdf
	rm -rf figures/notebooks results
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
