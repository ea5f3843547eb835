"""Double DQN update and greedy-action throughput of a spatial Q-network, on random replay-shaped batches.

    python -m herd.bench.dqn --qnet lite --batch-size 32 --iters 50 --threads 2 --json

One update is what training does per env step: DQNLoss (online forward on s and s', target forward on
s'), backward, grad-norm clipping, SGD step and HardUpdate bookkeeping. `act_ms` is QValueActor on one
unbatched observation without grad. `--bf16`, `--channels-last` and `--compile` are the options of
experiments/speed/update.md, each measurable on its own. Times are medians after `--warmup` untimed iterations.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from collections.abc import Sequence

import torch
from tensordict import TensorDict

from herd.io.allocator import add_retain_memory_option, minor_faults, retain_freed_memory
from herd.io.threads import add_threads_option, set_threads
from herd.models import QNETS, make_qnet
from herd.models.flops import count_flops, count_params
from herd.training.double_dqn import compile_qnet, make_double_dqn, random_batch


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _median(xs: list[float]) -> float:
    xs = sorted(xs)
    return xs[len(xs) // 2]


def bench(
    qnet: str,
    batch_size: int = 32,
    iters: int = 20,
    warmup: int = 3,
    act_iters: int = 50,
    device: str = "cpu",
    bf16: bool = False,
    net_kw: dict | None = None,
    seed: int = 0,
    compile_net: bool = False,
    channels_last: bool = False,
) -> dict:
    """Time `iters` full updates and `act_iters` greedy actions; returns the JSON record.

    `compile_net`: torch.compile the Q-network first (run.compile); its compile time is not counted."""
    if iters < 1 or warmup < 0 or act_iters < 1 or batch_size < 1:
        got = f"iters={iters}, act_iters={act_iters}, batch_size={batch_size}, warmup={warmup}"
        raise ValueError(f"need iters, act_iters, batch_size >= 1 and warmup >= 0, got {got}")
    torch.manual_seed(seed)
    dev = torch.device(device)
    net = make_qnet(qnet, **(net_kw or {}))
    params, flops = count_params(net), count_flops(net, batch_size=1)
    if channels_last:
        net.use_channels_last()
    dqn = make_double_dqn(net.to(dev), amp_dtype=torch.bfloat16 if bf16 else None)
    if compile_net:
        compile_qnet(dqn)
    batch = random_batch(batch_size, torch.Generator().manual_seed(seed)).to(dev)
    amp = torch.autocast(dev.type, dtype=torch.bfloat16) if bf16 else contextlib.nullcontext()

    def update_once() -> float:
        b = batch.clone()  # the loss writes td_error into its input: a fresh "sample" each time
        _sync(dev)
        t = time.perf_counter()
        dqn.update(b)
        _sync(dev)
        return time.perf_counter() - t

    for _ in range(warmup):
        update_once()
    faults = minor_faults()
    update_s = [update_once() for _ in range(iters)]
    faults_per_update = (minor_faults() - faults) / iters

    one = TensorDict({"observation": batch["observation"][0]}, [])
    act_s = []
    with torch.no_grad(), amp:
        for i in range(warmup + act_iters):
            td = one.clone()
            _sync(dev)
            t = time.perf_counter()
            int(dqn.actor(td)["action"])  # the env needs the index on the host
            if i >= warmup:
                act_s.append(time.perf_counter() - t)
    update_ms = 1e3 * _median(update_s)
    return {
        "qnet": qnet,
        "net_kw": net_kw or {},
        "batch_size": batch_size,
        "params": params,
        "gflops_forward": flops / 1e9,  # one observation (batch 1)
        "update_ms": update_ms,
        "update_ms_min": 1e3 * min(update_s),
        "updates_per_s": 1e3 / update_ms,
        "minor_faults_per_update": faults_per_update,  # pages the kernel had to map in (herd.io.allocator)
        "act_ms": 1e3 * _median(act_s),
        "iters": iters,
        "threads": torch.get_num_threads(),
        "device": str(dev) if dev.type == "cpu" else torch.cuda.get_device_name(dev),
        "bf16": bf16,
        "compile": compile_net,
        "channels_last": channels_last,
        "torch": torch.__version__,
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--qnet", choices=sorted(QNETS), default="lite")
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--iters", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--act-iters", type=int, default=50)
    add_threads_option(ap)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--bf16", action="store_true", help="bf16 autocast around the forward passes")
    kw_help = "network kwargs as JSON, e.g. '{\"stem\": 4}'"
    ap.add_argument("--net-kw", type=json.loads, default=None, help=kw_help)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--compile", action="store_true", help="torch.compile the Q-network (run.compile)")
    ap.add_argument("--channels-last", action="store_true", help="NHWC weights and input (run.channels_last)")
    add_retain_memory_option(ap)
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    args = ap.parse_args(argv)
    set_threads(args.threads)
    retained = retain_freed_memory(args.retain_freed_memory)
    rec = bench(
        args.qnet,
        args.batch_size,
        args.iters,
        args.warmup,
        args.act_iters,
        args.device,
        args.bf16,
        args.net_kw,
        args.seed,
        args.compile,
        args.channels_last,
    )
    rec["retain_freed_memory"] = retained
    if args.json:
        print(json.dumps(rec), flush=True)
    else:
        print(
            f"{rec['qnet']}: {rec['params']:,} params, {rec['gflops_forward']:.3f} GFLOP/obs, update "
            f"{rec['update_ms']:.1f} ms ({rec['updates_per_s']:.1f}/s) at batch {rec['batch_size']}, act "
            f"{rec['act_ms']:.2f} ms, {rec['threads']} threads, {rec['device']}, torch {rec['torch']}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
