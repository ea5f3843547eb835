"""herd's world under the reference's random-action protocol, beside the HeRD authors' statistics.

    python -m herd.bench.reference_stats --layout all --seeds 1-10 --markdown --per-seed
    python -m herd.bench.reference_stats --layout small_empty --seeds 11-30 --config physics.collision_flag=any

Protocol (the one that produced the authors' figures, shipped as
experiments/reference_stats/herd_random_stats.jsonl): for each seed s a fresh
BoxDeliveryWorld({"layout": L}, seed=s) with the default config, reset(), the actions
numpy.random.default_rng(s).integers(0, 9216, size=steps), one world.step(a) each, and a reset (no seed)
whenever an episode ends. Step statistics come from every StepResult; observation statistics from the
observations of steps that did not end the episode ("obs") and from every reset ("reset_obs").

Standard errors are cluster SEs over seeds (steps within a seed are correlated): the std (ddof=1) of the
per-seed means / sqrt(number of seeds). The reference file keeps per-seed means only for the step
statistics; for its observation statistics the SE is its pooled std / sqrt(number of seeds), an upper
bound on the cluster SE when the per-seed means vary less than single observations do (conservative).
A statistic is `ok` when |z| <= 4 or |relative difference| <= 10 %, otherwise `OUT`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from herd.io.progress import ProgressBar
from herd.world.config import NUM_ACTIONS, WorldConfig
from herd.world.layout import LAYOUT_NAMES
from herd.world.observation import _SEG_LUT, SEG_BOX, SEG_FLOOR, SEG_OBSTACLE, SEG_RECEPTACLE, SEG_ROBOT
from herd.world.world import BoxDeliveryWorld, StepResult

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_REFERENCE = REPO_ROOT / "experiments" / "reference_stats" / "herd_random_stats.jsonl"  # shipped
REFERENCE_LAYOUTS = ("small_empty", "small_columns", "large_columns", "large_divider")  # --layout all

# Step statistics the reference file has, then herd-only ones (no reference column).
STEP_STATS = ("dist", "reward", "collision", "nonmove", "delivered", "box_disp", "box_moved")
HERD_ONLY_STEP_STATS = ("nonmove_reward", "teleports")
# uint8 value of each semantic class in channel 0, taken from the observation builder by name.
CLASS_VALUES = {
    "obstacle": int(_SEG_LUT[SEG_OBSTACLE]),
    "floor": int(_SEG_LUT[SEG_FLOOR]),
    "receptacle": int(_SEG_LUT[SEG_RECEPTACLE]),
    "box": int(_SEG_LUT[SEG_BOX]),
    "robot": int(_SEG_LUT[SEG_ROBOT]),
}
OBS_STATS = (*CLASS_VALUES, "ch2_mean", "ch3_mean", "ch1_sum")
OBS_GROUPS = ("obs", "reset_obs")
NONMOVE_DIST = 0.05  # m: the reference file's per-seed "nonmove" is robot_distance < 0.05 alone
BOX_MOVED = 0.01  # m: a step moved a box when its largest box displacement exceeds this
TELEPORT_SCALE = 1000.0  # teleports are shown per 1,000 steps
Z_LIMIT, REL_LIMIT = 4.0, 0.10


# --- measuring ------------------------------------------------------------------------------------
def step_stats(r: StepResult) -> dict[str, float]:
    """The per-step statistics of one StepResult, as the reference defines them."""
    return {
        "dist": float(r.robot_distance),
        "reward": float(r.reward),
        "collision": float(bool(r.collision)),
        "nonmove": float(r.robot_distance < NONMOVE_DIST),
        "delivered": float(r.boxes_delivered),
        "box_disp": float(r.box_displacement),
        "box_moved": float(r.max_box_displacement > BOX_MOVED),
        # herd only: how often the reward's own non-movement term fires (it also needs |turn| < 0.05 deg)
        "nonmove_reward": float(r.reward_terms.get("non_movement", 0.0) != 0.0),
        "teleports": float(r.teleports),
    }


def obs_stats(obs: np.ndarray) -> dict[str, float]:
    """Per-observation statistics of a (4, 96, 96) uint8 observation: class fractions of channel 0,
    mean uint8 value of channels 2 and 3, nonzero pixel count of channel 1."""
    obs = np.asarray(obs)
    if obs.ndim != 3 or obs.shape[0] != 4:
        raise ValueError(f"observation must have shape (4, H, W), got {obs.shape}")
    ch0 = obs[0]
    out = {name: float(np.mean(ch0 == value)) for name, value in CLASS_VALUES.items()}
    out["ch2_mean"] = float(obs[2].mean())
    out["ch3_mean"] = float(obs[3].mean())
    out["ch1_sum"] = float(np.count_nonzero(obs[1]))
    return out


def _pooled(values: list[float]) -> dict[str, float]:
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0:
        return {"mean": math.nan, "std": math.nan, "n": 0}
    return {"mean": float(v.mean()), "std": float(v.std()), "n": int(v.size)}


def measure(
    layout: str,
    seeds: list[int],
    steps: int = 100,
    overrides: dict | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Run the random-action protocol on herd's world; pooled and per-seed statistics, reference-file style.

    Returns {"layout", "seeds", "steps_per_seed", "overrides", "episodes_ended", "seconds",
    "step", "step_per_seed_mean", "obs", "obs_per_seed_mean", "reset_obs", "reset_obs_per_seed_mean"}:
    pooled entries are {stat: {"mean", "std", "n"}} and per-seed ones {stat: [mean of seed s, ...]}.
    """
    if layout not in LAYOUT_NAMES:
        raise ValueError(f"unknown layout {layout!r}; valid layouts: {', '.join(LAYOUT_NAMES)}")
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must name at least one seed")
    if steps < 1:
        raise ValueError(f"steps must be at least 1, got {steps}")
    overrides = dict(overrides or {})
    if "layout" in overrides:
        raise ValueError("overrides must not set the layout (pass it as `layout`)")
    config = WorldConfig.from_dict({"layout": layout, **overrides})  # bad override: one clear error now

    names = {"step": (*STEP_STATS, *HERD_ONLY_STEP_STATS), "obs": OBS_STATS, "reset_obs": OBS_STATS}
    pooled = {g: {k: [] for k in ks} for g, ks in names.items()}
    per_seed = {g: {k: [] for k in ks} for g, ks in names.items()}
    episodes_ended = 0
    start = time.perf_counter()
    for seed in ProgressBar(seeds, desc=layout, unit="seed", disable=not progress, file=sys.stderr, leave=False):
        world = BoxDeliveryWorld(config, seed=seed)
        rows: dict[str, list[dict[str, float]]] = {g: [] for g in names}
        rows["reset_obs"].append(obs_stats(world.reset()["observation"]))
        for action in np.random.default_rng(seed).integers(0, NUM_ACTIONS, size=steps):
            r = world.step(int(action))
            rows["step"].append(step_stats(r))
            if r.terminated or r.truncated:
                episodes_ended += 1
                rows["reset_obs"].append(obs_stats(world.reset()["observation"]))
            else:
                rows["obs"].append(obs_stats(r.obs["observation"]))
        for group, keys in names.items():
            for key in keys:
                values = [row[key] for row in rows[group]]
                pooled[group][key].extend(values)
                per_seed[group][key].append(float(np.mean(values)) if values else math.nan)
    result: dict[str, Any] = {
        "layout": layout,
        "seeds": seeds,
        "steps_per_seed": steps,
        "overrides": overrides,
        "episodes_ended": episodes_ended,
        "seconds": round(time.perf_counter() - start, 2),
    }
    for group, keys in names.items():
        result[group] = {k: _pooled(pooled[group][k]) for k in keys}
        result[f"{group}_per_seed_mean"] = {k: per_seed[group][k] for k in keys}
    return result


