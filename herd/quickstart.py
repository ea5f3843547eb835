"""The main job end to end on a CPU in minutes (`make run` = `python -m herd.quickstart`).

Six stages, with the lite networks, short schedules and one small room (small_empty):
  1. train the high level: SAM (shortest-path low level, cumulative progress reward);
  2. collect scripted demonstrations (large_empty rooms, as the reference's demonstrations);
  3. train the diffusion low level on them;
  4. fine-tune HeRD from the SAM Q-network: max-box progress, step-distance penalty, the diffusion low
     level in the loop;
  5. evaluate those two and the shipped full-schedule checkpoints (herd.evaluation.shipped: SAM trained in
     small_empty and the paper's generalized HeRD trained in large rooms, both on the reference's schedule;
     copied to OUT/shipped first, as nothing may write into experiments/) on the same seeded rooms;
  6. write one Table I: the quick rows, the shipped rows, the paper's numbers beside each; a GIF of each
     policy's first episode and a side-by-side GIF (SAM | HeRD) of the shipped pair on one room.
Each stage lives in its own folder under --out; running again resumes a stage that was stopped and skips
one that is done, and evaluations already made are reused. The quick schedules show that every stage
trains for real, not the paper's numbers: the shipped rows show what the full schedules give, and
`--scale` multiplies every training schedule. `--no-shipped` leaves the shipped rows out.

Schedule FAST (issue 21, the default) against ISSUE_11 (issue 11's, `--schedule issue11`): ISSUE_11 took
10.9 min on the 2-core CPU (experiments/quickstart/: SAM 336 s, demos 6, diffusion 120, HeRD 138,
evaluation 54) and 23 min with the install on a fresh clone in issue 21's try, which asks for at most
half of that: about 7 to 8 min for the job, now with two more rows to evaluate. Training costs the time,
so FAST shortens every training stage, each still a real run that resumes: SAM 500 warm-up + 1,000
learning steps (was 1,000 + 5,000; each learning step is a Double DQN update), the diffusion low level
300 optimizer steps (was 1,000), HeRD 100 warm-up + 400 fine-tuning steps (was 200 + 1,500); the 300
demonstration drives stay (6 s). The evaluation plays 5 episodes per policy (was 10): the two shipped
rows take the place of the quick rows' second five episodes, and a shipped episode ends sooner (every
box in about 100 steps). At ISSUE_11's stage rates FAST with its shipped rows is about a third of
ISSUE_11's time: an estimate from those rates, not timed. The quick rows learn less than ISSUE_11's
did; they show that every stage runs, the shipped rows what the stages give on their full schedules.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the stages import torch and the rest when they run: --help stays instant
    from herd.evaluation.comparison import Group

PROG = "python -m herd.quickstart"
LAYOUT = "small_empty"


@dataclass(frozen=True)
class Schedule:
    """Training lengths of the stages (env steps for the DQN stages, optimizer steps for the diffusion one)."""

    sam_steps: int = 1000  # after the uniform warm-up
    sam_warmup: int = 500  # learning_starts (the reference's: 1,000)
    demos: int = 300  # drives attempted
    diffusion_steps: int = 300
    herd_steps: int = 400  # after the warm-up at the fine-tuning epsilon
    herd_warmup: int = 100
    episodes: int = 5  # evaluation episodes per policy, on shared seeds

    def scaled(self, factor: float) -> Schedule:
        """Every training length times `factor` (at least 1); the evaluation episodes as they are."""

        def grow(n: int) -> int:
            return max(1, round(n * factor))

        return Schedule(
            grow(self.sam_steps),
            grow(self.sam_warmup),
            grow(self.demos),
            grow(self.diffusion_steps),
            grow(self.herd_steps),
            grow(self.herd_warmup),
            self.episodes,
        )


FAST = Schedule()  # issue 21's default: the shipped rows included, aimed at under half of ISSUE_11's time
ISSUE_11 = Schedule(5000, 1000, 300, 1000, 1500, 200, 10)  # issue 11's default: 10.9 min before the shipped rows
SCHEDULES = {"fast": FAST, "issue11": ISSUE_11}


# one thread and the synchronous loop (not run.collector=auto's choice by core count): steadier on shared
# cores, the same result on any core count
COMMON = ("run.threads=1", "run.collector=sync", "logger=csv")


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
            f"trainer.learning_starts={s.herd_warmup}",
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


def schedule_text(warmup: int, steps: int, learning: str = "learning") -> str:
    """'1,500 steps: 500 warm-up + 1,000 learning': what the stage line, its progress bar (whose total
    counts the warm-up) and the table's row all say, so that none shows another number."""
    return f"{warmup + steps:,} steps: {warmup:,} warm-up + {steps:,} {learning}"


