"""results.jsonl (experiments/train_speed/run.sh) -> the markdown tables of README.md: medians over rounds."""

import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path


def main(path: str) -> None:
    rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        if r.get("bench") == "train":
            key = (
                "train",
                r["experiment"],
                r["tree"],
                r["collector"],
                r["threads"],
                "run.compile=true" in r["overrides"],
            )
        elif "qnet" in r:
            key = ("dqn", r["tree"], r["threads"], r.get("compile", False))
        else:
            key = ("diffusion", r["tree"], r["threads"], r.get("compile", False))
        groups[key].append(r)

    def med(rs: list[dict], k: str) -> float:
        return statistics.median(r[k] for r in rs)

    def spread(rs: list[dict], k: str) -> str:
        vals = sorted(r[k] for r in rs)
        return f"{statistics.median(vals):.1f}" + (f" ({vals[0]:.1f}-{vals[-1]:.1f})" if len(vals) > 1 else "")

    print("## Training loop, learning env steps/s and ms per env step (median of rounds; range)\n")
    parts = ("update_ms", "act_ms", "low_level_ms", "world_ms", "buffer_ms", "learner_wait_ms", "other_ms")
    print(
        "| experiment | tree | collector | threads | compile | env steps/s | vs landed best | step ms | "
        + " | ".join(p[:-3] for p in parts)
        + " |"
    )
    print("|" + "---|" * (8 + len(parts)))
    for exp in ("sam", "herd"):
        keys = [k for k in groups if k[0] == "train" and k[1] == exp]
        landed = [med(groups[k], "env_steps_per_s") for k in keys if k[2] == "landed"]
        best = max(landed) if landed else float("nan")
        for k in sorted(keys, key=lambda k: (k[2] != "landed", k[3], k[4], k[5])):
            rs = groups[k]
            ratio = med(rs, "env_steps_per_s") / best
            cells = [
                exp,
                k[2],
                k[3],
                str(k[4]),
                "yes" if k[5] else "no",
                spread(rs, "env_steps_per_s"),
                f"{ratio:.2f}x",
                f"{med(rs, 'step_ms'):.0f}",
            ] + [f"{med(rs, p):.1f}" for p in parts]
            print("| " + " | ".join(cells) + " |")
    print("\n`update` runs beside the loop with run.collector=overlap (the learner process); the other parts are")
    print("the loop's and add up to the step (`other`: the rest of the loop).\n")
    print("## Double DQN update, lite, batch 32 (herd.bench.dqn), ms\n")
    print("| tree | threads | compile | update ms (median of rounds; range) |\n|---|---|---|---|")
    for k in sorted(k for k in groups if k[0] == "dqn"):
        print(f"| {k[1]} | {k[2]} | {'yes' if k[3] else 'no'} | {spread(groups[k], 'update_ms')} |")
    print("\n## Diffusion path sample, lite, DDIM-15, batch 1 (herd.bench.diffusion), ms\n")
    print("| tree | threads | compile | sample ms (median of rounds; range) |\n|---|---|---|---|")
    for k in sorted(k for k in groups if k[0] == "diffusion"):
        print(f"| {k[1]} | {k[2]} | {'yes' if k[3] else 'no'} | {spread(groups[k], 'sample_ms')} |")


if __name__ == "__main__":
    main(sys.argv[1])