# --- comparing ------------------------------------------------------------------------------------
def cluster_se(per_seed_means: list[float]) -> float:
    """SE of the mean when steps within a seed are correlated: std(per-seed means, ddof=1) / sqrt(seeds)."""
    v = np.asarray(per_seed_means, dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size < 2:
        return math.nan
    return float(v.std(ddof=1) / math.sqrt(v.size))


def compare(herd_mean: float, herd_se: float, ref_mean: float, ref_se: float) -> dict[str, Any]:
    """Difference, z = diff / sqrt(se_h^2 + se_r^2), relative difference (to the reference) and verdict.

    `ok` when |z| <= 4 or |rel| <= 10 %; a zero difference is z = rel = 0, a nonzero one with zero
    combined SE (or a zero reference) is infinite.
    """
    diff = herd_mean - ref_mean
    se = math.sqrt(herd_se**2 + ref_se**2)
    if diff == 0:
        z = rel = 0.0
    else:
        z = diff / se if se > 0 else math.copysign(math.inf, diff)
        rel = diff / abs(ref_mean) if ref_mean != 0 else math.copysign(math.inf, diff)
    ok = abs(z) <= Z_LIMIT or abs(rel) <= REL_LIMIT  # a NaN z (one seed) falls back on rel alone
    return {"diff": diff, "z": z, "rel": rel, "verdict": "ok" if ok else "OUT"}


def comparison_rows(herd: dict[str, Any], ref: dict[str, Any] | None) -> list[dict[str, Any]]:
    """One row per (group, statistic): herd mean and SE, reference mean and SE (None if it has none), verdict."""
    rows = []
    n_ref_seeds = len(ref["seeds"]) if ref else 0
    for group in ("step", *OBS_GROUPS):
        for key, pooled in herd[group].items():
            h_mean, h_se = pooled["mean"], cluster_se(herd[f"{group}_per_seed_mean"][key])
            scale = TELEPORT_SCALE if key == "teleports" else 1.0
            row = {"group": group, "stat": key, "herd": h_mean * scale, "herd_se": h_se * scale}
            row.update(ref=None, ref_se=None, diff=None, z=None, rel=None, verdict="—")
            ref_stat = (ref or {}).get(group, {}).get(key)
            if ref_stat is not None:
                if group == "step":
                    r_se = cluster_se(ref["step_per_seed_mean"][key])
                else:  # pooled std / sqrt(seeds): conservative stand-in for the cluster SE
                    r_se = ref_stat["std"] / math.sqrt(n_ref_seeds)
                row.update(ref=ref_stat["mean"], ref_se=r_se, **compare(h_mean, h_se, ref_stat["mean"], r_se))
            rows.append(row)
    return rows


def load_reference(path: Path) -> dict[str, dict[str, Any]]:
    """The reference file's lines by layout; one clear error if it is missing or malformed."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"reference file {path} not found (pass --reference PATH)")
    out = {}
    for i, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            entry = json.loads(line)
            out[entry["layout"]] = entry
        except (json.JSONDecodeError, KeyError, TypeError) as err:
            raise ValueError(f"reference file {path}, line {i}: not a JSON object with a 'layout' ({err})") from err
    return out


# --- parsing --------------------------------------------------------------------------------------
def parse_seeds(spec: str) -> list[int]:
    """'1-10' -> [1..10], '1,2,3' -> [1, 2, 3], '1-3,7' -> [1, 2, 3, 7]; non-negative, no repeats."""
    seeds: list[int] = []
    for part in str(spec).split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-"))
                if hi < lo:
                    raise ValueError
                seeds.extend(range(lo, hi + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise ValueError(f"bad seed spec {spec!r}: use a range like 1-10 or a list like 1,2,3") from None
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"bad seed spec {spec!r}: a seed appears twice")
    return seeds


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """['physics.dt=0.01', 'controller.stop_rule=paper'] -> nested dict; values read with yaml.safe_load."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        parts = key.strip().split(".")
        if not sep or not all(parts):
            raise ValueError(f"bad --config {item!r}: use KEY=VALUE with a dotted key, e.g. physics.dt=0.01")
        if parts[0] == "layout":
            raise ValueError("--config must not set the layout; use --layout")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ValueError(f"bad --config {item!r}: {p!r} was already given a value")
        node[parts[-1]] = yaml.safe_load(raw)
    return out


# --- printing -------------------------------------------------------------------------------------
def _num(x: float | None, digits: int = 4) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{x:.{digits}g}"


def _pm(mean: float | None, se: float | None) -> str:
    return "—" if mean is None else f"{_num(mean)} ± {_num(se, 2)}"


def _z(z: float | None) -> str:
    return "—" if z is None or math.isnan(z) else f"{z:+.2f}"


def _rel(rel: float | None) -> str:
    return "—" if rel is None else f"{100 * rel:+.1f} %"


def _label(row: dict[str, Any]) -> str:
    prefix = {"step": "", "obs": "obs.", "reset_obs": "reset."}[row["group"]]
    suffix = " /1000 steps" if row["stat"] == "teleports" else ""
    return f"{prefix}{row['stat']}{suffix}"


def header(herd: dict[str, Any], ref: dict[str, Any] | None) -> list[str]:
    """What was compared with what: seeds, steps, overrides, episode ends, sample sizes."""
    o = herd["overrides"]
    lines = [
        f"herd: seeds {_seed_text(herd['seeds'])}, {herd['steps_per_seed']} steps each, "
        f"config overrides {json.dumps(o) if o else 'none'}, {herd['episodes_ended']} episode ends, "
        f"{herd['obs']['obstacle']['n']} step observations, {herd['reset_obs']['obstacle']['n']} reset "
        f"observations ({herd['seconds']} s)"
    ]
    if ref is None:
        lines.append("reference: no line for this layout in the reference file")
    else:
        lines.append(
            f"reference: {ref.get('impl', '?')}; seeds {_seed_text(ref['seeds'])}, {ref['steps_per_seed']} steps "
            f"each, {ref['episodes_ended']} episode ends, {ref['obs']['obstacle']['n']} step observations, "
            f"{ref['reset_obs']['obstacle']['n']} reset observations"
        )
        if list(ref["seeds"]) != herd["seeds"] or ref["steps_per_seed"] != herd["steps_per_seed"]:
            lines.append("note: the seed sets (or steps) differ, so this compares across seed sets")
    return lines


LEGEND = (
    "SE: std(per-seed means, ddof=1)/sqrt(seeds) for herd and for the reference's step statistics; the "
    "reference's observation statistics have only a pooled std, so their SE is pooled std/sqrt(seeds) "
    "(conservative). z = diff/sqrt(se_h^2 + se_r^2), rel = diff/|reference|; ok if |z| <= 4 or |rel| <= 10 %, "
    "else OUT. nonmove: robot_distance < 0.05 m (the reference file's definition); nonmove_reward: the "
    "reward's non-movement term (also needs |turn| < 0.05 deg), herd only. teleports: herd only (the reference "
    "teleports 2 to 8 times per 1,000 steps)."
)


def _seed_text(seeds: list[int]) -> str:
    s = list(seeds)
    if len(s) > 2 and s == list(range(s[0], s[-1] + 1)):
        return f"{s[0]}-{s[-1]}"
    return ",".join(map(str, s))


def format_text(herd: dict[str, Any], ref: dict[str, Any] | None, per_seed: bool) -> str:
    """Plain aligned table for one layout."""
    rows = comparison_rows(herd, ref)
    out = [f"== {herd['layout']} ==", *header(herd, ref)]
    table = [("statistic", "herd", "reference", "diff", "z", "rel", "verdict")]
    for r in rows:
        table.append(
            (_label(r), _pm(r["herd"], r["herd_se"]), _pm(r["ref"], r["ref_se"]), _num(r["diff"], 3), _z(r["z"]),
             _rel(r["rel"]), r["verdict"])
        )  # fmt: skip
    widths = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
    out += ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in table]
    if per_seed:
        out += ["", *per_seed_lines(herd, ref, markdown=False)]
    return "\n".join(out)


