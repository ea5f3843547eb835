"""Evaluation episodes across worker processes, with the serial run's rows, in its order.

Why: an evaluation on one core left the others idle (a HeRD checkpoint's four rooms x 20 episodes took
about 12 minutes on 2 cores). Each worker is a process with one torch thread; the policies go to it
pickled (any env they were bound to left out: the worker binds its own), and it plays single episodes
placed in their stream by herd.evaluation.streams, so every row is the one the serial run gives for the
same seeds (on one torch thread: other thread counts split float reductions differently). A policy with
a stream that runs on across episodes (the random baseline) is played whole, in order, by one worker.

Workers start from a forkserver (spawn where there is none): the imports are paid once per process, so
a training run's later periodic evaluations start theirs without them (each worker still loads its copy
of the policies and its compiled physics). They ignore Ctrl-C (the parent terminates them); a failing
episode is reported once, by name, after the episodes in flight in the other workers have finished, and
every row played is kept.
"""

from __future__ import annotations

import contextlib
import io
import multiprocessing as mp
import os
import pickle
import signal
import sys
import traceback
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

AUTO = "auto"
STOP_WAIT_S = 10.0  # a worker told to stop has this long to exit before it is terminated
# imported once by the forkserver, so that each worker forks with them loaded
PRELOAD = ["herd.evaluation.episodes", "herd.evaluation.streams", "herd.policies.registry", "herd.world.world"]


class EpisodeError(RuntimeError):
    """An episode that failed in a worker process: which one, and the worker's traceback."""


@dataclass(frozen=True)
class Item:
    """One episode to play: its place in the serial order, its stream position and its policy noise position."""

    order: int
    policy: str
    layout: str
    episode: int  # in the layout's stream
    played_before: int  # episodes the policy played before this one in the serial order (its noise position)

    def describe(self) -> str:
        return f"episode {self.episode} of {self.policy} in {self.layout}"


def resolve_workers(workers: int | str | None, units: int) -> int:
    """`auto` (or None): min(cores, units); else a positive count (1: the serial path). One ValueError if bad."""
    if workers is None or workers == AUTO:
        return max(1, min(available_cores(), units))
    try:
        count = int(workers)
    except (TypeError, ValueError):
        count = 0
    if isinstance(workers, bool) or count < 1 or str(count) != str(workers).strip():
        raise ValueError(f"workers must be a positive integer or '{AUTO}', got {workers!r}")
    return count


def available_cores() -> int:
    """The cores this process may run on (its affinity where the OS says, else the machine's count)."""
    with contextlib.suppress(AttributeError, OSError):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def plan_units(policies: dict[str, Any], layouts: Sequence[str], episodes: int) -> list[list[Item]]:
    """The work in the serial order (policies, then layouts, then episodes): one unit per episode, or one
    unit with all of a policy's episodes where its streams cannot be placed (herd.evaluation.streams)."""
    from herd.evaluation.streams import episode_keyed

    units: list[list[Item]] = []
    order = 0
    for name, policy in policies.items():
        items = []
        for i, layout in enumerate(layouts):
            for episode in range(episodes):
                items.append(Item(order, name, layout, episode, i * episodes + episode))
                order += 1
        units += [[item] for item in items] if episode_keyed(policy) else [items]
    return units


def play_parallel(
    policies: dict[str, Any],
    env_cfg: Any,
    layouts: Sequence[str],
    episodes: int,
    seed: int,
    workers: int,
    rows: list[dict[str, Any]],
    video_dir: Path | None = None,
    videos: int = 0,
    max_steps: int = 100_000,
    on_episode: Callable[[], None] | None = None,
) -> None:
    """Play every policy on every layout in `workers` processes; `rows` gets the rows in the serial order.

    `rows` is filled also when an episode fails or the evaluation is stopped (the rows played, in order),
    so that the caller keeps them. A failure raises one EpisodeError naming the episode.
    """
    units = plan_units(policies, layouts, episodes)
    workers = max(1, min(workers, len(units)))
    config = OmegaConf.to_container(env_cfg, resolve=True) if isinstance(env_cfg, DictConfig) else env_cfg
    payload = dumps_policies(policies)
    ctx = _context()
    done: dict[int, dict[str, Any]] = {}
    pool: list[tuple[Any, Connection]] = []
    finished = False
    try:
        with _main_left_out():
            pool += [_start(ctx, config, payload, seed, max_steps, video_dir, videos) for _ in range(workers)]
        _dispatch(pool, deque(units), done, on_episode)
        finished = True
    finally:
        rows.extend(done[order] for order in sorted(done))
        _stop(pool, graceful=finished)


def _start(
    ctx: Any, config: Any, payload: bytes, seed: int, max_steps: int, video_dir: Path | None, videos: int
) -> tuple[Any, Connection]:
    here, there = ctx.Pipe()
    args = (there, payload, config, int(seed), int(max_steps), video_dir, int(videos))
    process = ctx.Process(target=_work, args=args, daemon=True, name="herd-eval-worker")
    process.start()
    there.close()
    return process, here


@contextlib.contextmanager
def _main_left_out():
    """Start workers without re-running the caller's main module in them.

    Why: multiprocessing re-imports `__main__` in a spawned or forkserver child, so a script that calls
    an evaluation at module level (no `if __name__ == "__main__":` guard) would start it again there and
    fail. The worker needs nothing of it: its target and the policies' classes live in importable modules.
    """
    main = sys.modules.get("__main__")
    saved = {key: main.__dict__[key] for key in ("__file__", "__spec__") if main is not None and key in main.__dict__}
    try:
        for key in saved:
            if key == "__file__":
                del main.__file__
            else:
                main.__spec__ = None
        yield
    finally:
        for key, value in saved.items():
            setattr(main, key, value)


