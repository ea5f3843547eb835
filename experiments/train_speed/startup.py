"""What starting the overlapped collector's learner process costs: a tiny 40-step SAM run, each mode twice.

    .venv/bin/python experiments/train_speed/startup.py     # prints "<mode> <seconds>" per run

Why: run.collector=auto keeps runs under 1,000 steps synchronous (herd/training/collector_choice.py).
"""

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "training"))
from conftest import TINY_RUN, compose_config  # noqa: E402  (the tests' tiny run, composed as herd.train does)

from herd.training.dqn_trainer import DQNTrainer  # noqa: E402

if __name__ == "__main__":  # the learner is spawned: this module is imported again there
    for mode in ("sync", "overlap", "sync", "overlap"):
        steps = ("trainer.total_steps=40", "trainer.learning_starts=8", "run.threads=1")
        cfg = compose_config(*TINY_RUN, f"run.collector={mode}", *steps)
        with tempfile.TemporaryDirectory() as run_dir:
            start = time.perf_counter()
            DQNTrainer(cfg, run_dir).run()
            print(mode, round(time.perf_counter() - start, 2), flush=True)
