"""One evaluation, checked before it plays: the machinery behind `python -m herd.evaluate`, herd.tables and
herd.train's final evaluation.

`prepare(checkpoint, ...)` rebuilds the checkpoint's policy with the policy registry (from the config stored
in the checkpoint, its `policy.type`; a component trained elsewhere from `components`), adds the named
baselines and checks every input, so that nothing fails once episodes have started; `Evaluation.run()`
then plays every policy on the same layouts (one seeded stream per layout, reference protocol) and writes
episodes.csv, summary.json and table.md, its episodes spread over `workers` processes
(herd.evaluation.parallel; `auto`: one per core, 1: in this process) with the same rows. Results go to one
folder per checkpoint,
`<run>/eval/step_XXXXXXXX/` (`<run>/eval/best_step_XXXXXXXX/` for `best`), or `out_dir`; a folder that
already holds results is refused unless `overwrite` is given.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from herd.envs import LAYOUTS, resolve_env_config
from herd.evaluation.episodes import Policy, run_episodes, write_episodes, write_results
from herd.evaluation.parallel import AUTO, play_parallel, resolve_workers
from herd.io.checkpoint import resolve_checkpoint
from herd.io.progress import ProgressBar
from herd.policies.registry import POLICY_TYPES, load_policy, make_policy, policy_type_of
from herd.world.config import WorldConfig

BASELINES = tuple(name for name, spec in POLICY_TYPES.items() if not spec.components)  # need no training
PARTIAL = "episodes.partial.csv"  # the episodes played before an evaluation failed or was stopped
RESULTS = ("episodes.csv", "summary.json", "table.md", "videos", PARTIAL)  # what an evaluation leaves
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


@contextlib.contextmanager
def _keep_played(rows: list[dict[str, Any]], out_dir: Path):
    """On any failure or Ctrl-C mid-evaluation, the episodes already played go to episodes.partial.csv.

    Why: one policy's error (or a stop) once lost every episode the policies before it had played. The
    folder then counts as interrupted (no summary.json), so running the command again replaces the file.
    """
    try:
        yield
    except BaseException:
        if rows:
            write_episodes(rows, out_dir / PARTIAL)
            print(f"evaluation stopped: the {len(rows)} episodes played are in {out_dir / PARTIAL}", file=sys.stderr)
        raise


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
    note: str = ""  # said before the episodes, e.g. that the default folder held results and another is used
    workers: int | str = AUTO  # processes playing the episodes (auto: min(cores, episodes); 1: this one)
    max_steps: int = 100_000  # per episode (an episode ends by inactivity long before)

    def run(self, progress: bool = True, logger: Any | None = None, step: int = 0) -> dict[str, Any]:
        """Play every policy on every layout (a tqdm bar on stderr), write the results; returns the summary.

        Given a TorchRL logger, the video episodes also go to it (at `step`), as well as to GIFs; such an
        evaluation plays in this process (a logger does not cross to a worker).
        """
        if self.overwrite:  # asked for: no stale episode or GIF of the previous results stays beside the new
            for name in held_results(self.out_dir):
                path = self.out_dir / name
                shutil.rmtree(path) if path.is_dir() else path.unlink()
        env_cfg = OmegaConf.create(self.config)
        total = len(self.policies) * len(self.layouts) * self.episodes
        workers = 1 if logger is not None and self.videos else resolve_workers(self.workers, total)
        rows: list[dict[str, Any]] = []
        with (
            ProgressBar(total=total, desc="episodes", unit="ep", disable=not progress, dynamic_ncols=True) as bar,
            _keep_played(rows, self.out_dir),
        ):
            if workers > 1:
                bar.set_postfix(workers=workers)
                play_parallel(
                    self.policies,
                    env_cfg,
                    self.layouts,
                    self.episodes,
                    self.seed,
                    workers,
                    rows,
                    self.out_dir / "videos",
                    self.videos,
                    self.max_steps,
                    on_episode=lambda: bar.update(1),
                )
            else:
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
                            max_steps=self.max_steps,
                            on_episode=lambda: bar.update(1),
                            video_logger=logger,
                            video_step=step,
                        )
        (self.out_dir / PARTIAL).unlink(missing_ok=True)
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
    fresh: bool = False,
    workers: int | str | None = None,
) -> Evaluation:
    """Check everything an evaluation needs; raises ValueError, CheckpointError or FileExistsError.

    With `fresh` (herd.evaluate without --out), a default folder that already holds results is kept and a
    new sibling is used instead (`Evaluation.note` says so): a shipped checkpoint's committed results are
    never what an evaluation without --overwrite replaces, nor what it stops on.

    `overrides` replaces dotted keys of the stored config (`{"env.controller.stop_rule": "main"}`); the
    default output folder then names them. `components` gives parts of the checkpoint's policy type
    trained elsewhere (`{"diffusion": folder}`); `policy_type` replaces the checkpoint's `policy.type`.
    `workers` (default: the config's `eval.workers`, else auto) is how many processes play the episodes.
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
        # the overrides reach the policy too (diffusion.sampler, ...), not only the env built below
        edit = (lambda stored: apply_overrides(stored, overrides)) if overrides else None
        loaded = load_policy(folder, components, policy_type, edit_config=edit)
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
    if overrides and checkpoint is None:
        config = apply_overrides(config, overrides)
    if overrides and checkpoint is not None and default_folder:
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
    workers = ev.get("workers", AUTO) if workers is None else workers
    resolve_workers(workers, 1)  # a bad count fails here, before any episode
    if videos < 0:
        raise ValueError(f"videos must be >= 0, got {videos}")
    out_dir = Path(out_dir or "outputs/eval")
    held = held_results(out_dir)
    interrupted = bool(held) and not {"episodes.csv", "summary.json"} & set(held)  # killed mid-way: GIFs only
    note = ""
    if held and not overwrite and not interrupted and fresh and default_folder:
        taken, out_dir = out_dir, fresh_folder(out_dir)
        held, note = [], f"{taken} already holds results (kept); writing to {out_dir} (--overwrite replaces them)"
    if held and not overwrite and not interrupted:
        raise FileExistsError(
            f"{out_dir} already holds results ({', '.join(held)}); replace them with --overwrite "
            "(herd.train: eval.overwrite=true) or write elsewhere with --out"
        )
    for name in baselines:
        policies[name] = make_policy(name, seed=seed)
    # the GIFs an interrupted evaluation left are not results: they are replaced with the rest
    replace = overwrite or interrupted
    return Evaluation(policies, config, layouts, episodes, seed, videos, out_dir, replace, note, workers)


def fresh_folder(taken: Path) -> Path:
    """`<taken>-2` (or -3, ...): the first sibling of a folder holding results that does not exist yet."""
    n = 2
    while taken.with_name(f"{taken.name}-{n}").exists():
        n += 1
    return taken.with_name(f"{taken.name}-{n}")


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
    workers: int | str | None = None,
    max_steps: int | None = None,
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
        workers=workers,
    )
    if max_steps is not None:
        plan.max_steps = int(max_steps)
    return plan.run(progress)
