"""The Double DQN update's options side by side in one process, in alternating blocks: robust to drift.

    python -m herd.bench.update_options --rounds 12 --block 8 --json

This VM's speed drifts by 20 % and more within a minute, so separate processes measured one after another
(herd.bench.dqn, herd.bench.against) cannot resolve a 30 % difference in a few rounds. Here every option
gets its own network and optimizer from the same seed and batch, and the options take turns: `--block`
updates of each, `--rounds` times, the first round untimed. A slow spell then hits every option alike;
each option's median is reported with its ratio to `float32`, the reference's arithmetic (the update
herd.bench.against measured equal to commit c9ed12a's). Options: `float32`, `channels_last`, `bf16`
(autocast of the forward passes and loss), `bf16+channels_last`; `--compile` adds each compiled.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Sequence

import torch

from herd.bench.cli import print_record
from herd.io.allocator import add_retain_memory_option, retain_freed_memory
from herd.io.threads import add_threads_option, set_threads
from herd.models import QNETS, make_qnet
from herd.training.double_dqn import DoubleDQN, compile_qnet, make_double_dqn, random_batch

OPTIONS = {  # name -> (bf16, channels_last)
    "float32": (False, False),
    "channels_last": (False, True),
    "bf16": (True, False),
    "bf16+channels_last": (True, True),
}


def build(option: str, qnet: str, seed: int, compiled: bool) -> DoubleDQN:
    """The update of one option, from the same initial weights as every other."""
    bf16, channels_last = OPTIONS[option]
    torch.manual_seed(seed)
    net = make_qnet(qnet)
    if channels_last:
        net.use_channels_last()
    dqn = make_double_dqn(net, amp_dtype=torch.bfloat16 if bf16 else None)
    if compiled:
        compile_qnet(dqn)
    return dqn


def bench(
    options: Sequence[str] = tuple(OPTIONS),
    qnet: str = "lite",
    batch_size: int = 32,
    rounds: int = 12,
    block: int = 8,
    seed: int = 0,
    compiled: bool = False,
) -> dict:
    """Median ms per update of each option, taking turns; and each over float32's."""
    unknown = [o for o in options if o not in OPTIONS]
    if unknown:
        raise ValueError(f"unknown update options {unknown}; valid: {sorted(OPTIONS)}")
    if rounds < 2 or block < 1 or batch_size < 1:
        raise ValueError(f"need rounds >= 2 (the first is untimed), block >= 1, batch_size >= 1; got {rounds}, {block}")
    names = list(dict.fromkeys(["float32", *options]))
    dqns = {name: build(name, qnet, seed, compiled) for name in names}
    batch = random_batch(batch_size, torch.Generator().manual_seed(seed))
    times: dict[str, list[float]] = {name: [] for name in names}
    for r in range(rounds):
        for name, dqn in dqns.items():
            for _ in range(block):
                b = batch.clone()  # the loss writes td_error into its input: a fresh "sample" each time
                tic = time.perf_counter()
                dqn.update(b)
                if r:
                    times[name].append(1e3 * (time.perf_counter() - tic))
    median = {name: statistics.median(ts) for name, ts in times.items()}
    # one timed update (a smoke run) has no spread: its interquartile range is the point itself
    quartiles = {name: statistics.quantiles(ts, n=4) if len(ts) > 1 else ts * 3 for name, ts in times.items()}
    return {
        "qnet": qnet,
        "batch_size": batch_size,
        "threads": torch.get_num_threads(),
        "compile": compiled,
        "updates_each": len(times["float32"]),
        "update_ms": median,
        "update_ms_iqr": {name: [q[0], q[2]] for name, q in quartiles.items()},
        "over_float32": {name: median[name] / median["float32"] for name in names},
        "torch": torch.__version__,
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m herd.bench.update_options",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--options", nargs="+", choices=sorted(OPTIONS), default=list(OPTIONS))
    ap.add_argument("--qnet", choices=sorted(QNETS), default="lite")
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--rounds", type=int, default=12, help="turns of every option (the first untimed)")
    ap.add_argument("--block", type=int, default=8, help="updates of one option per turn")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--compile", action="store_true", help="torch.compile each option's Q-network")
    ap.add_argument("--json", action="store_true", help="one JSON line with the machine")
    add_threads_option(ap, default=1)
    add_retain_memory_option(ap)
    args = ap.parse_args(argv)
    set_threads(args.threads)
    retained = retain_freed_memory(args.retain_freed_memory)
    try:
        rec = bench(args.options, args.qnet, args.batch_size, args.rounds, args.block, args.seed, args.compile)
    except ValueError as err:
        ap.error(str(err))
    rec["retain_freed_memory"] = retained
    if args.json:
        print_record(rec, True, ())
        return 0
    for name, ms in rec["update_ms"].items():
        lo, hi = rec["update_ms_iqr"][name]
        print(f"{name:>20} {ms:6.1f} ms (IQR {lo:.1f}-{hi:.1f})  {rec['over_float32'][name]:.2f}x float32")
    return 0


if __name__ == "__main__":
    sys.exit(main())
