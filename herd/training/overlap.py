"""The overlapped collector (`run.collector=overlap`): the Double DQN updates run in a learner process
while the next env step is collected.

Each loop iteration: the collector hands over step k (acted with the acting copy of the Q-network); the
loop waits for the learner's updates of step k-1, copies the learned weights into the acting copy, adds
step k to the replay buffer, draws the indices of step k's update batches and sends them to the learner;
the collector then acts step k+1 beside those updates. So the reference's ratio (one update per env step)
holds exactly, the buffer is never written while it is read, and the actor is always exactly one update
round behind the learner (`trainer.updates_per_step * trainer.frames_per_batch` updates), except right
after a checkpoint, periodic evaluation or stop, where the loop drains the learner first (lag 0), as a
resumed run starts. The learner ignores Ctrl-C and SIGTERM (they reach the whole process group): the
trainer stops on them after draining it, then closes its pipe.

A process, not a thread: measured here, a learner thread ran the update at about half speed beside the
actor (both hold the GIL for their Python between kernels; HeRD's batch-1 diffusion sample is almost all
Python). Not TorchRL's multiprocess collectors either: they move the env and the policy into workers, and
HeRD's low level (the path policy, its router bound to the env's worlds, its per-episode noise streams)
would have to be rebuilt there, with no bound on how far the actor's weights lag. Here the env and the
policy stay where they were; only the learner moves. Every tensor of the learner's state (Q-network,
target network, SGD momentum) and the replay storage are in shared memory (torch.multiprocessing moves
them when they are sent), so the parent reads the learned state in place, for the acting copy, the periodic
evaluation and checkpoints, and the learner reads each batch from the storage by index. The learner
reports what lives only in its process (the target-copy counter) after each round.

Indices are drawn in the parent from the buffer's own torch.Generator (checkpointed), so a run is
bit-identical run to run (same machine, same threads), though not identical to the synchronous loop's
run, whose actor acts with one more round of updates.
"""

from __future__ import annotations

import contextlib
import time
import traceback
from typing import Any

import torch
import torch.multiprocessing as mp
from tensordict import TensorDictBase
from torch import nn

from herd.io.allocator import retain_freed_memory
from herd.training.double_dqn import DoubleDQN, compile_qnet
from herd.training.stop_signal import SignalsBlocked, ignore_stop_signals


def _learner_main(
    conn: Any, dqn: DoubleDQN, storage: TensorDictBase, threads: int, compile_net: bool, retain_memory: bool
) -> None:
    """The learner process: for each batch of indices, the Double DQN updates on those storage rows.

    Ctrl-C and SIGTERM are the trainer's to handle (herd.training.stop_signal): it finishes the round,
    checkpoints and closes the pipe, which ends this process.
    """
    ignore_stop_signals()
    retain_freed_memory(retain_memory)  # before the first update allocates (herd.io.allocator)
    if threads:
        torch.set_num_threads(threads)
    if compile_net:
        compile_qnet(dqn)
    while True:
        try:
            message = conn.recv()
        except EOFError:  # the trainer is gone (killed or finished): so is the learner
            return
        if message is None:
            return
        try:
            started = time.perf_counter()
            losses = [float(dqn.update(storage[rows])) for rows in message]
            conn.send(("ok", losses, dqn.updater.state_dict(), time.perf_counter() - started))
        except Exception:  # noqa: BLE001 - the trainer re-raises it with this traceback
            conn.send(("error", traceback.format_exc(), None, 0.0))


def share_optimizer_state(optimizer: torch.optim.Optimizer) -> None:
    """Create SGD's momentum buffers now (zeros), so they exist before they are shared with the learner.

    SGD starts a missing buffer as a copy of the first gradient; a zero buffer gives 0 * momentum + grad,
    the same numbers, so the first step is unchanged.
    """
    for group in optimizer.param_groups:
        if group.get("momentum", 0):
            for p in group["params"]:
                state = optimizer.state[p]
                if state.get("momentum_buffer") is None:
                    state["momentum_buffer"] = torch.zeros_like(p, memory_format=torch.preserve_format)


def _shared_empty(shape: torch.Size, dtype: torch.dtype) -> torch.Tensor:
    """An uninitialised tensor in shared memory whose pages are committed only once written."""
    if not hasattr(torch.UntypedStorage, "_new_shared"):  # what share_memory_() itself uses, in torch 2.x
        return torch.empty(shape, dtype=dtype).share_memory_()
    nbytes = shape.numel() * torch.empty((), dtype=dtype).element_size()
    return torch.empty(0, dtype=dtype).set_(torch.UntypedStorage._new_shared(nbytes), 0, shape)