def format_markdown(herd: dict[str, Any], ref: dict[str, Any] | None, per_seed: bool) -> str:
    """One markdown table per layout: statistic | herd | reference | z | rel | verdict."""
    rows = comparison_rows(herd, ref)
    out = [f"### {herd['layout']}", "", *(f"{line}  " for line in header(herd, ref)), ""]
    out += ["| statistic | herd | reference | z | rel | verdict |", "|---|---|---|---|---|---|"]
    for r in rows:
        verdict = "**OUT**" if r["verdict"] == "OUT" else r["verdict"]
        out.append(
            f"| {_label(r)} | {_pm(r['herd'], r['herd_se'])} | {_pm(r['ref'], r['ref_se'])} | {_z(r['z'])} "
            f"| {_rel(r['rel'])} | {verdict} |"
        )
    if per_seed:
        out += ["", *per_seed_lines(herd, ref, markdown=True)]
    return "\n".join(out) + "\n"


def per_seed_lines(herd: dict[str, Any], ref: dict[str, Any] | None, markdown: bool) -> list[str]:
    """Per-seed means of the step statistics: herd / reference seed by seed when both used the same seeds,
    otherwise one table each (seeds differ, so there is nothing to pair)."""
    same = ref is not None and herd["seeds"] == list(ref["seeds"])
    if same:
        blocks = [("herd / reference", herd["seeds"], [herd, ref])]
    else:
        blocks = [("herd", herd["seeds"], [herd])]
        if ref is not None:
            blocks.append(("reference", list(ref["seeds"]), [ref]))
    lines: list[str] = []
    for title, seeds, sources in blocks:
        if markdown:
            lines += [f"Per-seed means of the step statistics, {title}:", ""]
            lines += ["| statistic | " + " | ".join(f"seed {s}" for s in seeds) + " |", "|---" * (len(seeds) + 1) + "|"]
        else:
            lines += [f"per-seed means, {title}, seeds {_seed_text(seeds)}:"]
        for key in STEP_STATS:
            cells = [
                " / ".join(_num(src["step_per_seed_mean"][key][i], 3) for src in sources) for i in range(len(seeds))
            ]
            lines.append(
                f"| {key} | " + " | ".join(cells) + " |"
                if markdown
                else f"  {key:10s}" + "".join(f"{c:>17s}" for c in cells)
            )
        lines.append("")
    return lines[:-1]


