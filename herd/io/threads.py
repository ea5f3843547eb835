"""torch's CPU threads: `run.threads` in a config and the `--threads` option of every CLI, one implementation.

The default, `auto`, is one thread per process. torch's own default (one thread per core) oversubscribes
the cores as soon as anything else runs beside it: on 2 cores shared with one other job, a 300-step SAM
run took 599 s with torch's two threads and 28 s with one; two HeRD evaluations side by side ran about
10x slower. The small convolutions here gain little from a second thread even on an idle machine, and
the overlapped collector already runs its two processes on one thread each. A count N pins N threads;
0 asks for torch's default explicitly. Each command says in one line at start what it chose.
"""

from __future__ import annotations

import argparse
from typing import Any

AUTO = "auto"


def thread_count(threads: int | str) -> int:
    """The count a setting asks for: `auto` -> 1 (one per process), N -> N, 0 -> 0 (torch's default).

    Raises ValueError, naming the setting's forms, for anything else (a negative count, a word).
    """
    value = threads.strip().lower() if isinstance(threads, str) else threads
    if value == AUTO:
        return 1
    if isinstance(value, str) and value.isdigit():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"threads must be >= 0 or auto (auto: one per process; 0: torch's default), got {threads!r}")
    return value


def threads_line(threads: int | str, option: str, applied: int, per_process: bool = False) -> str:
    """The line a command prints at start: the count in effect and the setting that chose it."""
    typed = f"{option} " if option.startswith("--") else f"{option}="
    count = thread_count(threads)
    if isinstance(threads, str) and threads.strip().lower() == AUTO:
        why = f"{typed}auto: one per process on CPU; set {typed}N"
    elif count == 0 and per_process:
        why = f"{typed}0 with one process per core: one each"
    elif count == 0:
        why = f"{typed}0: torch's default, one per core"
    else:
        why = f"{typed}{count}"
    return f"torch threads: {applied} ({why})"


def set_threads(threads: int | str = AUTO, option: str | None = None, per_process: bool = False) -> int:
    """Pin torch's CPU threads as `threads` asks (see thread_count) and return the count in effect.

    `option` (run.threads, --threads) names the setting in the line printed at start; None prints nothing.
    `per_process`: the caller runs one process per core (the overlapped collector), so 0 means one too.
    """
    import torch  # here, not at import: the config checks that use thread_count need no torch

    count = thread_count(threads)
    if per_process and count == 0:
        count = 1
    if count:
        torch.set_num_threads(count)
    applied = torch.get_num_threads()
    if option is not None:
        print(threads_line(threads, option, applied, per_process), flush=True)
    return applied


class _ThreadCount(argparse.Action):
    """Stores --threads as `auto` or a count; anything else is a usage error (exit status 2) while parsing."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        try:
            count = thread_count(values)
        except ValueError:
            parser.error(f"--threads must be >= 0 or auto (auto: one per process; 0: torch's default), got {values}")
        setattr(namespace, self.dest, AUTO if str(values).strip().lower() == AUTO else count)


def add_threads_option(parser: argparse.ArgumentParser, default: int | str = AUTO) -> None:
    """--threads: torch's CPU threads (auto: one per process; 0: torch's default); apply it with
    set_threads(args.threads, "--threads").

    Each tool may keep its own default; the value is checked while parsing, so a bad one stops the tool
    with a usage error before anything runs.
    """
    parser.add_argument(
        "--threads",
        default=default,
        action=_ThreadCount,
        metavar="N|auto",
        help=f"torch CPU threads (default {default}; auto: one per process, steady when jobs share the cores; "
        "0: torch's default, one per core)",
    )
