"""torch's CPU threads: `run.threads` in a config and the `--threads` option of every CLI, one implementation.

torch's default of one thread per core oversubscribes the cores when jobs run side by side (two HeRD
evaluations on 2 cores ran about 10x slower); 1 is steadier there. 0 keeps torch's default.
"""

from __future__ import annotations

import argparse
from typing import Any

import torch


def set_threads(threads: int) -> None:
    """run.threads > 0 pins torch's CPU threads (1 is steadier when other jobs share the cores)."""
    if threads < 0:
        raise ValueError(f"run.threads must be >= 0 (0: torch's default), got {threads}")
    if threads:
        torch.set_num_threads(threads)


class _ThreadCount(argparse.Action):
    """Stores --threads; a negative count is a usage error (exit status 2), raised while parsing."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        if values < 0:
            parser.error(f"--threads must be >= 0 (0: torch's default), got {values}")
        setattr(namespace, self.dest, values)


def add_threads_option(parser: argparse.ArgumentParser, default: int = 0) -> None:
    """--threads: torch's CPU threads (0: torch's default, one per core); apply it with set_threads(args.threads).

    Each tool keeps its own default; the count is checked while parsing, so a negative one stops the tool
    with a usage error before anything runs.
    """
    torch_default = "torch's, one per core"
    shown = f"0: {torch_default}" if default == 0 else f"{default}; 0: {torch_default}"
    parser.add_argument(
        "--threads",
        type=int,
        default=default,
        action=_ThreadCount,
        help=f"torch CPU threads (default {shown}); 1 when jobs run side by side",
    )
