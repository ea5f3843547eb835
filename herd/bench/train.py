"""Training throughput of the real Double DQN loop, with every millisecond of a step accounted for.

    python -m herd.bench.train +experiment=sam env=small_empty --steps 300 --json
    python -m herd.bench.train +experiment=herd policy.checkpoints.diffusion=DIR run.collector=overlap --json

Builds the trainer `python -m herd.train` would build for the same overrides (in a temporary run folder,
no logger, no periodic evaluation or checkpoint inside the window), runs `--warmup` uniform warm-up
steps and `--skip` learning steps untimed, then times `--steps` learning steps and prints one JSON line:
`env_steps_per_s`, `updates_per_s`, `step_ms` and the mean ms per env step of each part (herd.training.
step_profile): `update_ms` (Double DQN update), `act_ms` (Q forward + epsilon-greedy), `low_level_ms`
(routing + diffusion sample + feasibility), `world_ms` (physics, rewards, observation), `buffer_ms`
(extend + sample), `learner_wait_ms` (overlap: the loop waiting for the learner thread), `other_ms`
(the rest: collector and TensorDict plumbing, records, logging). The parts timed on the loop's thread add
up to `step_ms` by construction; `learner_side_ms` is what the learner process ran beside them.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from herd.bench.cli import print_record
from herd.io.threads import add_threads_option as add_threads_argument

CONF = Path(__file__).resolve().parents[2] / "conf"
EXAMPLES = """examples:
  python -m herd.bench.train +experiment=sam env=small_empty --steps 300
  python -m herd.bench.train +experiment=herd policy.checkpoints.diffusion=experiments/diffusion_paths/checkpoint_best
  python -m herd.bench.train +experiment=sam run.collector=overlap --threads 1"""


def compose(overrides: Sequence[str]):
    """conf/config.yaml composed with the overrides, as `python -m herd.train` would."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        return hydra_compose("config", overrides=list(overrides))


def bench(overrides: Sequence[str], steps: int = 200, warmup: int = 100, skip: int = 20, threads: int = 1) -> dict:
    """Run the trainer for warmup + skip + steps env steps; the record of the last `steps` (one env)."""
    from herd.training.dqn_trainer import DQNTrainer
    from herd.training.step_profile import StepProfile, attach, step_window

    if steps < 1 or warmup < 1 or skip < 0:
        raise ValueError(f"need steps >= 1, warmup >= 1 and skip >= 0; got {steps}, {warmup}, {skip}")
    fixed = [
        f"trainer.learning_starts={warmup}",
        f"trainer.total_steps={skip + steps}",
        f"run.threads={threads}",
        "run.num_envs=1",
        "run.eval_every=0",
        "run.progress_bar=false",
        f"run.checkpoint_every={10 * (warmup + skip + steps)}",
        "logger=none",
        "eval.episodes=0",
    ]
    cfg = compose([*overrides, *fixed])
    if str(cfg.trainer.name) != "dqn":
        raise ValueError(f"herd.bench.train times the Double DQN trainer; trainer.name={cfg.trainer.name}")
    cfg.trainer.batch_size = min(int(cfg.trainer.batch_size), warmup)  # a sample needs that many transitions
    if str(cfg.run.get("collector", "sync")) == "auto":  # the collector of a full-length run, not of this window
        from herd.training.collector_choice import AUTO_MIN_STEPS, choose_collector  # (the landed tree has no auto)

        cfg.run.collector = choose_collector("auto", AUTO_MIN_STEPS)
    profile = StepProfile()
    with tempfile.TemporaryDirectory(prefix="herd-bench-train-") as run_dir, DQNTrainer(cfg, run_dir) as trainer:
        counted: list[int] = []  # the update count where the window opens
        window = step_window(profile, warmup + skip, warmup + skip + steps)

        def on_step(frames: int) -> None:
            if frames == warmup + skip:
                counted.append(trainer.updates)
            window(frames)

        def on_env(env: object) -> None:
            attach(profile, trainer, env)

        if hasattr(trainer, "step_callbacks"):
            trainer.env_callbacks.append(on_env)
            trainer.step_callbacks.append(on_step)
        else:
            _hook_landed_loop(trainer, on_env, on_step)
        trainer.run()
        updates = trainer.updates - counted[0]
    record = profile.report(steps, updates)
    return {
        "bench": "train",
        "overrides": list(overrides),
        "experiment": str(cfg.name),
        "layout": str(cfg.env.layout),
        "collector": str(cfg.run.get("collector", "sync")),
        "threads": threads,
        "warmup": warmup,
        "skip": skip,
        **record,
    }


def _hook_landed_loop(trainer: object, on_env: Callable, on_step: Callable) -> None:
    """The landed loop (commit e3a6fb3, the baseline of experiments/train_speed) has no callbacks: reach
    the same two points through its module's build_env and its (disabled) progress bar's update."""
    import herd.training.dqn_trainer as module

    build_env, bar = module.build_env, module.tqdm

    def built(*args: object, **kwargs: object) -> object:
        env = build_env(*args, **kwargs)
        on_env(env)
        return env

    class Bar(bar):
        def update(self, n: int = 1) -> None:
            super().update(n)
            on_step(trainer.frames)

    module.build_env, module.tqdm = built, Bar


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m herd.bench.train",
        description="Learning env steps/s of the real training loop, split into its parts.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, as for python -m herd.train")
    parser.add_argument("--steps", type=int, default=200, help="timed learning env steps (default 200)")
    parser.add_argument("--warmup", type=int, default=100, help="uniform warm-up steps before learning (default 100)")
    parser.add_argument("--skip", type=int, default=20, help="untimed learning steps after the warm-up (default 20)")
    add_threads_argument(parser, default=1)
    parser.add_argument("--json", action="store_true", help="one JSON line instead of the readable summary")
    args = parser.parse_intermixed_args(argv)
    try:
        record = bench(args.overrides, args.steps, args.warmup, args.skip, args.threads)
    except ValueError as err:
        parser.error(str(err))
    print_record(
        record,
        args.json,
        (
            "env_steps_per_s",
            "step_ms",
            "update_ms",
            "act_ms",
            "low_level_ms",
            "world_ms",
            "buffer_ms",
            "learner_wait_ms",
            "other_ms",
            "learner_side_ms",
        ),
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