def share_filled_rows(storage: TensorDictBase, filled: int) -> None:
    """Move the replay storage's tensors into shared memory, copying only the first `filled` rows.

    Sending the storage to the learner would otherwise share it with share_memory_(), which copies, and so
    commits, the whole capacity at once (703 MB of shared memory for 10,000 transitions after a 1,000-step
    warm-up); this way shared memory grows with the rows written, as the synchronous loop's memory does.
    """
    for key in list(storage.keys(include_nested=True, leaves_only=True)):
        old = storage.get(key)
        if old.is_shared():
            continue
        new = _shared_empty(old.shape, old.dtype)
        new[:filled] = old[:filled]
        storage.set(key, new)


class LearnerProcess:
    """One learner process, started on the first `submit`; at most one round of updates in flight."""

    def __init__(
        self, dqn: DoubleDQN, buffer: Any, threads: int = 1, compile_net: bool = False, retain_memory: bool = True
    ) -> None:
        self.dqn, self.buffer, self.threads, self.compile_net = dqn, buffer, int(threads), bool(compile_net)
        self.retain_memory = bool(retain_memory)
        self._process: Any = None
        self._conn: Any = None
        self.busy = False
        self.seconds = 0.0  # the learner's time in updates, summed over the rounds waited for

    def _start(self) -> None:
        share_optimizer_state(self.dqn.optimizer)
        storage = self.buffer.storage._storage  # LazyTensorStorage's TensorDict, allocated by the warm-up
        if storage is None:
            raise RuntimeError("the replay buffer is empty: the learner starts after the first transitions")
        share_filled_rows(storage, len(self.buffer))
        ctx = mp.get_context("spawn")  # not fork: the parent has torch's and numba's threads running
        parent, child = ctx.Pipe()
        args = (child, self.dqn, storage, self.threads, self.compile_net, self.retain_memory)
        process = ctx.Process(target=_learner_main, args=args, daemon=True, name="herd-learner")
        try:
            with SignalsBlocked():  # the learner starts with them blocked, then ignores them
                process.start()
        finally:  # a start that fails leaves no half-made learner for close() to trip over
            child.close()
        self._process, self._conn = process, parent

    def submit(self, updates: int) -> None:
        """Draw `updates` batches of indices (the buffer's generator) and start their updates."""
        if self.busy:
            raise RuntimeError("the previous round of updates is still running: wait() for it first")
        if self._process is None:
            self._start()
        sampler, storage, size = self.buffer.sampler, self.buffer.storage, self.buffer.batch_size
        rows = [sampler.sample(storage, size)[0] for _ in range(int(updates))]
        self._conn.send(rows)
        self.busy = True

    def wait(self) -> list[float]:
        """Block until the round in flight is done; its losses (none in flight: []). Re-raises its error."""
        if not self.busy:
            return []
        self.busy = False
        try:
            status, payload, updater_state, seconds = self._conn.recv()
        except EOFError:
            raise RuntimeError(f"the learner process died (exit code {self._process.exitcode})") from None
        if status != "ok":
            raise RuntimeError(f"the learner process failed:\n{payload}")
        self.dqn.updater.load_state_dict(updater_state)  # the target-copy counter lives in the learner
        self.seconds += seconds
        return payload

    def close(self) -> None:
        """Finish the round in flight (its error is not raised again) and stop the process."""
        if self._process is None:
            return
        try:
            if self.busy:
                self.wait()
        except RuntimeError:
            pass
        finally:
            with contextlib.suppress(BrokenPipeError, OSError):
                self._conn.send(None)
            self._process.join(timeout=30)
            if self._process.is_alive():
                self._process.kill()
            self._conn.close()
            self._process = None


@torch.no_grad()
def copy_weights(source: nn.Module, target: nn.Module) -> None:
    """target's parameters and buffers <- source's, in place (the acting copy keeps its identity)."""
    dst = [*target.parameters(), *target.buffers()]
    src = [*source.parameters(), *source.buffers()]
    if len(dst) != len(src):
        raise ValueError(f"the acting copy has {len(dst)} tensors, the learner's network {len(src)}")
    torch._foreach_copy_(dst, src)
