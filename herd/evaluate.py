"""Evaluate a trained checkpoint (and baselines) on fixed seeds; write episodes.csv, summary.json, a table.

    python -m herd.evaluate runs/sam/+experiment=sam,env=small_empty --episodes 20 --baseline random

The policy is rebuilt by the policy registry from the config stored in the checkpoint (its `policy.type`);
a component trained elsewhere comes from `--component NAME=FOLDER`. Every policy compared sees the same
layouts (one seeded stream per layout, reference protocol). Results go to one folder per checkpoint,
`<run>/eval/step_XXXXXXXX/` (`<run>/eval/best_step_XXXXXXXX/` for `best`), or `--out`; a folder that
already holds results is refused unless `--overwrite` is given.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from omegaconf import OmegaConf

from herd.envs import LAYOUTS, resolve_env_config
from herd.evaluation.episodes import Policy, run_episodes, table, write_results
from herd.policies.registry import POLICY_TYPES, load_policy, make_policy, policy_type_of
from herd.progress import ProgressBar
from herd.training.builders import set_threads
from herd.training.checkpoint import CheckpointError, resolve_checkpoint
from herd.world.config import WorldConfig

BASELINES = tuple(name for name, spec in POLICY_TYPES.items() if not spec.components)  # need no training
RESULTS = ("episodes.csv", "summary.json", "table.md", "videos")  # what write_results and the GIFs leave
PROG = "python -m herd.evaluate"


PROTOCOL_SEED = 1  # reference §12: the evaluation stream seed whose results take the plain folder name


def default_out_dir(folder: Path, seed: int | None = None) -> Path:
    """`<run>/eval/<step folder name>`, and `<run>/eval/best_step_XXXXXXXX` for `best` (its step); another
    evaluation seed than the protocol's gets its own folder (`...+eval.seed=S`), so the two never collide."""
    name = folder.name.removeprefix(".old_")  # a step folder latest() found set aside by a killed save
    if name == "best":
        with contextlib.suppress(OSError, ValueError, KeyError):  # no readable score: plain `best`
            name = f"best_step_{int(json.loads((folder / 'score.json').read_text())['step']):08d}"
    if seed is not None and int(seed) != PROTOCOL_SEED:
        name = f"{name}+eval.seed={int(seed)}"
    return folder.parent.parent / "eval" / name


def parse_components(items: list[str]) -> dict[str, str]:
    """`NAME=FOLDER` strings as {component: folder}; one ValueError for a malformed one."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, folder = item.partition("=")
        if not sep or not name.strip() or not folder.strip():
            raise ValueError(f"--component expects NAME=FOLDER (e.g. diffusion=runs/diffusion/...), got {item!r}")
        out[name.strip()] = folder.strip()
    return out


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """`KEY=VALUE` strings (dotted keys, YAML values) as a dict; one ValueError for a malformed one."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set expects KEY=VALUE (e.g. env.controller.stop_rule=main), got {item!r}")
        out[key.strip()] = yaml.safe_load(value)
    return out


def apply_overrides(config: dict, overrides: dict[str, Any]) -> dict:
    """A copy of a checkpoint's config with existing dotted keys replaced (an unknown key is an error).

    Why: the same policy can then be evaluated under another world option, e.g. the other stop rule.
    """
    cfg = OmegaConf.create(config)
    for key, value in overrides.items():
        if OmegaConf.select(cfg, key, default=_MISSING) is _MISSING and not _world_field(key):
            raise ValueError(f"--set {key}: no such key in the checkpoint's config")
        OmegaConf.update(cfg, key, value, force_add=True)
    out = OmegaConf.to_container(cfg, resolve=True)
    for layout in out.get("eval", {}).get("layouts", []) or [out["env"]["layout"]]:
        resolve_env_config(out, layout=layout)  # a bad value fails here, before any episode
    return out


def _world_field(key: str) -> bool:
    """True for `env.<world option>`: checkpoints written before an option existed lack its key."""
    parts = key.split(".")
    if parts[0] != "env" or len(parts) < 2:
        return False
    node: Any = WorldConfig()
    for part in parts[1:]:
        if not hasattr(node, part):
            return False
        node = getattr(node, part)
    return True


_MISSING = object()


def checkpoint_label(name: str) -> str:
    """The policy's name in tables: `dqn` for a Q-network alone (as before the registry), else its type."""
    return "dqn" if name == "spatial_q" else name


def held_results(out_dir: Path) -> list[str]:
    """The result files (and the videos folder) already in `out_dir`."""
    return [name for name in RESULTS if (out_dir / name).exists()]


