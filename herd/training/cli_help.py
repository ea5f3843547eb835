"""The pages `python -m herd.train --help` and `python -m herd.collect --help` print: experiments or
demonstrators, config groups, launchers, main keys and examples, read from conf/ itself so that they list
what is there (Hydra's own page prints the whole config and the private `_world` and `_herd_base`; it
stays available as `--hydra-help` and `--cfg job`).
"""

from __future__ import annotations

import re
import textwrap
from collections.abc import Callable, Mapping
from pathlib import Path

from herd.io.override_typos import PLUGIN_LAUNCHERS, SWEEP_EXTRA, installed, public_options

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
    ("run.threads=auto", "torch CPU threads: auto = 1 per process, N, or 0 = torch's default (all cores)"),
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


_options = public_options  # a group's options without the private `_world`, `_herd_base`


def _first_comment(path: Path) -> str:
    for line in path.read_text().splitlines():
        if line.startswith("#") and "@package" not in line:
            return line.lstrip("# ").rstrip(":")
    return ""


def launchers(conf: Path = CONF) -> list[str]:
    """The sweep launchers `-m hydra/launcher=NAME` takes: Hydra's basic, joblib and conf/'s submitit
    presets, the last two marked when the `sweep` extra that provides them is not installed."""
    missing = f" (needs the sweep extra: {SWEEP_EXTRA})"
    joblib = "" if installed(PLUGIN_LAUNCHERS["joblib"]) else missing
    submitit = "" if installed(PLUGIN_LAUNCHERS["submitit_local"]) else missing
    return [
        "basic (default: one job after another)",
        f"joblib (hydra.launcher.n_jobs=N in parallel){joblib}",
        *(f"{name} (submitit){submitit}" for name in _options(conf / "hydra" / "launcher")),
    ]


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


COLLECT_PROG = "python -m herd.collect"
# one line per demonstrator of herd.collect.DEMONSTRATORS (another shows its factory's docstring); names
# that share a factory share a line
DEMONSTRATORS = {
    "avoid": "plans a smooth path around the boxes to each goal and drives it",
    "scripted": "plans a smooth path around the boxes to each goal and drives it",
    "strategic": "simulates candidate drives and pushes boxes on the way when that pays (the paper's human)",
    "teleop": "you drive, in a pygame window (pip install -e '.[teleop]')",
}
COLLECT_EXAMPLES = (
    "python -m herd.collect out=data/demos episodes=1000 seed=0",
    "python -m herd.collect out=data/demos checkpoint=RUN   # the goals from a run's Q policy (epsilon-greedy)",
    "python -m herd.collect out=data/demos_columns env=large_columns episodes=200",
    "python -m herd.collect --cfg job out=data/demos   # the composed config; nothing runs",
)
_KEY_LINE = re.compile(r"^(\w+): (.*?)(?:\s+#\s*(.*))?$")  # a top-level `key: value  # comment` of a conf file


def config_keys(path: Path, skip: tuple[str, ...] = ("defaults", "hydra", "env")) -> list[tuple[str, str, str]]:
    """(key, default, comment) of each top-level scalar key of a conf file, in the file's order."""
    keys = []
    for line in path.read_text().splitlines():
        match = _KEY_LINE.match(line)
        if match and match.group(1) not in skip and match.group(2):
            value = "<required>" if match.group(2) == "???" else match.group(2)
            keys.append((match.group(1), value, match.group(3) or ""))
    return keys


def collect_help_text(demonstrators: Mapping[str, Callable], conf: Path = CONF) -> str:
    """herd.collect's page, for its registry of demonstrators (name -> factory)."""
    names: dict[int, list[str]] = {}  # factory -> its names, in sorted order
    for name in sorted(demonstrators):
        names.setdefault(id(demonstrators[name]), []).append(name)
    rows = []
    for same in names.values():
        doc = (demonstrators[same[0]].__doc__ or "").strip().splitlines()
        what = next((DEMONSTRATORS[n] for n in same if n in DEMONSTRATORS), doc[0] if doc else "")
        rows.append(f"  {' | '.join(same):<20} {what}".rstrip())
    keys = [f"  {f'{key}={value}':<33} {what}".rstrip() for key, value, what in config_keys(conf / "collect.yaml")]
    return "\n".join(
        [
            f"usage: {COLLECT_PROG} out=DIR [demonstrator=NAME] [env=ROOM] [KEY=VALUE ...]",
            "",
            "Collect demonstrations for the diffusion low level (Hydra config: conf/collect.yaml). One episode is",
            "one drive to one goal; each kept drive is appended to the dataset at out= at once. The same seed into",
            "an empty out gives the same dataset; running again with the same out adds new rooms to it.",
            "",
            "demonstrators (demonstrator=NAME):",
            *rows,
            "",
            "rooms (env=NAME; default large_empty, the reference's demonstration room):",
            f"  {', '.join(_options(conf / 'env'))}",
            "",
            "keys:",
            *keys,
            "",
            "examples:",
            *(f"  {line}" for line in COLLECT_EXAMPLES),
            "",
            f"The full config: {COLLECT_PROG} --cfg job [overrides]; Hydra's own options: {COLLECT_PROG} --hydra-help.",
        ]
    )
