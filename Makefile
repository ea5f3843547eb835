# Two commands do all the set-up on a fresh clone: `make run` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEVSTAMP := $(VENV)/.installed-dev
PIP := $(BIN)/pip install -q --disable-pip-version-check
# pipefail: a failed pip install fails make even though its output goes through a filter (and sed, unlike
# grep -v, succeeds when it has nothing left to print).
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -ec
FILTER := sed '/is ignored/d'

.PHONY: run demo test lint format bench clean clean-runs

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	# the CPU wheel first and pinned exactly, so nothing can pull a CUDA build; its version is read from its
	# metadata (torch imported before numpy warns), and torch imported, at that version, once numpy is in
	$(PIP) torch==2.13.0 2>&1 | $(FILTER)
	$(BIN)/python -c "from importlib.metadata import version; v = version('torch'); assert v.startswith('2.13.0'), v"
	$(PIP) -e . 2>&1 | $(FILTER)
	$(BIN)/python -c "import torch, herd, torchrl, pymunk; assert torch.__version__.startswith('2.13.0'), torch.__version__"
	touch $@

$(DEVSTAMP): $(STAMP)
	$(PIP) -e '.[dev,sweep,tensorboard,teleop,deploy]' 2>&1 | $(FILTER)
	$(BIN)/python -c "import pytest"
	touch $@

# The main job end to end (herd/quickstart.py): SAM high level, scripted demonstrations, the diffusion
# low level, HeRD fine-tuned with it in the loop, both evaluated on shared seeds, a table and a GIF each.
# lite networks, short schedules, small_empty; run it again to resume or skip what is done. One torch
# thread: the result then does not depend on the core count (experiments/determinism).
RUN_ARGS ?=

run: $(STAMP)
	$(BIN)/python -m herd.quickstart $(RUN_ARGS)

demo: $(STAMP)
	$(BIN)/python -m herd.demo

test: $(DEVSTAMP)
	$(BIN)/python -m pytest

lint: $(DEVSTAMP)
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

format: $(DEVSTAMP)
	$(BIN)/ruff format . && $(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/python -m herd.bench.env --layout small_empty --steps 300 --seed 0 --json

# Only what the other targets rebuild: the virtual environment, the package metadata and the tools' caches.
clean:
	rm -rf $(VENV) *.egg-info .pytest_cache .ruff_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +

# Where herd writes results: runs/ (training runs with their checkpoints and evaluations, the quick start,
# sweeps) and data/ (herd.collect's demonstrations). Lists them with their sizes and deletes them only with
# CONFIRM=1 (make clean-runs CONFIRM=1).
RESULTS := runs data
clean-runs:
	@found=$$(ls -d $(RESULTS) 2>/dev/null || true); \
	if [ -z "$$found" ]; then echo "no results to remove (none of: $(RESULTS))"; exit 0; fi; \
	du -sh $$found; \
	if [ "$(CONFIRM)" != 1 ]; then \
	  echo "nothing removed: these hold results (checkpoints, evaluations, demonstrations); to delete them: make clean-runs CONFIRM=1"; \
	  exit 0; \
	fi; \
	rm -rf $$found && echo "removed" $$found
