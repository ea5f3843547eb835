"""Do this machine's two cores add up? One single-threaded worker alone, then two side by side.

    .venv/bin/python experiments/train_speed/core_scaling.py     # prints one JSON line per case

Each worker runs `--seconds` of float32 matmuls (1024^3, one torch thread) or of lite Double DQN
updates at batch 32, and reports its rate. If two workers together reach about twice one worker's rate,
the cores are independent; much less bounds what overlapping acting and learning can gain here.
"""

import argparse
import json
import multiprocessing as mp
import time


def worker(kind: str, seconds: float, out: "mp.Queue") -> None:
    import torch

    torch.set_num_threads(1)
    if kind == "matmul":
        a, b = torch.randn(1024, 1024), torch.randn(1024, 1024)
        step, work = (lambda: a @ b), 2 * 1024**3 / 1e9  # GFLOP per call
    else:
        from herd.models import make_qnet
        from herd.training.double_dqn import make_double_dqn, random_batch

        dqn, batch = make_double_dqn(make_qnet("lite")), random_batch(32)
        step, work = (lambda: dqn.update(batch.clone())), 1.0  # one update per call
    for _ in range(3):
        step()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        step()
        n += 1
    out.put(n * work / (time.perf_counter() - t0))


def run(kind: str, workers: int, seconds: float) -> list[float]:
    ctx = mp.get_context("spawn")
    out = ctx.Queue()
    procs = [ctx.Process(target=worker, args=(kind, seconds, out)) for _ in range(workers)]
    for p in procs:
        p.start()
    rates = [out.get() for _ in procs]
    for p in procs:
        p.join()
    return rates


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=15.0)
    args = ap.parse_args()
    for kind, unit in (("matmul", "GFLOP/s"), ("update", "updates/s")):
        alone = run(kind, 1, args.seconds)
        pair = run(kind, 2, args.seconds)
        print(
            json.dumps(
                {
                    "kind": kind,
                    "unit": unit,
                    "alone": alone[0],
                    "pair_each": pair,
                    "pair_total_over_alone": sum(pair) / alone[0],
                }
            )
        )
