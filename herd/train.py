"""Train a policy (`python -m herd.train +experiment=sam env=small_empty`) with the trainer the config names.

The run folder (runs/<name>/<overrides>) is deterministic, so running the same command again resumes
from its last checkpoint; at the end the greedy policy of `last` is evaluated on `eval.layouts`
(`eval/step_XXXXXXXX/`), and so is `checkpoints/best` (`eval/best_step_XXXXXXXX/`), the best periodic
evaluation, on the same test seeds: the folders `python -m herd.evaluate` writes for those checkpoints.
A trainer whose checkpoints need a goal from elsewhere (the diffusion path policy) is not evaluated in the env.

From Python, the module itself is the entry point, on the same code path as the command:
`from herd import train; run = train("+experiment=sam", "env=small_empty", total_steps=2000)` composes
conf/ with Hydra's compose API and returns a TrainedRun (`run.path`, `run.summary`).
"""

from __future__ import annotations

import json
import os
import re
import sys
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Any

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


def train(cfg: DictConfig, run_dir: Path, overrides: list[str] | None = None) -> dict:
    """Train (or resume) in `run_dir` with the trainer `trainer.name` names, then evaluate `last` and `best`.

    What `main` does without Hydra. train.log in `run_dir` gets the overrides, the resolved config and a
    line per logged step (herd.training.run_logger).
    """
    from herd.training.registry import trainer_class
    from herd.training.run_logger import LOG_FILE, run_log

    with run_log(run_dir, cfg, overrides):
        print(f"config and training progress: {Path(run_dir) / LOG_FILE}", flush=True)
        with trainer_class(str(cfg.trainer.name))(cfg, run_dir) as trainer:  # one logger, also for the evaluations
            return _train_and_evaluate(trainer, cfg, run_dir)


def resume_notes(checkpoint: Path, cfg: DictConfig) -> list[str]:
    """What a resumed run should be told: more steps than it was started for; another thread count.

    Why: trainer.total_steps and run.threads may change on resume (herd.io.checkpoint.RESUME_FREE_KEYS),
    the first to train a finished run on, the second to rescue a stalled one; the second changes the result.
    """
    try:
        saved = json.loads((Path(checkpoint) / "config.json").read_text())
    except (OSError, ValueError):
        return []
    notes = []
    steps = saved.get("trainer", {}).get("total_steps")
    if steps is not None and int(steps) < int(cfg.trainer.total_steps):
        notes.append(f"training on: started with trainer.total_steps={steps}, now {cfg.trainer.total_steps}")
    threads = saved.get("run", {}).get("threads")
    if threads is not None and str(threads) != str(cfg.run.threads):
        notes.append(
            f"warning: run.threads={cfg.run.threads}, but this run was trained with run.threads={threads} up to"
            " its checkpoint; from here it is not bit-identical to a run that kept one thread count"
            " (its stored results were made with the earlier setting)"
        )
    return notes


def _train_and_evaluate(trainer, cfg: DictConfig, run_dir: Path) -> dict:
    from herd.io.checkpoint import Checkpointer
    from herd.training.run_logger import RUN_LOG

    if trainer.resumed_from is not None:
        print(f"resuming from {trainer.resumed_from} (step {trainer.frames})")
        for note in resume_notes(trainer.resumed_from, cfg):
            print(note)
    result = trainer.run()
    print(json.dumps(result))
    RUN_LOG.info("trained: %s", json.dumps(result))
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
    from herd.training.run_logger import RUN_LOG

    ev = cfg.eval
    folder = resolve_checkpoint(checkpoint)
    out_dir, overwrite = default_out_dir(folder, int(ev.seed)), bool(ev.get("overwrite", False))
    if not overwrite and held_results(out_dir) and (out_dir / "summary.json").is_file():
        print(f"{heading}, kept from {out_dir} (not evaluated again; eval.overwrite=true replaces it):")
        summary = json.loads((out_dir / "summary.json").read_text())
        print(table(summary))
        RUN_LOG.info("%s\n%s", heading, table(summary))
        return summary
    layouts = [str(layout) for layout in ev.layouts]
    plan = prepare(folder, layouts, int(ev.episodes), int(ev.seed), baselines, out_dir, int(ev.videos), None, overwrite)
    logger = trainer.logger if ev.get("log_videos", True) and video_logger_works(trainer.logger) else None
    summary = plan.run(progress=bool(cfg.run.progress_bar), logger=logger, step=step)
    print(f"{heading}:")
    print(table(summary))
    RUN_LOG.info("%s\n%s", heading, table(summary))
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


def start(
    cfg: DictConfig, run_dir: Path, overrides: list[str], exclude_keys: list[str], hydra_files: bool = False
) -> dict:
    """The command's and the Python entry point's one path: check, claim the run folder, train, evaluate.

    Raises ConfigError (nothing is written) or CheckpointError (the folder holds another config's run).
    `hydra_files`: write .hydra/config.yaml and overrides.yaml, as Hydra does for the command.
    """
    from omegaconf import OmegaConf

    from herd.training.run_folder import check_run_record
    from herd.training.settings import ConfigError

    check_before_start(cfg)
    refused = check_run_record(run_dir, overrides, exclude_keys)
    if refused:
        raise ConfigError(refused)
    run_dir.mkdir(parents=True, exist_ok=True)
    if hydra_files:
        (run_dir / ".hydra").mkdir(exist_ok=True)
        OmegaConf.save(cfg, run_dir / ".hydra" / "config.yaml")
        OmegaConf.save(OmegaConf.create(list(overrides)), run_dir / ".hydra" / "overrides.yaml")
    print(f"run folder: {run_dir} (also {link_latest(run_dir)})", flush=True)
    return train(cfg, run_dir, list(overrides))


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> dict:
    from herd.io.checkpoint import CheckpointError
    from herd.training.settings import ConfigError

    hydra_cfg = HydraConfig.get()
    run_dir = Path(hydra_cfg.runtime.output_dir)
    overrides, excluded = list(hydra_cfg.overrides.task), list(hydra_cfg.job.config.override_dirname.exclude_keys)
    try:
        return start(cfg, run_dir, overrides, excluded)
    except ConfigError as err:
        discard_unused_run_folder(run_dir)  # Hydra made it (.hydra/, train.log) before this check could run
        sys.exit(f"{PROG}: error: {' '.join(str(err).split())}")
    except CheckpointError as err:  # e.g. the folder holds another config's checkpoints: nothing is touched
        sys.exit(f"{PROG}: error: {err}")


