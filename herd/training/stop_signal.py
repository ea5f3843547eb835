"""Ctrl-C and SIGTERM as a request to stop training cleanly, not an exception in the middle of a step.

A KeyboardInterrupt raised wherever the main process happens to be (inside the collector, a pipe read, a
torch kernel) loses the steps since the last checkpoint and leaves the learner process and
multiprocessing's semaphores behind. While a StopRequest is active, the first SIGINT or SIGTERM only sets
a flag: the training loop finishes its step, writes a checkpoint and raises TrainingStopped, whose exit
status is the shell's convention for death by that signal (130 for SIGINT, 143 for SIGTERM). A second
signal stops at once as before (the checkpoints on disk stay intact: they are written atomically).
"""

from __future__ import annotations

import signal
import threading
from types import FrameType
from typing import Any

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class TrainingStopped(SystemExit):
    """Training stopped on a signal after its checkpoint; uncaught, the process exits with `code` quietly."""

    def __init__(self, signum: int, step: int) -> None:
        super().__init__(128 + int(signum))
        self.signum, self.step = int(signum), int(step)


class StopRequest:
    """Context manager: SIGINT/SIGTERM set `signum` (first one) instead of interrupting; restored on exit.

    Outside the main thread (where Python cannot install handlers) it does nothing and never requests.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}

    @property
    def requested(self) -> bool:
        return self.signum is not None

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signum is None:
            self.signum = signum
            return
        self._restore()  # a second signal: stop now, as without this handler
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise SystemExit(128 + signum)

    def _restore(self) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}

    def __enter__(self) -> StopRequest:
        if threading.current_thread() is threading.main_thread():
            for signum in SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        self._restore()


class SignalsBlocked:
    """Block SIGINT and SIGTERM in this thread while a child process starts, so the child inherits them
    blocked (the mask survives fork and exec) and can ignore them before any arrives; pending ones reach
    this process when the block ends."""

    def __enter__(self) -> SignalsBlocked:
        self._mask = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
        return self

    def __exit__(self, *exc: object) -> None:
        signal.pthread_sigmask(signal.SIG_SETMASK, self._mask)


def ignore_stop_signals() -> None:
    """In a helper process: SIGINT and SIGTERM are its parent's to handle (a Ctrl-C reaches the whole
    process group); the helper stops when the parent closes its pipe."""
    for signum in SIGNALS:
        signal.signal(signum, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)