def stage_texts(s: Schedule) -> dict[str, str]:
    """The schedule of each training stage, in the words of its [i/6] line and of its table row."""
    return {
        "sam": schedule_text(s.sam_warmup, s.sam_steps),
        "diffusion": f"{s.diffusion_steps:,} steps",
        "herd": schedule_text(s.herd_warmup, s.herd_steps, "fine-tuning"),
    }


def quick_group(out: Path, s: Schedule) -> Group:
    """The runs just trained: their last checkpoints (no periodic evaluation chose a best)."""
    from herd.evaluation.comparison import Group

    texts = stage_texts(s)
    labels = {"sam": f"SAM (quick, {texts['sam']})", "herd": f"HeRD (quick, from SAM, {texts['herd']})"}
    note = f"Quick rows: the runs this command trained ({out / 'sam'}, {out / 'herd'}), their last checkpoints."
    return Group("quick", [out / "sam", out / "herd"], labels, which="last", curves=True, note=note)


def shipped_group(out: Path) -> Group | None:
    """The shipped checkpoints, copied into out/shipped; None (with a note) where the repository lacks them."""
    from herd.evaluation import shipped
    from herd.evaluation.comparison import Group

    absent = shipped.missing()
    if absent:
        print(f"note: shipped rows left out: no checkpoint at {', '.join(absent)} (not a clone of the repository?)")
        return None
    runs = shipped.copy_shipped(out / "shipped")
    labels = {s.name: s.label for s in shipped.ROWS}
    return Group("shipped", [runs[s.name] for s in shipped.ROWS], labels, note=shipped.footnote(runs))


def shipped_gif(group: Group, results: Path) -> Path | None:
    """results/shipped_sam_vs_herd.gif: the shipped SAM and HeRD on the first room, side by side, shrunk."""
    from herd.evaluation.paper_tables import videos_of
    from herd.evaluation.side_by_side import side_by_side

    target = results / "shipped_sam_vs_herd.gif"
    gifs = {p.experiment: [g for g in videos_of(p.out_dir) if g.endswith("_ep00.gif")] for p in group.plans}
    if not all(gifs.get(name) for name in ("sam", "herd")):
        print(f"note: {target.name} not written: the shipped evaluations hold no GIF of episode 0")
        return None
    sources = [gifs["sam"][0], gifs["herd"][0]]
    if not target.is_file() or target.stat().st_mtime < max(Path(g).stat().st_mtime for g in sources):
        side_by_side(sources, ["SAM (shipped)", "HeRD (shipped)"], target)  # made again only when they are new
    return target


def next_steps(out: Path) -> list[str]:
    """The three commands a newcomer runs next, with what each does."""
    runs = out / "shipped" if (out / "shipped" / "herd").is_dir() else out  # the quick runs with --no-shipped
    kind = "shipped" if runs != out else "quick"
    herd = f"{runs}/herd/checkpoints/best" if kind == "shipped" else f"{out}/herd"
    return [
        f"# HeRD on the paper's schedule (60k steps on large rooms; hours on a CPU), the {kind} diffusion low level:",
        f"python -m herd.train +experiment=herd policy.checkpoints.diffusion={runs}/diffusion/checkpoints/best",
        f"# evaluate a checkpoint (the {kind} HeRD) on 20 seeded small_empty rooms, beside random goals:",
        f"python -m herd.evaluate {herd} --layout small_empty --episodes 20 --baseline random --out {out}/eval_herd",
        "# a sweep, SAM on two rooms x two training seeds (hydra/launcher=joblib: side by side), and its table:",
        "python -m herd.train -m +experiment=sam env=small_empty,small_columns seed=0,1 run.threads=1"
        " && python -m herd.tables runs/sam/* --out results/tables",
    ]