def _dispatch(
    pool: list[tuple[Any, Connection]],
    queue: deque[list[Item]],
    done: dict[int, dict[str, Any]],
    on_episode: Callable[[], None] | None,
) -> None:
    """Hand out units as workers come free and collect their rows until every unit is done.

    After a failure no unit is handed out, the episodes in flight elsewhere are finished (so that they are
    kept), then the first failure is raised.
    """
    busy: dict[Connection, tuple[Any, list[Item]]] = {}
    failure: EpisodeError | None = None

    def hand_out(process: Any, conn: Connection) -> None:
        busy.pop(conn, None)
        if queue and failure is None:
            unit = queue.popleft()
            conn.send(unit)
            busy[conn] = (process, unit)

    for process, conn in pool:
        hand_out(process, conn)
    while busy:
        sentinels = {process.sentinel: conn for conn, (process, _) in busy.items()}
        for ready in wait([*busy, *sentinels]):
            conn = sentinels.get(ready, ready)
            if conn not in busy:
                continue
            process, unit = busy[conn]
            try:
                message = conn.recv() if ready is conn or conn.poll() else None
            except (EOFError, OSError):
                message = None
            if message is None:  # the process is gone without a word (killed, out of memory)
                pending = [item for item in unit if item.order not in done]
                what = pending[0].describe() if pending else "its last unit"
                failure = failure or EpisodeError(f"an evaluation worker died (exit code {process.exitcode}) in {what}")
                del busy[conn]
            elif message[0] == "row":
                done[message[1]] = message[2]
                if on_episode is not None:
                    on_episode()
            elif message[0] == "done":
                hand_out(process, conn)
            else:  # ("error", what failed, error text, worker traceback)
                if failure is None:
                    failure = EpisodeError(f"{message[1]} failed in an evaluation worker: {message[2]}")
                    failure.add_note(f"worker traceback:\n{message[3]}")
                del busy[conn]
    if failure is not None:
        raise failure


def _stop(pool: list[tuple[Any, Connection]], graceful: bool) -> None:
    """Stop the workers: told to and waited for after a finished evaluation, terminated at once otherwise
    (Ctrl-C, an error: an episode in flight then is not finished)."""
    for process, conn in pool:
        if graceful:
            with contextlib.suppress(OSError, ValueError):
                conn.send(None)
            process.join(STOP_WAIT_S)
        if process.is_alive():
            process.terminate()
        process.join(STOP_WAIT_S)
        conn.close()


def _work(
    conn: Connection,
    payload: bytes,
    env_cfg: Any,
    seed: int,
    max_steps: int,
    video_dir: Path | None,
    videos: int,
) -> None:
    """A worker: play the units the parent sends (None: stop), one row message per episode."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole process group: the parent stops us
    import torch

    from herd.evaluation.episodes import Frames, episode_env, play_episode
    from herd.evaluation.streams import seek_policy, seek_stream

    torch.set_num_threads(1)
    try:
        policies, cfg = loads_policies(payload), OmegaConf.create(env_cfg)
    except Exception as err:  # said once the first unit comes, as that unit's failure
        if _receive(conn) is not None:
            conn.send(("error", "loading the policies", f"{type(err).__name__}: {err}", traceback.format_exc()))
        return
    envs: dict[tuple[str, str], Any] = {}
    try:
        while (unit := _receive(conn)) is not None:
            for item in unit:
                try:
                    policy = policies[item.policy]
                    key = (item.policy, item.layout)
                    if key not in envs:
                        for env in envs.values():  # units come in the serial order: the last env is done
                            env.close()
                        envs = {key: episode_env(policy, cfg, item.layout)}
                    env = envs[key]
                    seek_stream(env, seed, item.episode)
                    seek_policy(policy, item.played_before)
                    name = f"{item.policy}_{item.layout}_ep{item.episode:02d}"
                    frames = Frames(video_dir, None, name, item.episode < videos)
                    row = play_episode(policy, env, item.layout, item.episode, item.policy, max_steps, frames)
                except Exception as err:
                    conn.send(("error", item.describe(), f"{type(err).__name__}: {err}", traceback.format_exc()))
                    return
                conn.send(("row", item.order, row))
            conn.send(("done",))
    finally:
        for env in envs.values():
            env.close()


def _receive(conn: Connection) -> list[Item] | None:
    try:
        return conn.recv()
    except (EOFError, OSError):  # the parent is gone
        return None


def _context() -> Any:
    """forkserver with the evaluation's modules preloaded (spawn where the platform has no forkserver)."""
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(PRELOAD)
    return ctx


# --- policies to a worker: pickled without the env they were bound to ---------------------------------


class _Pickler(pickle.Pickler):
    def persistent_id(self, obj: Any) -> str | None:
        return "env" if _is_env(obj) else None


class _Unpickler(pickle.Unpickler):
    def persistent_load(self, pid: Any) -> None:
        return None  # the worker binds the policy to its own env before each episode


def _is_env(obj: Any) -> bool:
    from torchrl.envs import EnvBase

    from herd.world.world import BoxDeliveryWorld

    return isinstance(obj, EnvBase | BoxDeliveryWorld)


def dumps_policies(policies: dict[str, Any]) -> bytes:
    """The policies as bytes for a worker; any env or world they hold is left out. One ValueError if one
    cannot be pickled (e.g. a torch.compile'd module): evaluate it with workers=1."""
    buffer = io.BytesIO()
    try:
        _Pickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(policies)
    except (pickle.PicklingError, TypeError, AttributeError) as err:
        raise ValueError(f"the policies cannot be sent to evaluation workers ({err}); use workers=1") from err
    return buffer.getvalue()


def loads_policies(payload: bytes) -> dict[str, Any]:
    return _Unpickler(io.BytesIO(payload)).load()
