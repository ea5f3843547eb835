"""The run's one TorchRL logger, shared by every trainer: built on first use, closed once on exit."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from herd.training.builders import build_logger, close_logger


class RunLogger:
    """Mixin for trainers with `cfg` and `run_dir`: the `logger` property, `close()` and the context manager."""

    cfg: Any
    run_dir: Path
    _logger: Any | None = None
    _logger_built: bool = False
    _logger_closed: bool = False

    @property
    def logger(self) -> Any | None:
        """The run's one TorchRL logger (None for logger=none), built on first use; close() finishes it."""
        if not self._logger_built:
            self._logger, self._logger_built = build_logger(self.cfg, self.run_dir), True
        return self._logger

    def close(self) -> None:
        """Close the logger (wandb run, TensorBoard writer, CSV files) once; logging after it is an error."""
        if self._logger_built and not self._logger_closed:
            self._logger_closed = True
            close_logger(self._logger)

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
