"""The main job end to end on a CPU in minutes (`make run` = `python -m herd.quickstart`).

Six stages, with the lite networks, shortened schedules and one small room (small_empty):
  1. train the high level: SAM (shortest-path low level, cumulative progress reward);
  2. collect scripted demonstrations (large_empty rooms, as the reference's demonstrations);
  3. train the diffusion low level on them;
  4. fine-tune HeRD from the SAM Q-network: max-box progress, step-distance penalty, the diffusion low
     level in the loop;
  5. evaluate HeRD and SAM on the same seeded rooms (herd.tables: Table I's rows sam and herd);
  6. print that table, with a GIF of each policy's first episode.
Each stage lives in its own folder under --out; running again resumes a stage that was stopped and skips
one that is done. The schedules are for showing that the whole path works, not for the paper's numbers
(experiments/ has the longer runs): `--scale` multiplies every training schedule.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

PROG = "python -m herd.quickstart"
LAYOUT = "small_empty"


@dataclass(frozen=True)
class Schedule:
    """Training lengths of the stages (env steps for the DQN stages, optimizer steps for the diffusion one)."""

    sam_steps: int = 5000  # after the uniform warm-up
    sam_warmup: int = 1000  # the reference's learning_starts
    demos: int = 300  # drives attempted
    diffusion_steps: int = 1000
    herd_steps: int = 1500  # after 200 warm-up steps at the fine-tuning epsilon
    episodes: int = 10  # evaluation episodes per policy, on shared seeds

    def scaled(self, factor: float) -> Schedule:
        def grow(n: int) -> int:
            return max(1, round(n * factor))

        return Schedule(
            grow(self.sam_steps),
            grow(self.sam_warmup),
            grow(self.demos),
            grow(self.diffusion_steps),
            grow(self.herd_steps),
            self.episodes,
        )


COMMON = ("run.threads=1", "logger=csv")  # one thread: steadier on shared cores, same result on any core count


def stage_overrides(out: Path, s: Schedule) -> dict[str, list[str]]:
    """The Hydra overrides of the three training stages (what `python -m herd.train` would be given)."""
    sam, demos, diffusion = out / "sam", out / "demos", out / "diffusion"
    return {
        "sam": [
            "+experiment=sam",
            f"env={LAYOUT}",
            f"trainer.total_steps={s.sam_steps}",
            f"trainer.learning_starts={s.sam_warmup}",
            "run.eval_every=0",
            "eval.episodes=0",
            *COMMON,
        ],
        "diffusion": [
            "+experiment=diffusion",
            f"trainer.dataset={demos}",
            f"trainer.total_steps={s.diffusion_steps}",
            f"trainer.warmup_steps={min(500, max(1, s.diffusion_steps // 10))}",
            "run.eval_every=250",
            *COMMON,
        ],
        "herd": [
            "+experiment=herd",
            f"env={LAYOUT}",
            f"trainer.init_qnet={sam}",
            f"policy.checkpoints.diffusion={diffusion}/checkpoints/best",
            "trainer.eps_init=0.1",  # fine-tuning: explore around the SAM policy, not from uniform
            "trainer.warmup=policy",  # ... also in the warm-up
            "trainer.learning_starts=200",
            "trainer.eps_steps=1000",
            f"trainer.total_steps={s.herd_steps}",
            "run.eval_every=0",
            "eval.episodes=0",
            *COMMON,
        ],
    }


def compose(config_name: str, overrides: list[str]):
    """A config of conf/ as the command line would compose it (Hydra's compose API)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    with initialize_config_dir(config_dir=str(Path(__file__).resolve().parents[1] / "conf"), version_base="1.3"):
        return hydra_compose(config_name, overrides=overrides)


def train_stage(name: str, overrides: list[str], run_dir: Path, progress: bool) -> dict:
    """Train (or resume, or find finished) one run in `run_dir`; returns herd.train's result."""
    from herd.train import train

    cfg = compose("config", [*overrides, f"run.progress_bar={str(progress).lower()}"])
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "overrides.json").write_text(json.dumps(overrides, indent=1) + "\n")
    return train(cfg, run_dir)


