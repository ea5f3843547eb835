"""Collect demonstrations into a dataset folder (`python -m herd.collect demonstrator=scripted episodes=1000 out=DIR`).

One episode is one drive to one spatial goal (reference §11): the goal source picks a goal in the
current room (the Q policy of `checkpoint=` with epsilon 0.1, or a heuristic without one), the
demonstrator drives there while recording, and a kept drive is committed to the dataset at once, so an
interrupted collection keeps every demonstration finished before it. The room carries on between
drives and is reset (from the run's seed stream) when its episode ends or after `drives_per_reset`
drives. The same `seed` into an empty `out` gives the same dataset; running again with the same `out`
appends, with a seed stream drawn from (seed, demonstrations already stored), so it adds new rooms
instead of repeating old ones (the reference seeds each session with its demonstration count).
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from herd.data.recording import MAX_POINTS, MIN_POINTS, Drive
from herd.data.schema import Demonstration
from herd.data.storage import DEFAULT_CHUNK_SIZE, DatasetError, DemoStorage, is_blank

PROG = "python -m herd.collect"


class Demonstrator(Protocol):
    """Drives the world's robot to a goal, recording (herd.data.scripted_demonstrator, teleoperation)."""

    settings: dict

    def drive(self, world: Any, goal: np.ndarray) -> Drive | None:  # None: the drive was discarded
        ...


GoalSource = Callable[[Any], np.ndarray]
GoalSourceFactory = Callable[[Any, "str | None", float, np.random.Generator], GoalSource]


def _scripted(overhead: bool = False, **settings: Any) -> Demonstrator:
    from herd.data.scripted_demonstrator import ScriptedDemonstrator

    return ScriptedDemonstrator(overhead=overhead, **settings)


def _strategic(overhead: bool = False, **settings: Any) -> Demonstrator:
    from herd.data.strategic_demonstrator import StrategicDemonstrator

    return StrategicDemonstrator(overhead=overhead, **settings)


def _teleop(overhead: bool = False, **settings: Any) -> Demonstrator:
    from herd.data.teleop import TeleopDemonstrator  # needs the `teleop` extra (pygame): one error without

    return TeleopDemonstrator(overhead=overhead, **settings)


# name -> factory(overhead=bool, **settings): `overhead` says whether the dataset stores the overhead
# channel (the demonstrator must then record it), `settings` are the demonstrator's own keyword
# arguments. The name is recorded as the demonstrations' source. Teleoperation registers "teleop" here.
# "avoid" is the avoiding scripted demonstrator ("scripted", its first name, stays for old commands);
# "strategic" simulates candidate drives and pushes boxes on the way when it pays (the paper's human).
DEMONSTRATORS: dict[str, Callable[..., Demonstrator]] = {
    "avoid": _scripted,
    "scripted": _scripted,
    "strategic": _strategic,
    "teleop": _teleop,
}


def default_goal_source(world_cfg: Any, checkpoint: str | None, epsilon: float, rng: np.random.Generator) -> GoalSource:
    """herd.policies.goal_source.make_goal_source (imported when used: it loads the Q policy's modules)."""
    from herd.policies.goal_source import make_goal_source

    return make_goal_source(world_cfg, checkpoint, epsilon, rng)


def default_world(world_cfg: Any) -> Any:
    from herd.world import BoxDeliveryWorld

    return BoxDeliveryWorld(world_cfg)


@dataclass
class CollectResult:
    """What one collection did; `dropped` counts drives not stored, by reason."""

    out: str
    episodes: int
    kept: int
    dropped: dict[str, int]
    stored: int  # demonstrations in the dataset after this run
    seconds: float
    run: int  # index of this run in meta.json "runs"
    resets: int
    interrupted: bool = False
    info_means: dict[str, float] = field(default_factory=dict)  # mean of each numeric Drive.info entry

    def line(self) -> str:
        drops = ", ".join(f"{v} {k}" for k, v in self.dropped.items() if v) or "none"
        state = "interrupted after" if self.interrupted else "done:"
        return (
            f"{state} {self.kept} of {sum(self.dropped.values()) + self.kept} drives kept (dropped: {drops}) "
            f"in {self.seconds:.0f} s; {self.out} now holds {self.stored} demonstrations"
        )


