"""against.jsonl (experiments/speed/against.sh) -> the markdown tables of experiments/speed/README.md.

.venv/bin/python experiments/speed/table.py experiments/speed/against.jsonl > experiments/speed/tables.md
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

THIS = "this tree"


def _pair(rec: dict, key: str) -> tuple[float, float, float]:
    """(commit's median, this tree's median, this over the commit) of one field."""
    med = rec["medians"]
    base, this = med[rec["baseline"]].get(key, float("nan")), med[THIS].get(key, float("nan"))
    return base, this, this / base if base else float("nan")


def _options(rec: dict) -> str:
    flags = [a.removeprefix("--also=") for a in rec["this_tree_also"]]
    return " ".join(flags) if flags else "(default)"


def update(recs: list[dict]) -> list[str]:
    lines = [
        "| this tree | commit's update (ms) | this tree's (ms) | this / commit | act (ms), commit / this | rounds |",
        "|---|---|---|---|---|---|",
    ]
    for r in recs:
        b, t, ratio = _pair(r, "update_ms")
        ab, at, _ = _pair(r, "act_ms")
        lines.append(f"| {_options(r)} | {b:.1f} | {t:.1f} | **{ratio:.2f}x** | {ab:.2f} / {at:.2f} | {r['rounds']} |")
    return lines


def train(recs: list[dict]) -> list[str]:
    lines = [
        "| this tree | commit: env steps/s | this tree | this / commit | update (ms), commit / this "
        "| loop-side step (ms), commit / this | learner wait (ms), commit / this |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in recs:
        b, t, ratio = _pair(r, "env_steps_per_s")
        ub, ut, _ = _pair(r, "update_ms")
        sb, st, _ = _pair(r, "step_ms")
        wb, wt, _ = _pair(r, "learner_wait_ms")
        lines.append(
            f"| {_options(r)} | {b:.2f} | {t:.2f} | **{ratio:.2f}x** | {ub:.0f} / {ut:.0f} | {sb:.0f} / {st:.0f} "
            f"| {wb:.0f} / {wt:.0f} |"
        )
    return lines


def evaluation(recs: list[dict]) -> list[str]:
    lines = ["| command | commit (s) | this tree (s) | this / commit | rows identical |", "|---|---|---|---|---|"]
    for r in recs:
        b, t, ratio = _pair(r, "wall_s")
        same = "yes" if all(r["files_match"].values()) else "**no**"
        lines.append(f"| `{r['command']}` | {b:.0f} | {t:.0f} | **{ratio:.2f}x** | {same} |")
    return lines


def world(recs: list[dict], refs: list[dict]) -> list[str]:
    ref = {r["layout"]: r["steps_per_s"] for r in refs}
    lines = [
        "| layout | Bench-NPIN steps/s | commit: world steps/s | x Bench-NPIN | this tree | x Bench-NPIN "
        "| this / commit |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in recs:
        layout = r["records"][THIS][0]["layout"]
        b, t, ratio = _pair(r, "steps_per_s")
        n = ref.get(layout, float("nan"))
        lines.append(f"| {layout} | {n:.1f} | {b:.1f} | {b / n:.1f}x | {t:.1f} | **{t / n:.1f}x** | {ratio:.2f}x |")
    return lines


def main(path: str) -> None:
    recs = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
    by = {}
    for r in recs:
        by.setdefault(r.get("section"), []).append(r)
    out = []
    for name, make in (("update", update), ("train", train), ("eval", evaluation)):
        if by.get(name):
            out += [f"### {name}", "", *make(by[name]), ""]
    if by.get("world"):
        out += ["### world", "", *world(by["world"], by.get("reference", [])), ""]
    machines = {json.dumps(r["machine"], sort_keys=True) for r in recs if "machine" in r}
    out.append("machine: " + "; ".join(sorted(machines)))
    if by.get("world"):
        spread = [statistics.pstdev(x["steps_per_s"] for x in r["records"][THIS]) for r in by["world"]]
        out.append(f"world runs per tree: {by['world'][0]['rounds']} (largest spread {max(spread):.1f} steps/s)")
    print("\n".join(out))


if __name__ == "__main__":
    main(sys.argv[1])