def collect_stage(out: Path, s: Schedule, progress: bool) -> None:
    """Scripted demonstrations into out/demos; a collection that did not finish is redone from scratch."""
    from herd.collect import run as collect_run

    demos, done = out / "demos", out / "demos.done"
    if done.is_file():
        print(f"  done before: {done.read_text().strip()}")
        return
    if demos.exists():
        shutil.rmtree(demos)  # an interrupted quick-start collection: cheap to redo
    cfg = compose("collect", [f"out={demos}", f"episodes={s.demos}", f"progress_bar={str(progress).lower()}"])
    code = collect_run(cfg)
    if code:
        raise SystemExit(f"{PROG}: error: the demonstration collection failed (exit {code})")
    done.write_text(f"{s.demos} drives attempted into {demos}\n")


def run(out: Path, schedule: Schedule, progress: bool = True) -> dict:
    """All six stages; returns {stage: seconds} and the pooled evaluation."""
    from herd.evaluation.paper_tables import make_tables

    overrides = stage_overrides(out, schedule)
    times: dict[str, float] = {}
    steps = [
        ("sam", f"train the high level: SAM on {LAYOUT}, {schedule.sam_steps} steps after the warm-up"),
        ("demos", f"collect {schedule.demos} scripted demonstrations"),
        ("diffusion", f"train the diffusion low level, {schedule.diffusion_steps} steps"),
        ("herd", f"fine-tune HeRD from the SAM Q-network with the diffusion low level, {schedule.herd_steps} steps"),
    ]
    for i, (name, what) in enumerate(steps, 1):
        print(f"[{i}/6] {what} -> {out / name}", flush=True)
        started = time.perf_counter()
        if name == "demos":
            collect_stage(out, schedule, progress)
        else:
            result = train_stage(name, overrides[name], out / name, progress)
            if not result.get("finished"):
                raise SystemExit(f"{PROG}: stage {name} stopped before its end; run again to resume it")
        times[name] = time.perf_counter() - started
    print(
        f"[5/6] evaluate HeRD and SAM on the same {schedule.episodes} seeded {LAYOUT} rooms, "
        "[6/6] then the table (and a GIF of each policy's first episode)",
        flush=True,
    )
    started = time.perf_counter()
    results = out / "results"
    pooled = make_tables(
        [out / "sam", out / "herd"],
        results,
        episodes=schedule.episodes,
        seed=1,
        which="last",
        videos=1,
        layouts=[LAYOUT],
        curves=("sam", "herd"),
        progress=progress,
        tables=("table1",),
    )
    times["evaluate"] = time.perf_counter() - started
    (results / "stage_seconds.json").write_text(json.dumps({k: round(v, 1) for k, v in times.items()}, indent=1))
    print("stage times (s): " + ", ".join(f"{k} {v:.0f}" for k, v in times.items()))
    return {"seconds": times, "pooled": pooled}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--out", type=Path, default=Path("runs/quickstart"), help="stage folders (default: %(default)s)"
    )
    parser.add_argument("--scale", type=float, default=1.0, help="multiply every training schedule (default: 1)")
    parser.add_argument("--episodes", type=int, default=Schedule.episodes, help="evaluation episodes per policy")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    if args.scale <= 0:
        parser.error(f"--scale must be positive, got {args.scale}")
    if args.episodes < 1:
        parser.error(f"--episodes must be positive, got {args.episodes}")
    schedule = Schedule(episodes=args.episodes).scaled(args.scale)
    started = time.perf_counter()
    run(args.out, schedule, progress=not args.no_progress)
    print(f"quick start done in {(time.perf_counter() - started) / 60:.1f} min; results in {args.out / 'results'}")


if __name__ == "__main__":
    sys.exit(main())