def _finite(obj: Any) -> Any:
    """NaN / infinite floats -> None, so --json lines are strict JSON (one seed has no SE)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


# --- command line ---------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> None:
    """Parse the command line, measure each layout, print it beside the reference."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--layout", action="append", help="'all' (the reference's four) or a layout; repeatable")
    parser.add_argument("--seeds", default="1-10", help="a range like 1-10 or a list like 1,2,3 (default 1-10)")
    parser.add_argument("--steps", type=int, default=100, help="decision steps per seed (default 100)")
    parser.add_argument("--reference", type=Path, default=DEFAULT_REFERENCE, help=f"default {DEFAULT_REFERENCE}")
    fmt = parser.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="one JSON line per layout (herd pooled and per-seed)")
    fmt.add_argument("--markdown", action="store_true", help="one markdown table per layout")
    parser.add_argument("--per-seed", action="store_true", help="also print per-seed means of the step statistics")
    parser.add_argument(
        "--config", nargs="+", action="extend", default=[], metavar="KEY=VALUE",
        help="world overrides with dotted keys, e.g. physics.collision_flag=any controller.stop_rule=paper",
    )  # fmt: skip
    args = parser.parse_args(argv)

    layouts: list[str] = []
    for name in args.layout or ["all"]:
        for layout in REFERENCE_LAYOUTS if name == "all" else [name]:
            if layout not in LAYOUT_NAMES:
                parser.error(f"unknown layout {layout!r}; valid: all, {', '.join(LAYOUT_NAMES)}")
            if layout not in layouts:
                layouts.append(layout)
    if args.steps < 1:
        parser.error(f"--steps must be at least 1, got {args.steps}")
    try:
        seeds = parse_seeds(args.seeds)
        overrides = parse_overrides(args.config)
        WorldConfig.from_dict({"layout": layouts[0], **overrides})
        reference = load_reference(args.reference)
    except (ValueError, TypeError) as err:
        parser.error(str(err))

    if args.markdown:
        print(LEGEND + "\n")
    for layout in layouts:
        herd = measure(layout, seeds, args.steps, overrides, progress=True)
        ref = reference.get(layout)
        if args.json:
            print(json.dumps(_finite({**herd, "comparison": comparison_rows(herd, ref)})), flush=True)
        elif args.markdown:
            print(format_markdown(herd, ref, args.per_seed), flush=True)
        else:
            print(format_text(herd, ref, args.per_seed) + "\n", flush=True)
    if not args.json and not args.markdown:
        print(LEGEND)


if __name__ == "__main__":
    main()
