# arcstudy: `make` lists the targets. Everything runs in .venv, made by `make setup` from
# pyproject.toml (again whenever pyproject.toml changes).

PYTHON  ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.stamp
WORKERS ?= 2
OUT     ?= out
CONFIG  ?=

PAPER_CONFIGS := $(wildcard configs/paper/*.yaml)
PAPER_OUT     ?= out/paper
PAPER_RESULTS := $(patsubst configs/paper/%.yaml,$(PAPER_OUT)/%,$(PAPER_CONFIGS))

.DEFAULT_GOAL := help
.PHONY: help setup test report sweep docs bench clean distclean

help: ## list the targets
	@awk 'BEGIN {FS = ":.*## "} /^[a-zA-Z_-]+:.*## / {printf "  make %-10s %s\n", $$1, $$2}' $(MAKEFILE_LIST)

setup: $(STAMP) ## create .venv and install arcstudy with its dev extras (only when needed)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev]'
	touch $@

test: $(STAMP) ## run the test suite
	$(BIN)/python -m pytest -q

# A sweep exits 1 when some points have a physical outcome other than "ok": those are results,
# reported. It exits 3 when some point raised (a bug) and 2 on a bad config: both stop here.
report: $(STAMP) ## run the paper sweeps into out/paper/ and build reports/index.html
	$(BIN)/python -c "from arcstudy.analysis.passive import warm_up; warm_up()"  # the passive walker's kernels too
	$(BIN)/arcstudy sweep $(PAPER_CONFIGS) --out $(PAPER_OUT) --workers $(WORKERS) || test $$? -eq 1
	$(BIN)/arcstudy report $(PAPER_RESULTS) --html reports/index.html --bench reports/bench.json

sweep: $(STAMP) ## run one config: make sweep CONFIG=configs/examples/heavy-torso.yaml [OUT=out] [WORKERS=2]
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
	rm -rf out reports/*.html .pytest_cache .hypothesis build
	find . -path ./$(VENV) -prune -o -type d \( -name __pycache__ -o -name '*.egg-info' \) -print | xargs rm -rf

distclean: clean ## clean, and remove .venv too
	rm -rf $(VENV)