@dataclass
class Evaluation:
    """One evaluation with every input checked, so that nothing fails once episodes have started."""

    policies: dict[str, Policy]
    config: dict
    layouts: list[str]
    episodes: int
    seed: int
    videos: int
    out_dir: Path
    overwrite: bool = False

    def run(self, progress: bool = True, logger: Any | None = None, step: int = 0) -> dict[str, Any]:
        """Play every policy on every layout (a tqdm bar on stderr), write the results; returns the summary.

        Given a TorchRL logger, the video episodes also go to it (at `step`), as well as to GIFs.
        """
        if self.overwrite:  # asked for: no stale episode or GIF of the previous results stays beside the new
            for name in held_results(self.out_dir):
                path = self.out_dir / name
                shutil.rmtree(path) if path.is_dir() else path.unlink()
        env_cfg = OmegaConf.create(self.config)
        total = len(self.policies) * len(self.layouts) * self.episodes
        rows = []
        with ProgressBar(total=total, desc="episodes", unit="ep", disable=not progress, dynamic_ncols=True) as bar:
            for name, policy in self.policies.items():
                for layout in self.layouts:
                    bar.set_postfix(policy=name, layout=layout)
                    rows += run_episodes(
                        policy,
                        env_cfg,
                        layout,
                        self.episodes,
                        self.seed,
                        self.out_dir / "videos",
                        self.videos,
                        name,
                        on_episode=lambda: bar.update(1),
                        video_logger=logger,
                        video_step=step,
                    )
        return write_results(rows, self.out_dir)

    def written(self) -> str:
        """The line that says where the results are."""
        return f"results written to {self.out_dir} (episodes.csv, summary.json, table.md)"


def prepare(
    checkpoint: str | Path | None,
    layouts: list[str] | None = None,
    episodes: int | None = None,
    seed: int | None = None,
    baselines: tuple[str, ...] = (),
    out_dir: Path | None = None,
    videos: int | None = None,
    config: dict | None = None,
    overwrite: bool = False,
    overrides: dict[str, Any] | None = None,
    components: dict[str, str | Path] | None = None,
    policy_type: str | None = None,
) -> Evaluation:
    """Check everything an evaluation needs; raises ValueError, CheckpointError or FileExistsError.

    `overrides` replaces dotted keys of the stored config (`{"env.controller.stop_rule": "main"}`); the
    default output folder then names them. `components` gives parts of the checkpoint's policy type
    trained elsewhere (`{"diffusion": folder}`); `policy_type` replaces the checkpoint's `policy.type`.
    """
    if episodes is not None and episodes < 1:
        raise ValueError(f"episodes must be positive, got {episodes}")
    for name in baselines:
        if name not in BASELINES:
            raise ValueError(f"unknown baseline {name!r}; available: {', '.join(BASELINES)}")
    policies: dict[str, Policy] = {}
    default_folder = out_dir is None
    if checkpoint is not None:
        folder = resolve_checkpoint(checkpoint)
        loaded = load_policy(folder, components, policy_type)
        if not POLICY_TYPES[loaded.type].acts_in_env:
            raise ValueError(
                f"{folder} holds a {loaded.type} policy, which does not act in the env on its own; evaluate a "
                "type built from it, e.g. --policy-type q_diffusion --component qnet=RUN"
            )
        policies[checkpoint_label(loaded.type)] = loaded.module
        config = loaded.config
        out_dir = out_dir or default_out_dir(folder)
        if policy_type is not None and policy_type != policy_type_of(config) and default_folder:
            out_dir = out_dir.with_name(f"{out_dir.name}+policy.type={policy_type}")  # not the stored type's results
    if config is None:
        raise ValueError("evaluate needs a checkpoint or a config")
    if overrides:
        config = apply_overrides(config, overrides)
        if checkpoint is not None and default_folder:
            out_dir = out_dir.with_name(out_dir.name + "+" + ",".join(f"{k}={v}" for k, v in overrides.items()))
    ev = config.get("eval", {})
    layouts = list(layouts or ev.get("layouts", [config["env"]["layout"]]))
    for layout in layouts:
        if layout not in LAYOUTS:
            raise ValueError(f"unknown layout {layout!r}; available: {', '.join(LAYOUTS)}")
    if episodes is None:  # the run's eval.episodes (0 there only means that training skipped it), else 20
        episodes = int(ev.get("episodes", 0)) or 20
    seed = int(ev.get("seed", 1)) if seed is None else seed
    if checkpoint is not None and default_folder and seed != PROTOCOL_SEED:
        out_dir = out_dir.with_name(f"{out_dir.name}+eval.seed={seed}")  # as default_out_dir(folder, seed)
    videos = int(ev.get("videos", 0)) if videos is None else videos
    if videos < 0:
        raise ValueError(f"videos must be >= 0, got {videos}")
    out_dir = Path(out_dir or "outputs/eval")
    held = held_results(out_dir)
    interrupted = bool(held) and not {"episodes.csv", "summary.json"} & set(held)  # killed mid-way: GIFs only
    if held and not overwrite and not interrupted:
        raise FileExistsError(
            f"{out_dir} already holds results ({', '.join(held)}); replace them with --overwrite "
            "(herd.train: eval.overwrite=true) or write elsewhere with --out"
        )
    for name in baselines:
        policies[name] = make_policy(name, seed=seed)
    # the GIFs an interrupted evaluation left are not results: they are replaced with the rest
    return Evaluation(policies, config, layouts, episodes, seed, videos, out_dir, overwrite or interrupted)


