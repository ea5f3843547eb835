"""Train the spatial-action-map Double DQN (`python -m herd.train +experiment=sam env=small_empty`).

The run folder (runs/<name>/<overrides>) is deterministic, so running the same command again resumes
from its last checkpoint; at the end the greedy policy is evaluated on `eval.layouts`.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

os.environ.setdefault("RL_LOGGING_LEVEL", "WARNING")
os.environ.setdefault("WANDB_SILENT", "true")


def log_eval(logger, summary: dict, step: int) -> None:
    """eval/<policy>/<layout>/<metric>_mean|std scalars (boxes, distance, steps, reward) for the loggers."""
    if logger is None:
        return
    for policy, layouts in summary.items():
        for layout, stats in layouts.items():
            for key, value in stats.items():
                logger.log_scalar(f"eval/{policy}/{layout}/{key}", float(value), step=step)


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> dict:
    from herd.evaluate import evaluate
    from herd.evaluation.episodes import table
    from herd.training.builders import build_logger
    from herd.training.dqn_trainer import DQNTrainer

    run_dir = Path(HydraConfig.get().runtime.output_dir)
    trainer = DQNTrainer(cfg, run_dir)
    if trainer.resumed_from is not None:
        print(f"resuming from {trainer.resumed_from} (step {trainer.frames})")
    result = trainer.run()
    print(json.dumps(result))
    ev = cfg.eval
    if result["finished"] and ev.episodes > 0:  # this run's eval options, not the checkpoint's
        layouts = [str(layout) for layout in ev.layouts]
        summary = evaluate(run_dir, layouts, ev.episodes, ev.seed, tuple(ev.get("baselines", [])), videos=ev.videos)
        print(table(summary))
        log_eval(build_logger(cfg, run_dir), summary, step=result["frames"])
        result["eval"] = summary
    return result


if __name__ == "__main__":
    main()
