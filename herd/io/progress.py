"""Progress bars that suit both a terminal and a log file.

On a terminal: tqdm as usual. Elsewhere (CI, `nohup`, output redirected to a file) tqdm's carriage-return
redraws pile up (a fresh-clone `make run` log was 600 KB of them), so the bar prints a plain line at most
every `LOG_INTERVAL_S` seconds instead, and postfix changes wait for the next line.
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

from tqdm import tqdm

LOG_INTERVAL_S = 30.0


class _Lines:
    """A stream for tqdm that turns each redraw into one line of its own."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream

    def write(self, text: str) -> None:
        line = text.replace("\r", "").rstrip("\n")
        if line.strip():
            self.stream.write(line + "\n")

    def flush(self) -> None:
        self.stream.flush()


def is_terminal(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class ProgressBar(tqdm):
    """tqdm that, off a terminal, writes a plain line at most every LOG_INTERVAL_S seconds."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        stream = kwargs.get("file") or sys.stderr
        self.plain = not is_terminal(stream)
        if self.plain:
            kwargs.update(file=_Lines(stream), mininterval=LOG_INTERVAL_S, dynamic_ncols=False, ncols=120)
        super().__init__(*args, **kwargs)

    def set_postfix(self, ordered_dict: Any = None, refresh: bool = True, **kwargs: Any) -> None:
        super().set_postfix(ordered_dict, refresh=refresh and not self.plain, **kwargs)