@dataclass(frozen=True)
class TrainedRun:
    """What the Python entry point returns: the run folder and herd.train's summary of the run."""

    path: Path
    summary: dict

    @property
    def checkpoint(self) -> Path:
        """The run's latest checkpoint (`checkpoints/last`), what herd.load_policy takes."""
        return self.path / "checkpoints" / "last"


CONF = Path(__file__).resolve().parent.parent / "conf"  # <repo>/herd/train.py
KEYWORD_SECTIONS = ("trainer", "run", "eval")  # where a bare keyword (total_steps=) is looked up
_PLAIN = re.compile(r"[A-Za-z0-9_./@-]+")
_ABSENT = object()


def _override_value(value: Any) -> str:
    """A Python value in Hydra's override grammar (strings quoted where the grammar needs it)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_override_value(v) for v in value) + "]"
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if isinstance(value, str):
        return value if _PLAIN.fullmatch(value) else "'" + value.replace("\\", "\\\\").replace("'", "\\'") + "'"
    raise TypeError(f"train(): cannot pass a {type(value).__name__} as an override value: {value!r}")


def keyword_overrides(cfg: DictConfig, values: dict[str, Any]) -> list[str]:
    """`total_steps=2000` -> `trainer.total_steps=2000`: a keyword is a top-level key, or one of
    KEYWORD_SECTIONS' (in that order); `a__b` is `a.b`."""
    from omegaconf import OmegaConf

    from herd.training.settings import ConfigError

    out = []
    for key, value in values.items():
        dotted = key.replace("__", ".")
        for candidate in (dotted, *(f"{section}.{dotted}" for section in KEYWORD_SECTIONS)):
            if OmegaConf.select(cfg, candidate, default=_ABSENT, throw_on_resolution_failure=False) is not _ABSENT:
                out.append(f"{candidate}={_override_value(value)}")
                break
        else:
            where = ", ".join(f"{section}.{dotted}" for section in KEYWORD_SECTIONS)
            raise ConfigError(f"train(): no config key {dotted!r} (nor {where})")
    return out


def _compose(overrides: list[str], hydra_config: bool = False) -> DictConfig:
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose("config", overrides=overrides, return_hydra_config=hydra_config)


def run(*overrides: str, **values: Any) -> TrainedRun:
    """Train (or resume, or find finished) the run these overrides name, as `python -m herd.train` would.

    `run("+experiment=sam", "env=small_empty", total_steps=2000)`: positional Hydra overrides, keywords
    for single keys (KEYWORD_SECTIONS). The run folder is the command's (runs/<name>/<run name>, under
    the working folder). Bad input raises ConfigError; another run's folder, CheckpointError.
    """
    from omegaconf import open_dict

    from herd.io.override_typos import unknown_keys
    from herd.training.settings import ConfigError

    typed = [str(o) for o in overrides]
    typo = unknown_keys(typed, "config")  # a misspelt key: the command's one line, as an exception
    if typo:
        raise ConfigError(typo)
    task = typed + keyword_overrides(_compose(typed), values) if values else typed
    cfg = _compose(task, hydra_config=True)
    hydra_config = HydraConfig.instance()
    hydra_config.set_config(cfg)  # ${hydra:...} in hydra.run.dir resolves against this composition
    try:
        run_dir = Path(str(cfg.hydra.run.dir))
        excluded = [str(k) for k in cfg.hydra.job.config.override_dirname.exclude_keys]
    finally:
        hydra_config.cfg = None
    with open_dict(cfg):
        del cfg["hydra"]
    summary = start(cfg, run_dir, list(task), excluded, hydra_files=True)
    return TrainedRun(run_dir, summary)


def cli() -> None:
    """The command (`python -m herd.train`, `herd-train`): herd's --help page, a typo'd key named with the
    closest valid ones (Hydra would suggest adding it with `+`), then Hydra's main."""
    from hydra._internal.utils import get_args_parser

    from herd.io.override_typos import exit_on_override_typos

    argv = sys.argv[1:]  # what Hydra's main reads too
    known, _ = get_args_parser().parse_known_args(argv)
    if known.help:
        from herd.training.cli_help import help_text

        print(help_text())
        return
    exit_on_override_typos(PROG, "config", argv)
    main()


class _CallableModule(types.ModuleType):
    """`from herd import train; train(...)`: calling the module runs `run`.

    Why: `herd.train` is the command's module, so `from herd import train` yields the module; a function
    of that name in herd/__init__.py would be shadowed by it once any code imports herd.train.
    """

    def __call__(self, *overrides: str, **values: Any) -> TrainedRun:
        return run(*overrides, **values)


sys.modules[__name__].__class__ = _CallableModule

if __name__ == "__main__":
    cli()
