"""Train a policy (`python -m herd.train +experiment=sam env=small_empty`) with the trainer the config names.

The run folder (runs/<name>/<overrides>) is deterministic, so running the same command again resumes
from its last checkpoint; at the end the greedy policy of `last` is evaluated on `eval.layouts`
(`eval/step_XXXXXXXX/`), and so is `checkpoints/best` (`eval/best_step_XXXXXXXX/`), the best periodic
evaluation, on the same test seeds: the folders `python -m herd.evaluate` writes for those checkpoints.
A trainer whose checkpoints need a goal from elsewhere (the diffusion path policy) is not evaluated in the env.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from herd.training.run_folder import register as register_run_folder_resolver

register_run_folder_resolver()  # before Hydra resolves hydra.run.dir (also in launcher workers, which import this)
PROG = "python -m herd.train"
os.environ.setdefault("RL_LOGGING_LEVEL", "WARNING")
os.environ.setdefault("WANDB_SILENT", "true")


def log_eval(logger, summary: dict, step: int, prefix: str = "eval") -> None:
    """<prefix>/<policy>/<layout>/<metric>_mean|std scalars (boxes, distance, steps, reward) for the loggers."""
    if logger is None:
        return
    for policy, layouts in summary.items():
        for layout, stats in layouts.items():
            for key, value in stats.items():
                if value is not None:  # e.g. the distance of successful episodes when none succeeded
                    logger.log_scalar(f"{prefix}/{policy}/{layout}/{key}", float(value), step=step)


def train(cfg: DictConfig, run_dir: Path) -> dict:
    """Train (or resume) in `run_dir` with the trainer `trainer.name` names, then evaluate `last` and `best`.

    What `main` does without Hydra.
    """
    from herd.training.registry import trainer_class

    with trainer_class(str(cfg.trainer.name))(cfg, run_dir) as trainer:  # one logger, also for the evaluations
        return _train_and_evaluate(trainer, cfg, run_dir)


def _train_and_evaluate(trainer, cfg: DictConfig, run_dir: Path) -> dict:
    from herd.io.checkpoint import Checkpointer

    if trainer.resumed_from is not None:
        print(f"resuming from {trainer.resumed_from} (step {trainer.frames})")
    result = trainer.run()
    print(json.dumps(result))
    ev = cfg.eval
    if result["finished"] and ev.episodes > 0 and not getattr(trainer, "evaluates_in_env", True):
        print(
            f"no env evaluation: policy.type={cfg.policy.type} is not an env policy on its own "
            "(it needs a goal); compose it, e.g. policy.type=q_diffusion policy.checkpoints.qnet=RUN"
        )
    elif result["finished"] and ev.episodes > 0:  # this run's eval options, not the checkpoint's
        heading = f"test episodes (eval.seed={ev.seed}), last checkpoint (step {result['frames']})"
        baselines = tuple(ev.get("baselines", []))
        result["eval"] = _final_evaluation(trainer, cfg, run_dir, heading, "eval", baselines, result["frames"])
        best = Checkpointer(run_dir / "checkpoints").best()
        if best is not None:  # baselines are left out: their episodes are the ones in the table above
            step = json.loads((best / "score.json").read_text())["step"]
            heading = f"test episodes (eval.seed={ev.seed}), best checkpoint (step {step}, picked on run.eval_seed)"
            result["eval_best"] = _final_evaluation(trainer, cfg, best, heading, "eval_best", (), result["frames"])
    return result


def _final_evaluation(
    trainer, cfg: DictConfig, checkpoint: Path, heading: str, prefix: str, baselines: tuple[str, ...], step: int
) -> dict:
    """Evaluate into herd.evaluate's folder for the checkpoint (eval/step_XXXXXXXX, eval/best_step_XXXXXXXX).

    A re-run finds that folder complete and shows the stored results instead of overwriting them
    (`eval.overwrite=true` evaluates again); only new results are logged.
    """
    from herd.evaluation.episodes import table
    from herd.evaluation.plan import default_out_dir, held_results, prepare
    from herd.io.checkpoint import resolve_checkpoint

    ev = cfg.eval
    folder = resolve_checkpoint(checkpoint)
    out_dir, overwrite = default_out_dir(folder, int(ev.seed)), bool(ev.get("overwrite", False))
    if not overwrite and held_results(out_dir) and (out_dir / "summary.json").is_file():
        print(f"{heading}, kept from {out_dir} (not evaluated again; eval.overwrite=true replaces it):")
        summary = json.loads((out_dir / "summary.json").read_text())
        print(table(summary))
        return summary
    layouts = [str(layout) for layout in ev.layouts]
    plan = prepare(folder, layouts, int(ev.episodes), int(ev.seed), baselines, out_dir, int(ev.videos), None, overwrite)
    logger = trainer.logger if ev.get("log_videos", True) and video_logger_works(trainer.logger) else None
    summary = plan.run(progress=bool(cfg.run.progress_bar), logger=logger, step=step)
    print(f"{heading}:")
    print(table(summary))
    print(plan.written())
    log_eval(trainer.logger, summary, step=step, prefix=prefix)
    return summary


def video_logger_works(logger) -> bool:
    """Whether the logger can take videos: wandb and TensorBoard encode them with moviepy (the `video` extra)."""
    import importlib.util

    from torchrl.record.loggers import CSVLogger

    if logger is None:
        return False
    if isinstance(logger, CSVLogger) or importlib.util.find_spec("moviepy") is not None:
        return True
    print(f"videos are not sent to the {type(logger).__name__}: it needs moviepy (pip install -e '.[video]')")
    return False


def link_latest(run_dir: Path) -> Path:
    """Point `<run folder's parent>/latest` at this run, so the newest run is found without its long name.

    The link is replaced atomically (a temporary link, then os.replace); it is relative, so the tree moves.
    """
    run_dir = Path(run_dir).resolve()
    link = run_dir.parent / "latest"
    tmp = run_dir.parent / f".latest.{os.getpid()}"
    tmp.unlink(missing_ok=True)
    tmp.symlink_to(run_dir.name, target_is_directory=True)
    os.replace(tmp, link)
    return link


def check_before_start(cfg: DictConfig) -> None:
    """The config problems that need no run folder: schema, device, trainer name, policy type and the
    checkpoints it reads, the run to start from (trainer.init_qnet), low level."""
    from herd.io.checkpoint import CheckpointError, resolve_checkpoint
    from herd.training.builders import resolve_device
    from herd.training.registry import check_policy_config, trainer_class
    from herd.training.settings import ConfigError, check_config

    check_config(cfg)
    try:  # e.g. device=cuda on a machine without a GPU: one line, before the `latest` link is moved
        resolve_device(str(cfg.device))
    except ValueError as err:
        raise ConfigError(f"device: {err}") from None
    trainer = trainer_class(str(cfg.trainer.name))
    check_policy_config(cfg, trainer.PROVIDES)
    init_qnet = cfg.trainer.get("init_qnet")
    if init_qnet:  # else the trainer finds it missing after the run folder and its logger are made
        try:
            resolve_checkpoint(str(init_qnet))
        except CheckpointError as err:
            raise ConfigError(f"trainer.init_qnet={init_qnet}: {err}") from None
    trainer.check(cfg)


HYDRA_FILES = {".hydra", "train.log"}  # what Hydra writes into a run folder before main() runs


def discard_unused_run_folder(run_dir: Path, cwd: Path | None = None) -> bool:
    """Remove a run folder that holds only what Hydra wrote for this start (a config error stopped it), and
    the empty folders above it up to the working folder; True if removed.

    Why: else `runs/<name>/<overrides>` stays with a `.hydra/` and no checkpoint, and commands that take
    `runs/<name>/*` (herd.tables) meet it. A folder holding anything else (a run's checkpoints, logs) stays.
    """
    import shutil

    run_dir, cwd = Path(run_dir).absolute(), Path(cwd or Path.cwd()).absolute()
    if not run_dir.is_dir() or run_dir.is_symlink() or not {p.name for p in run_dir.iterdir()} <= HYDRA_FILES:
        return False
    shutil.rmtree(run_dir)
    parent = run_dir.parent
    while parent != cwd and cwd in parent.parents and not any(parent.iterdir()):
        parent.rmdir()
        parent = parent.parent
    return True


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> dict:
    from herd.io.checkpoint import CheckpointError
    from herd.training.settings import ConfigError

    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        check_before_start(cfg)
    except ConfigError as err:
        discard_unused_run_folder(run_dir)  # Hydra made it (.hydra/, train.log) before this check could run
        sys.exit(f"{PROG}: error: {' '.join(str(err).split())}")
    run_dir.mkdir(parents=True, exist_ok=True)
    print(f"run folder: {run_dir} (also {link_latest(run_dir)})", flush=True)
    try:
        return train(cfg, run_dir)
    except CheckpointError as err:  # e.g. the folder holds another config's checkpoints: nothing is touched
        sys.exit(f"{PROG}: error: {err}")


def cli() -> None:
    """The command (`python -m herd.train`, `herd-train`): herd's --help page, a typo'd key named with the
    closest valid ones (Hydra would suggest adding it with `+`), then Hydra's main."""
    from hydra._internal.utils import get_args_parser

    from herd.io.override_typos import exit_on_unknown_keys

    argv = sys.argv[1:]  # what Hydra's main reads too
    known, _ = get_args_parser().parse_known_args(argv)
    if known.help:
        from herd.training.cli_help import help_text

        print(help_text())
        return
    exit_on_unknown_keys(PROG, "config", argv)
    main()


if __name__ == "__main__":
    cli()