def _jsonable(value: Any) -> Any:
    """Settings as JSON (numpy scalars and arrays, tuples and paths converted; anything else as repr)."""
    return json.loads(json.dumps(value, default=lambda v: v.tolist() if hasattr(v, "tolist") else repr(v)))


def _episode_over(world: Any) -> bool:
    """The room's episode has ended (every box delivered, or the inactivity cutoff)."""
    done = getattr(world, "done", None)
    if done is None:
        done = getattr(world, "_done", False)
    return bool(done) or getattr(world, "num_boxes_left", 1) == 0


def drop_reason(drive: Drive | None, keep_unreached: bool) -> str | None:
    """Why a drive is not stored (None: it is kept): discarded, unreached, too_short, too_long."""
    if drive is None:
        return "discarded"
    if not drive.reached and not keep_unreached:
        return "unreached"
    if drive.num_points < MIN_POINTS:
        return "too_short"
    if drive.num_points > MAX_POINTS:
        return "too_long"
    return None


def collect(
    out: str | Path,
    *,
    episodes: int,
    world_config: Any = None,
    demonstrator: str = "scripted",
    settings: Mapping[str, Any] | None = None,
    seed: int = 0,
    checkpoint: str | None = None,
    epsilon: float = 0.1,
    overhead: bool = False,
    keep_unreached: bool = False,
    drives_per_reset: int | None = 50,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    progress: bool = True,
    world_factory: Callable[[Any], Any] = default_world,
    goal_source_factory: GoalSourceFactory = default_goal_source,
) -> CollectResult:
    """Drive `episodes` times and append every kept drive to the dataset at `out` (created if missing).

    The dataset is opened (and checked) before anything is built, so a bad `out` costs nothing.
    KeyboardInterrupt stops the collection with what was committed kept; the result then says so.
    """
    from herd.io.progress import ProgressBar

    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    if demonstrator not in DEMONSTRATORS:
        raise ValueError(f"unknown demonstrator {demonstrator!r}; known: {', '.join(sorted(DEMONSTRATORS))}")
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"epsilon must be in [0, 1], got {epsilon}")
    if drives_per_reset is not None and drives_per_reset < 1:
        raise ValueError(f"drives_per_reset must be at least 1 or null, got {drives_per_reset}")
    if checkpoint is not None and not Path(checkpoint).exists():
        raise ValueError(f"checkpoint {checkpoint} does not exist")
    if getattr(world_config, "layout", None) is not None:
        from herd.world.layout import resolve_layout_name

        resolve_layout_name(world_config.layout, np.random.RandomState(0))  # an unknown layout: fail now
    checkpoint = checkpoint or None  # `checkpoint=` on the command line: none
    settings = dict(settings or {})
    if settings.pop("overhead", overhead) != overhead:
        raise ValueError("the overhead channel is the dataset's option: set overhead=true, not settings.overhead")
    started = time.perf_counter()
    # Check the dataset and build everything before writing, so bad input leaves `out` as it was.
    first = 0 if is_blank(Path(out)) else DemoStorage.open(out).count
    world_ss, goal_ss = np.random.SeedSequence([int(seed), first]).spawn(2)
    demo = DEMONSTRATORS[demonstrator](overhead=bool(overhead), **settings)
    world = world_factory(world_config)
    goals = goal_source_factory(world_config, checkpoint, float(epsilon), np.random.default_rng(goal_ss))
    world_rng = np.random.default_rng(world_ss)
    storage = DemoStorage.open_for_append(out, overhead=overhead, chunk_size=chunk_size)
    try:
        if storage.count != first:
            raise DatasetError(
                f"{out} changed while the collection started ({first} -> {storage.count} demonstrations)"
            )
        layout_cfg = getattr(world_config, "layout", None)
        world_dict = asdict(world_config) if hasattr(world_config, "__dataclass_fields__") else world_config
        run = storage.add_run(
            {
                "source": demonstrator,  # the registry name (schema.SOURCES)
                "settings": _jsonable(dict(getattr(demo, "settings", {}) or {})),
                "checkpoint": None if checkpoint is None else str(Path(checkpoint).resolve()),
                "epsilon": float(epsilon),
                "seed": int(seed),
                "layout": layout_cfg,
                "world_config": _jsonable(world_dict),
                "episodes": int(episodes),
                "drives_per_reset": drives_per_reset,
                "keep_unreached": bool(keep_unreached),
                "started": datetime.now(UTC).isoformat(timespec="seconds"),
            }
        )
        dropped = dict.fromkeys(("too_short", "too_long", "unreached", "discarded"), 0)
        kept, resets, interrupted = 0, 0, False
        info_sums: dict[str, list[float]] = {}
        world_seed, drives_here = None, 0
        bar = ProgressBar(range(episodes), desc="collect", unit="drive", disable=not progress, dynamic_ncols=True)
        try:
            for _ in bar:
                if world_seed is None or _episode_over(world) or (drives_per_reset and drives_here >= drives_per_reset):
                    world_seed = int(world_rng.integers(2**31 - 1))
                    world.reset(seed=world_seed)
                    resets, drives_here = resets + 1, 0
                goal = np.asarray(goals(world), dtype=np.float64)
                drive = demo.drive(world, goal)
                drives_here += 1
                if drive is not None:
                    for k, v in drive.info.items():
                        if isinstance(v, int | float | np.number | bool | np.bool_) and math.isfinite(float(v)):
                            info_sums.setdefault(k, []).append(float(v))
                reason = drop_reason(drive, keep_unreached)
                if reason is None:
                    layout = getattr(getattr(world, "layout", None), "name", layout_cfg)
                    record = Demonstration.from_drive(
                        drive, world_seed=world_seed, drive_index=drives_here - 1, layout=layout
                    )
                    storage.append(record, run)
                    kept += 1
                else:
                    dropped[reason] += 1
                bar.set_postfix(kept=kept, dropped=sum(dropped.values()), refresh=False)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            bar.close()
        return CollectResult(
            out=str(Path(out).resolve()),
            episodes=int(episodes),
            kept=kept,
            dropped=dropped,
            stored=storage.count,
            seconds=time.perf_counter() - started,
            run=run,
            resets=resets,
            interrupted=interrupted,
            info_means={k: float(np.mean(v)) for k, v in info_sums.items()},
        )
    finally:
        storage.close()


