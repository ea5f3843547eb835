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

.PHONY: run demo test lint format bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	# the CPU wheel first and pinned exactly, so nothing can pull a CUDA build
	$(PIP) torch==2.13.0 2>&1 | $(FILTER)
	$(BIN)/python -c "import torch; assert torch.__version__.startswith('2.13.0'), torch.__version__"
	$(PIP) -e . 2>&1 | $(FILTER)
	$(BIN)/python -c "import herd, torchrl, pymunk"
	touch $@

$(DEVSTAMP): $(STAMP)
	$(PIP) -e '.[dev,sweep,tensorboard,teleop]' 2>&1 | $(FILTER)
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

clean:
	rm -rf $(VENV) outputs multirun .pytest_cache