def evaluate(
    checkpoint: str | Path | None,
    layouts: list[str] | None = None,
    episodes: int | None = None,
    seed: int | None = None,
    baselines: tuple[str, ...] = (),
    out_dir: Path | None = None,
    videos: int | None = None,
    config: dict | None = None,
    overwrite: bool = False,
    progress: bool = True,
    overrides: dict[str, Any] | None = None,
    components: dict[str, str | Path] | None = None,
    policy_type: str | None = None,
) -> dict[str, Any]:
    """Run the checkpoint's greedy policy and the named baselines; returns the summary."""
    plan = prepare(
        checkpoint,
        layouts,
        episodes,
        seed,
        baselines,
        out_dir,
        videos,
        config,
        overwrite,
        overrides,
        components,
        policy_type,
    )
    return plan.run(progress)


def add_threads_option(parser: argparse.ArgumentParser) -> None:
    """--threads for the evaluation CLIs: torch's default of one thread per core oversubscribes the cores
    when evaluations run side by side (two HeRD evaluations on 2 cores ran about 10x slower)."""
    parser.add_argument(
        "--threads",
        type=int,
        default=0,
        help="torch CPU threads (default 0: torch's, one per core); 1 when evaluations run side by side",
    )


def use_threads(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Apply --threads before any model is built; a negative count is a usage error."""
    if args.threads < 0:
        parser.error(f"--threads must be >= 0 (0: torch's default), got {args.threads}")
    set_threads(args.threads)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("checkpoint", help="a run folder, its checkpoints/ folder, a step_* or the best folder")
    parser.add_argument("--layout", action="append", choices=LAYOUTS, help="repeatable; default: eval.layouts")
    parser.add_argument("--episodes", type=int, help="per layout (default: the run's eval.episodes, 20)")
    parser.add_argument("--seed", type=int, help="evaluation stream seed (default: the run's eval.seed, 1)")
    parser.add_argument("--baseline", action="append", default=[], choices=BASELINES, help="also evaluate these")
    parser.add_argument("--videos", type=int, help="episodes per layout and policy written as GIF")
    parser.add_argument("--out", type=Path, help="output folder (default: <run>/eval/<step folder name>)")
    parser.add_argument("--overwrite", action="store_true", help="replace results already in the output folder")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="replace a key of the checkpoint's config, e.g. env.controller.stop_rule=main (repeatable)",
    )
    parser.add_argument(
        "--component",
        action="append",
        default=[],
        metavar="NAME=FOLDER",
        help="a part of the checkpoint's policy trained elsewhere, e.g. diffusion=runs/diffusion/... (repeatable)",
    )
    parser.add_argument(
        "--policy-type",
        choices=sorted(POLICY_TYPES),
        help="build this registered policy type instead of the checkpoint's policy.type (e.g. q_diffusion)",
    )
    add_threads_option(parser)
    args = parser.parse_args(argv)
    use_threads(parser, args)
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes must be positive, got {args.episodes}")
    if args.videos is not None and args.videos < 0:
        parser.error(f"--videos must be >= 0, got {args.videos}")
    try:
        overrides = parse_overrides(args.set)
        components = parse_components(args.component)
        plan = prepare(
            args.checkpoint,
            args.layout,
            args.episodes,
            args.seed,
            tuple(args.baseline),
            args.out,
            args.videos,
            overwrite=args.overwrite,
            overrides=overrides,
            components=components,
            policy_type=args.policy_type,
        )
    except (CheckpointError, ValueError, FileExistsError) as err:
        parser.exit(1, f"{PROG}: error: {' '.join(str(err).split())}\n")
    print(table(plan.run()))
    print(plan.written())


if __name__ == "__main__":
    main()
