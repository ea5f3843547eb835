"""The page `python -m herd.train --help` prints: the experiments, config groups, launchers, main keys and
examples, read from conf/ itself so that it lists what is there (Hydra's own page prints the whole config
and the private `_world` and `_herd_base`; it stays available as `--hydra-help` and `--cfg job`).
"""

from __future__ import annotations

import importlib.util
import textwrap
from pathlib import Path

CONF = Path(__file__).resolve().parents[2] / "conf"  # <repo>/herd/training/cli_help.py
PROG = "python -m herd.train"

# one line per experiment (a file without one here shows the first line of its own comment)
EXPERIMENTS = {
    "sam": "the Spatial Action Maps baseline, per room (Table I); env=NAME picks the room",
    "herd": "HeRD: the Q policy with the diffusion low level in the loop (Table I); needs a diffusion run",
    "diffusion": "the diffusion low level alone, on demonstrations (python -m herd.collect out=data/demos)",
    "no_diffusion": "ablation (Table II): HeRD's high level with the shortest path only",
    "only_diffusion": "ablation (Table II): every path a diffusion path, pushes included",
    "cumulative_progress": "ablation (Table II): HeRD with SAM's cumulative progress reward",
    "no_step_penalty": "ablation (Table II): HeRD without the step-distance penalty",
}
# the keys most runs set, with what they do (their defaults: python -m herd.train --cfg job)
MAIN_KEYS = (
    ("seed=0", "the training seed (env resets, network init)"),
    ("device=auto", "auto | cpu | cuda"),
    ("trainer.total_steps=N", "env steps (DQN) or optimizer steps (diffusion)"),
    ("trainer.init_qnet=RUN", "start from another run's Q-network (e.g. HeRD from SAM)"),
    ("policy.checkpoints.diffusion=RUN", "the diffusion low level HeRD runs with (qnet: the Q-network)"),
    ("run.threads=N", "torch CPU threads (0: torch's default)"),
    ("run.max_wall_minutes=M", "stop cleanly at the next episode end after M minutes (resumable)"),
    ("run.collector=auto", "auto: the updates in a learner process on 2+ cores (overlap), else sync"),
    ("eval.episodes=20", "final greedy test episodes per layout (eval.layouts)"),
)
EXAMPLES = (
    "python -m herd.train +experiment=sam env=small_columns seed=1",
    "python -m herd.train +experiment=diffusion && python -m herd.train +experiment=herd",
    "python -m herd.train +experiment=herd qnet=paper diffusion=paper device=cuda run.threads=0",
    "python -m herd.train -m hydra/launcher=joblib +experiment=sam env=small_empty,small_columns seed=0,1,2",
    "python -m herd.train --cfg job +experiment=herd   # the composed config; nothing runs",
)


def _options(group: Path) -> list[str]:
    """A group's options, without the private ones (`_world`, `_herd_base`: parts other options include)."""
    return sorted(p.stem for p in group.glob("*.yaml") if not p.stem.startswith("_"))


def _first_comment(path: Path) -> str:
    for line in path.read_text().splitlines():
        if line.startswith("#") and "@package" not in line:
            return line.lstrip("# ").rstrip(":")
    return ""


def launchers(conf: Path = CONF) -> list[str]:
    """The sweep launchers `-m hydra/launcher=NAME` takes: Hydra's basic, joblib if installed, conf/'s own."""
    names = ["basic (default: one job after another)"]
    if importlib.util.find_spec("hydra_plugins.hydra_joblib_launcher") is not None:
        names.append("joblib (hydra.launcher.n_jobs=N in parallel)")
    names += [f"{name} (submitit)" for name in _options(conf / "hydra" / "launcher")]
    return names


def help_text(conf: Path = CONF) -> str:
    """The whole page."""
    experiments = []
    for name in _options(conf / "experiment"):
        what = EXPERIMENTS.get(name) or textwrap.shorten(_first_comment(conf / "experiment" / f"{name}.yaml"), 80)
        experiments.append(f"  {name:<20} {what}")
    groups = [
        f"  {group.name:<10} {', '.join(_options(group))}"
        for group in sorted(p for p in conf.iterdir() if p.is_dir() and p.name not in ("experiment", "hydra"))
    ]
    keys = [f"  {key:<33} {what}" for key, what in MAIN_KEYS]
    return "\n".join(
        [
            f"usage: {PROG} [+experiment=NAME] [GROUP=OPTION ...] [KEY=VALUE ...] [-m]",
            "",
            "Train a policy (Hydra config in conf/). The run folder, runs/<name>/<overrides>, is a function of the",
            "overrides, so the same command resumes from its last checkpoint; pass it back unquoted to any key",
            "that takes a run (trainer.init_qnet, policy.checkpoints.*, herd.collect checkpoint=).",
            "",
            "experiments (+experiment=NAME):",
            *experiments,
            "",
            "config groups (GROUP=OPTION; diffusion comes with the HeRD and diffusion experiments):",
            *groups,
            "",
            "sweeps (-m, comma-separated values; -m hydra/launcher=NAME):",
            *(f"  {name}" for name in launchers(conf)),
            "",
            "main keys:",
            *keys,
            "",
            "examples:",
            *(f"  {line}" for line in EXAMPLES),
            "",
            f"The full config: {PROG} --cfg job [overrides]; Hydra's own options: {PROG} --hydra-help.",
        ]
    )