def run(cfg: Any, **factories: Any) -> int:
    """The command's body for a composed config: collect, print the outcome; 1 with one error line on bad input."""
    from omegaconf import OmegaConf

    from herd.envs import resolve_env_config

    try:
        if OmegaConf.is_missing(cfg, "out") or cfg.out in (None, ""):
            raise ValueError("out=<folder> is required: where the dataset is written (or appended to)")
        world_cfg, _, _ = resolve_env_config(OmegaConf.to_container(cfg.env, resolve=True))
        settings = OmegaConf.to_container(cfg.settings, resolve=True) if cfg.settings is not None else {}
        result = collect(
            cfg.out,
            episodes=int(cfg.episodes),
            world_config=world_cfg,
            demonstrator=str(cfg.demonstrator),
            settings=settings,
            seed=int(cfg.seed),
            checkpoint=None if cfg.checkpoint is None else str(cfg.checkpoint),
            epsilon=float(cfg.epsilon),
            overhead=bool(cfg.overhead),
            keep_unreached=bool(cfg.keep_unreached),
            drives_per_reset=None if cfg.drives_per_reset is None else int(cfg.drives_per_reset),
            chunk_size=int(cfg.chunk_size),
            progress=bool(cfg.progress_bar),
            **factories,
        )
    except (DatasetError, ValueError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    if result.info_means:
        print("per drive (mean): " + ", ".join(f"{k} {v:.3g}" for k, v in sorted(result.info_means.items())))
    print(result.line())
    return 130 if result.interrupted else 0


def main() -> None:
    """The command (`python -m herd.collect`, `herd-collect`): herd's --help page, a typo'd key or option
    named with the closest valid ones (Hydra would suggest adding a key with `+`), then Hydra's main."""
    import hydra
    from hydra._internal.utils import get_args_parser

    from herd.io.override_typos import exit_on_override_typos

    known, _ = get_args_parser().parse_known_args(sys.argv[1:])
    if known.help:
        from herd.training.cli_help import collect_help_text

        print(collect_help_text(DEMONSTRATORS))
        return
    exit_on_override_typos(PROG, "collect")

    @hydra.main(version_base="1.3", config_path="../conf", config_name="collect")
    def _main(cfg) -> None:
        from herd.io.threads import set_threads

        set_threads(cfg.threads, "threads")  # auto: one per process (the Q policy of checkpoint= runs on torch)
        code = run(cfg)
        if code:
            sys.exit(code)

    _main()


if __name__ == "__main__":
    main()