def run(out: Path, schedule: Schedule, progress: bool = True, with_shipped: bool = True) -> dict:
    """All six stages; returns {stage: seconds} and the table's rows."""
    from herd.evaluation.comparison import evaluate_groups, rows_of, write_comparison
    from herd.evaluation.paper_tables import TablesError

    overrides = stage_overrides(out, schedule)
    times: dict[str, float] = {}
    texts = stage_texts(schedule)
    steps = [
        ("sam", f"train the high level: SAM on {LAYOUT}, {texts['sam']}"),
        ("demos", f"collect {schedule.demos} scripted demonstrations"),
        ("diffusion", f"train the diffusion low level, {texts['diffusion']}"),
        ("herd", f"fine-tune HeRD from the SAM Q-network with the diffusion low level, {texts['herd']}"),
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
    started = time.perf_counter()
    groups = [quick_group(out, schedule)]
    which = "HeRD and SAM"
    if with_shipped:
        print(f"copying the shipped checkpoints to {out / 'shipped'}", flush=True)
        group = shipped_group(out)
        if group is not None:
            groups.append(group)
            which = "the quick and the shipped HeRD and SAM"
    print(f"[5/6] evaluate {which} on the same {schedule.episodes} seeded {LAYOUT} rooms", flush=True)
    try:
        notes = evaluate_groups(groups, schedule.episodes, seed=1, videos=1, layouts=[LAYOUT], progress=progress)
    except TablesError as err:
        raise SystemExit(f"{PROG}: error: {err} (or use another --out)") from None
    times["evaluate"] = time.perf_counter() - started
    started = time.perf_counter()
    results = out / "results"
    print("[6/6] one table of every row, with the paper's numbers, and the GIFs", flush=True)
    text = write_comparison(groups, results, schedule.episodes, seed=1, layouts=[LAYOUT], notes=notes)
    gif = shipped_gif(groups[1], results) if len(groups) > 1 else None
    times["table"] = time.perf_counter() - started
    (results / "stage_seconds.json").write_text(json.dumps({k: round(v, 1) for k, v in times.items()}, indent=1))
    print("\n" + text)
    print(f"results in {results}:")
    print("  table1.md, table1.csv   the table above; runs.json: which checkpoint and eval folder gave each row")
    if gif is not None:
        print(f"  {gif.name}  SAM | HeRD, shipped, on the first room")
    if (results / "curves.png").is_file():
        print("  curves.png   boxes per training episode of the quick runs")
    print("  stage_seconds.json   how long each stage took")
    print(f"stages in {out}/{{sam,demos,diffusion,herd}}; each run's evaluation and GIF in its eval/ folder", end="")
    print(f"; the shipped copies in {out / 'shipped'}" if len(groups) > 1 else "")
    print("stage times (s): " + ", ".join(f"{k} {v:.0f}" for k, v in times.items()))
    print("next:\n" + "\n".join(f"  {line}" for line in next_steps(out)))
    return {"seconds": times, "rows": rows_of(groups, [LAYOUT])}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--out", type=Path, default=Path("runs/quickstart"), help="stage folders (default: %(default)s)"
    )
    parser.add_argument(
        "--schedule", choices=sorted(SCHEDULES), default="fast", help="the training lengths (default: %(default)s)"
    )
    parser.add_argument("--scale", type=float, default=1.0, help="multiply every training schedule (default: 1)")
    parser.add_argument("--episodes", type=int, help=f"evaluation episodes per policy (default: {FAST.episodes})")
    parser.add_argument("--no-shipped", action="store_true", help="leave the shipped checkpoints' rows out")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    if args.scale <= 0:
        parser.error(f"--scale must be positive, got {args.scale}")
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes must be positive, got {args.episodes}")
    schedule = SCHEDULES[args.schedule].scaled(args.scale)
    if args.episodes is not None:
        schedule = replace(schedule, episodes=args.episodes)
    from herd.io.threads import set_threads

    set_threads(1)  # as the stages train (COMMON): the evaluations here too, when the stages are already done
    started = time.perf_counter()
    run(args.out, schedule, progress=not args.no_progress, with_shipped=not args.no_shipped)
    print(f"quick start done in {(time.perf_counter() - started) / 60:.1f} min; results in {args.out / 'results'}")


if __name__ == "__main__":
    sys.exit(main())
