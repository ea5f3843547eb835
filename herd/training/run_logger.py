"""The run's one TorchRL logger, shared by every trainer: built on first use, closed once on exit; and the
run folder's train.log, which gets the resolved config at start and one line per logged training step.

Why train.log: the terminal's progress bar is gone once the window is, and TorchRL's CSV files hold one
file per scalar. `herd.train` (the CLI and the Python entry point) opens `run_log` around each run.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from herd.training.builders import build_logger, close_logger

LOG_FILE = "train.log"  # Hydra's job log of `python -m herd.train` (hydra.job.name is train)
RUN_LOG = logging.getLogger("herd.run")  # config and progress lines: to train.log only, not the terminal
_FORMAT = "[%(asctime)s][%(name)s][%(levelname)s] - %(message)s"  # Hydra's job log format


def _file_handler(path: Path) -> logging.FileHandler:
    handler = logging.FileHandler(path, encoding="utf-8")
    handler.setFormatter(logging.Formatter(_FORMAT))
    handler.setLevel(logging.INFO)
    return handler


def _writes_to(logger: logging.Logger, path: Path) -> bool:
    return any(isinstance(h, logging.FileHandler) and Path(h.baseFilename) == path for h in logger.handlers)


def config_text(cfg: Any) -> str:
    """The config as YAML, resolved where it resolves (an interpolation that fails is shown as written)."""
    try:
        return OmegaConf.to_yaml(cfg, resolve=True)
    except Exception:  # an unresolvable interpolation: the trainer names it; the log shows it unresolved
        return OmegaConf.to_yaml(cfg)


@contextlib.contextmanager
def run_log(run_dir: str | Path, cfg: Any, overrides: Iterable[str] | None = None) -> Iterator[logging.Logger]:
    """Send RUN_LOG (and, outside Hydra, herd's own log records) to <run_dir>/train.log while the run lasts;
    write the overrides (what differs from the experiment's defaults) and the resolved config first."""
    path = (Path(run_dir) / LOG_FILE).absolute()
    path.parent.mkdir(parents=True, exist_ok=True)
    handlers: list[tuple[logging.Logger, logging.Handler]] = []
    if not _writes_to(RUN_LOG, path):
        handlers.append((RUN_LOG, _file_handler(path)))
    herd_log = logging.getLogger("herd")
    if not _writes_to(logging.getLogger(), path):  # not under Hydra's job logging: herd's records too
        handlers.append((herd_log, _file_handler(path)))
    levels = (RUN_LOG.level, herd_log.level, RUN_LOG.propagate)
    RUN_LOG.setLevel(logging.INFO)
    RUN_LOG.propagate = False  # the terminal has the bar; 100 lines of config would bury it
    if any(logger is herd_log for logger, _ in handlers) and herd_log.getEffectiveLevel() > logging.INFO:
        herd_log.setLevel(logging.INFO)
    for logger, handler in handlers:
        logger.addHandler(handler)
    try:
        if overrides is not None:
            RUN_LOG.info("overrides (the changes to the experiment's defaults): %s", " ".join(overrides) or "none")
        RUN_LOG.info("config (resolved):\n%s", config_text(cfg).rstrip())
        yield RUN_LOG
    finally:
        for logger, handler in handlers:
            logger.removeHandler(handler)
            handler.close()
        RUN_LOG.setLevel(levels[0])
        herd_log.setLevel(levels[1])
        RUN_LOG.propagate = levels[2]


class StepLines:
    """Scalars logged at one step, written to RUN_LOG as one line once the next step (or the end) comes."""

    def __init__(self) -> None:
        self.step: int | None = None
        self.values: dict[str, float] = {}

    SKIPPED = ("eval/", "eval_best/")  # the final evaluations go to train.log as their tables

    def add(self, name: str, value: Any, step: int | None) -> None:
        if name.startswith(self.SKIPPED):
            return
        if step != self.step:
            self.flush()
            self.step = step
        with contextlib.suppress(TypeError, ValueError):  # not a number: left to the TorchRL logger alone
            self.values[name] = float(value)

    def flush(self) -> None:
        if self.values:
            items = ", ".join(f"{name} {value:.4g}" for name, value in self.values.items())
            RUN_LOG.info("step %s: %s", self.step, items)
        self.values = {}


def tee_scalars(logger: Any) -> StepLines:
    """Make `logger.log_scalar` also collect each value into a StepLines (the logger's class is unchanged)."""
    lines, original = StepLines(), logger.log_scalar

    def log_scalar(name: str, value: Any, *args: Any, **kwargs: Any) -> Any:
        lines.add(name, value, kwargs.get("step", args[0] if args else None))
        return original(name, value, *args, **kwargs)

    logger.log_scalar = log_scalar
    return lines


class RunLogger:
    """Mixin for trainers with `cfg` and `run_dir`: the `logger` property, `close()` and the context manager."""

    cfg: Any
    run_dir: Path
    _logger: Any | None = None
    _logger_built: bool = False
    _logger_closed: bool = False
    _step_lines: StepLines | None = None

    @property
    def logger(self) -> Any | None:
        """The run's one TorchRL logger (None for logger=none), built on first use; close() finishes it.

        Each step's scalars also go to train.log as one line (RUN_LOG)."""
        if not self._logger_built:
            self._logger, self._logger_built = build_logger(self.cfg, self.run_dir), True
            if self._logger is not None:
                self._step_lines = tee_scalars(self._logger)
        return self._logger

    def close(self) -> None:
        """Close the logger (wandb run, TensorBoard writer, CSV files) once; logging after it is an error."""
        if self._logger_built and not self._logger_closed:
            self._logger_closed = True
            if self._step_lines is not None:
                self._step_lines.flush()
            close_logger(self._logger)

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
