# arcstudy: `make` lists the targets. Everything runs in .venv, made by `make setup` from
# pyproject.toml (again whenever pyproject.toml changes).

PYTHON  ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.stamp
WORKERS ?= 2
OUT     ?= out
# Test processes of `make test` / `make test-fast` (pytest-xdist; `auto`: one per core). 0 runs the
# suite in this process, as plain `pytest` does.
TEST_WORKERS ?= auto
CONFIG  ?=
ROBOT   ?=
# Extra options for the report's sweeps, e.g. SWEEP_ARGS=--force to recompute everything. A folder that
# holds another config's results (an edited config, a new option) is replaced (--replace) and says so.
SWEEP_ARGS ?=

# The report's studies: the paper's figures and tables, then the studies that go past the paper.
REPORT_CONFIGS := $(wildcard configs/paper/*.yaml) $(wildcard configs/beyond-paper/*.yaml)
RESULTS        ?= out/report

.DEFAULT_GOAL := help
.PHONY: help setup test test-fast lint report sweep docs bench clean distclean

help: ## list the targets
	@awk 'BEGIN {FS = ":.*## "} /^[a-zA-Z_-]+:.*## / {printf "  make %-10s %s\n", $$1, $$2}' $(MAKEFILE_LIST)

setup: $(STAMP) ## create .venv and install arcstudy with its dev extras (only when needed)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev]'
	touch $@

# One test file per worker process (--dist loadfile): a module's fixtures (a sweep, an optimisation
# shared by its tests) are computed once, not once per worker (D340).
PYTEST := $(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

test: $(STAMP) ## run the test suite [TEST_WORKERS=auto]
	$(PYTEST)

test-fast: $(STAMP) ## run the tests not marked slow (the development loop) [TEST_WORKERS=auto]
	$(PYTEST) -m "not slow"

lint: $(STAMP) ## check the code with ruff (rules in pyproject.toml)
	$(BIN)/ruff check .

# With ROBOT=robots/NAME.yaml every paper study runs for that robot into out/NAME/ -> reports/NAME.html.
ifeq ($(strip $(ROBOT)),)
REPORT_OUT  := $(RESULTS)
REPORT_HTML := reports/index.html
REPORT_ARGS := --bench reports/bench.json
ROBOT_ARGS  :=
else
ROBOT_NAME  := $(basename $(notdir $(ROBOT)))
REPORT_OUT  := out/$(ROBOT_NAME)
REPORT_HTML := reports/$(ROBOT_NAME).html
REPORT_ARGS :=
ROBOT_ARGS  := --robot $(ROBOT)
endif

# A sweep exits 1 when some points have a physical outcome other than "ok": those are results,
# reported. 2 (a bad config) and 3 (a point raised: a bug) stop the report.
# A sweep whose config, robot, code and libraries are unchanged is reused and leaves its manifest
# alone (D162); the page is then rebuilt only if a manifest, the package or bench.json is newer.
REPORT_DIRS      := $(foreach config,$(REPORT_CONFIGS),$(REPORT_OUT)/$(basename $(notdir $(config))))
REPORT_MANIFESTS := $(addsuffix /manifest.json,$(REPORT_DIRS))
REPORT_INPUTS    := $(shell find arcstudy -name '*.py' -o -name '*.html') $(filter reports/bench.json,$(REPORT_ARGS))

report: $(STAMP) ## run the report's sweeps (configs/paper, configs/beyond-paper) into out/report/ and build reports/index.html [ROBOT=robots/NAME.yaml] [SWEEP_ARGS=--force]
	$(BIN)/arcstudy sweep $(REPORT_CONFIGS) $(ROBOT_ARGS) --out $(REPORT_OUT) --workers $(WORKERS) --replace $(SWEEP_ARGS) || test $$? -eq 1
	@$(MAKE) --no-print-directory $(REPORT_HTML)

$(REPORT_HTML): $(REPORT_MANIFESTS) $(REPORT_INPUTS)
	$(BIN)/arcstudy report $(REPORT_DIRS) --html $(REPORT_HTML) $(REPORT_ARGS)

# written by the sweep above; a missing one is the report's error to name, not make's
$(REPORT_MANIFESTS): ;

sweep: $(STAMP) ## run one config: make sweep CONFIG=configs/examples/torso-mass-and-leg-length.yaml [OUT=out] [WORKERS=2]
	@test -n "$(CONFIG)" || { echo "usage: make sweep CONFIG=path/to/config.yaml [OUT=out] [WORKERS=2]"; exit 2; }
	$(BIN)/arcstudy sweep $(CONFIG) --out $(OUT) --workers $(WORKERS)

docs: $(STAMP) ## regenerate docs/config.md from the config models
	$(BIN)/arcstudy schema -o docs/config.md

bench: $(STAMP) ## run the benchmarks (python -m arcstudy.bench), once they exist
	@if $(BIN)/python -c "import importlib.util, sys; sys.exit(importlib.util.find_spec('arcstudy.bench') is None)"; then \
		$(BIN)/python -m arcstudy.bench; \
	else \
		echo "benchmarks are not written yet (no module arcstudy.bench)"; exit 1; \
	fi

clean: ## remove results, reports and caches (keeps .venv)
	rm -rf out reports/*.html .pytest_cache .hypothesis .ruff_cache build dist
	find . -path ./$(VENV) -prune -o -type d \( -name __pycache__ -o -name '*.egg-info' \) -print | xargs rm -rf

distclean: clean ## clean, and remove .venv too
	rm -rf $(VENV)
