"""Train the spatial-action-map Double DQN (`python -m herd.train +experiment=sam env=small_empty`).

The run folder (runs/<name>/<overrides>) is deterministic, so running the same command again resumes
from its last checkpoint; at the end the greedy policy of `last` is evaluated on `eval.layouts` (`eval/`),
and so is `checkpoints/best` (`eval_best/`), the best periodic evaluation, on the same test seeds.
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


def log_eval(logger, summary: dict, step: int, prefix: str = "eval") -> None:
    """<prefix>/<policy>/<layout>/<metric>_mean|std scalars (boxes, distance, steps, reward) for the loggers."""
    if logger is None:
        return
    for policy, layouts in summary.items():
        for layout, stats in layouts.items():
            for key, value in stats.items():
                logger.log_scalar(f"{prefix}/{policy}/{layout}/{key}", float(value), step=step)


def train(cfg: DictConfig, run_dir: Path) -> dict:
    """Train (or resume) in `run_dir`, then evaluate `last` and `best`; what `main` does without Hydra."""
    from herd.training.dqn_trainer import DQNTrainer

    with DQNTrainer(cfg, run_dir) as trainer:  # its one logger also logs the evaluations, and is closed
        return _train_and_evaluate(trainer, cfg, run_dir)


def _train_and_evaluate(trainer, cfg: DictConfig, run_dir: Path) -> dict:
    from herd.evaluate import evaluate
    from herd.evaluation.episodes import table
    from herd.training.checkpoint import Checkpointer

    if trainer.resumed_from is not None:
        print(f"resuming from {trainer.resumed_from} (step {trainer.frames})")
    result = trainer.run()
    print(json.dumps(result))
    ev = cfg.eval
    if result["finished"] and ev.episodes > 0:  # this run's eval options, not the checkpoint's
        layouts = [str(layout) for layout in ev.layouts]
        summary = evaluate(run_dir, layouts, ev.episodes, ev.seed, tuple(ev.get("baselines", [])), videos=ev.videos)
        print(f"test episodes (eval.seed={ev.seed}), last checkpoint (step {result['frames']}):")
        print(table(summary))
        log_eval(trainer.logger, summary, step=result["frames"])
        result["eval"] = summary
        best = Checkpointer(run_dir / "checkpoints").best()
        if best is not None:  # baselines are left out: their episodes are the ones in the table above
            step = json.loads((best / "score.json").read_text())["step"]
            summary = evaluate(best, layouts, ev.episodes, ev.seed, out_dir=run_dir / "eval_best", videos=ev.videos)
            print(f"test episodes (eval.seed={ev.seed}), best checkpoint (step {step}, picked on trainer.eval_seed):")
            print(table(summary))
            log_eval(trainer.logger, summary, step=result["frames"], prefix="eval_best")
            result["eval_best"] = summary
    return result


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> dict:
    return train(cfg, Path(HydraConfig.get().runtime.output_dir))


if __name__ == "__main__":
    main()
