"""Helpers shared by the trainer tests: compose the Hydra config, read the CSV logger's scalars."""

from pathlib import Path

import pytest

CONF = str(Path(__file__).resolve().parents[2] / "conf")

# A tiny SAM run on small_empty: a small lite network, short episodes (4 steps without a delivery end
# one), a buffer larger than the run, no evaluation; every step logged to CSV. The synchronous loop, not
# run.collector=auto's choice by core count and run length: a test must not depend on the machine's cores
# (the overlapped loop's tests ask for it).
TINY_RUN = (
    "+experiment=sam",
    "run.collector=sync",
    "env=small_empty",
    "env.inactivity_cutoff=4",
    "qnet.kwargs.widths=[8,8,8]",
    "qnet.kwargs.blocks=[0,0,0]",
    "trainer.batch_size=4",
    "trainer.buffer_size=64",
    "run.log_every=1",
    "run.eval_every=0",
    "run.progress_bar=false",
    "eval.episodes=0",
    "logger=csv",
)


def compose_config(*overrides: str):
    """conf/config.yaml composed with `overrides`, as `python -m herd.train` would."""
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("config", overrides=list(overrides))


def _logged_scalar(run_dir: Path, name: str) -> list[tuple[int, float]]:
    """(step, value) rows of one CSV scalar, in the order written (a resumed run appends)."""
    (path,) = (Path(run_dir) / "logs").rglob(f"scalars/{name}.csv")
    return [(int(step), float(value)) for step, value in (line.split(",") for line in path.read_text().split())]


@pytest.fixture(scope="session")
def tiny_config():
    """compose(*overrides): the TINY_RUN config with more overrides."""
    return lambda *overrides: compose_config(*TINY_RUN, *overrides)


@pytest.fixture(scope="session")
def logged_scalar():
    """logged_scalar(run_dir, name): (step, value) rows of one CSV scalar."""
    return _logged_scalar
