"""Path-sampling and training-step throughput of the diffusion U-Net, on random condition batches.

    python -m herd.bench.diffusion --preset lite --batch-size 1 --sampler ddim --threads 1 --json

`sample_ms` is one call of DiffusionSampler.sample on a batch: every denoising step, inpainting and the
initial noise included. `train_step_ms` is one training step at `--train-batch-size` (default 256, the
reference's): timestep and noise draws, add_noise, forward, MSE on the noise, backward, AdamW step
(lr 1e-4, betas 0.95/0.999, weight decay 1e-6, the reference's). Both are medians over `--iters` after
`--warmup` untimed calls (with an even count, the upper median). `*_cpu_ms` are medians of the process's
CPU time per call: with 1 thread on a shared machine, an estimate of the wall time on an idle core (time
spent descheduled is not counted); with more threads it adds up every thread's time, spinning included.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence

import torch
from torch import nn

from herd.io.threads import add_threads_option, set_threads
from herd.models import UNET_PRESETS, make_unet
from herd.policies.diffusion_sampler import SAMPLERS, DiffusionSampler

COND_DIM, HORIZON = 26, 32


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _median(xs: list[float]) -> float:
    xs = sorted(xs)
    return xs[len(xs) // 2]


def _time(fn: Callable[[], object], iters: int, warmup: int, device: torch.device) -> tuple[list[float], list[float]]:
    """Wall and process-CPU seconds of each of `iters` calls after `warmup` untimed ones."""
    for _ in range(warmup):
        fn()
    wall, cpu = [], []
    for _ in range(iters):
        _sync(device)
        t, c = time.perf_counter(), time.process_time()
        fn()
        _sync(device)
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return wall, cpu


def count_params(net: nn.Module) -> int:
    """Trainable parameters."""
    return sum(p.numel() for p in net.parameters() if p.requires_grad)


def bench(
    preset: str = "lite",
    batch_size: int = 1,
    sampler: str = "ddim",
    inference_steps: int | None = None,
    train_batch_size: int = 256,
    iters: int = 20,
    warmup: int = 3,
    train_iters: int | None = None,
    device: str = "cpu",
    net_kw: dict | None = None,
    seed: int = 0,
    compile_loop: bool = False,
) -> dict:
    """Time `iters` sample calls and `train_iters` (default `iters`) training steps; returns the JSON record.

    `inference_steps` defaults to 15 for ddim and 100 (every training step) for ddpm. `train_iters=0`
    skips the training step (train_step_ms is then null). `compile_loop`: DiffusionSampler.compile() first
    (run.compile), its compile time not counted.
    """
    steps = inference_steps if inference_steps is not None else (15 if sampler == "ddim" else 100)
    train_iters = iters if train_iters is None else train_iters
    if iters < 1 or warmup < 0 or batch_size < 1 or train_batch_size < 1 or train_iters < 0:
        got = f"iters={iters}, warmup={warmup}, batch_size={batch_size}, train_batch_size={train_batch_size}"
        raise ValueError(f"need iters, batch sizes >= 1 and warmup, train_iters >= 0, got {got}")
    torch.manual_seed(seed)
    dev = torch.device(device)
    net = make_unet(preset, **(net_kw or {})).to(dev)
    ds = DiffusionSampler(net, sampler=sampler, inference_steps=steps)
    if compile_loop:
        ds.compile()
    g = torch.Generator(dev).manual_seed(seed)
    cond = torch.rand(batch_size, COND_DIM, generator=g, device=dev) * 2 - 1  # [B, 26] in the normalised range
    start, goal = cond[:, :2].clone(), cond[:, -2:].clone()  # [B, 2]

    net.eval()
    sample_s, sample_cpu = _time(lambda: ds.sample(cond, start, goal, g), iters, warmup, dev)

    train_s: list[float] = []
    train_cpu: list[float] = []
    if train_iters:
        net.train()
        opt = torch.optim.AdamW(net.parameters(), lr=1e-4, betas=(0.95, 0.999), weight_decay=1e-6)
        sched = ds.training_scheduler
        x0 = torch.rand(train_batch_size, HORIZON, 2, generator=g, device=dev) * 2 - 1  # [N, 32, 2]
        tcond = torch.rand(train_batch_size, COND_DIM, generator=g, device=dev) * 2 - 1  # [N, 26]

        def train_step() -> None:
            noise = torch.randn(x0.shape, generator=g, device=dev)
            t = torch.randint(0, ds.train_steps, (train_batch_size,), generator=g, device=dev)
            pred = net(sched.add_noise(x0, noise, t), t, tcond)
            loss = nn.functional.mse_loss(pred, noise)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()

        train_s, train_cpu = _time(train_step, train_iters, warmup, dev)
    return {
        "preset": preset,
        "net_kw": net_kw or {},
        "params": count_params(net),
        "batch_size": batch_size,
        "sampler": sampler,
        "inference_steps": steps,
        "sample_ms": 1e3 * _median(sample_s),
        "sample_ms_min": 1e3 * min(sample_s),
        "sample_cpu_ms": 1e3 * _median(sample_cpu),
        "train_batch_size": train_batch_size,
        "train_step_ms": 1e3 * _median(train_s) if train_s else None,
        "train_step_ms_min": 1e3 * min(train_s) if train_s else None,
        "train_step_cpu_ms": 1e3 * _median(train_cpu) if train_cpu else None,
        "iters": iters,
        "train_iters": train_iters,
        "threads": torch.get_num_threads(),
        "device": str(dev) if dev.type == "cpu" else torch.cuda.get_device_name(dev),
        "compile": compile_loop,
        "torch": torch.__version__,
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", choices=sorted(UNET_PRESETS), default="lite")
    ap.add_argument("--batch-size", type=int, default=1, help="paths per sample call")
    ap.add_argument("--sampler", choices=SAMPLERS, default="ddim")
    ap.add_argument("--inference-steps", type=int, default=None, help="default: 15 (ddim), 100 (ddpm)")
    ap.add_argument("--train-batch-size", type=int, default=256)
    ap.add_argument("--iters", type=int, default=20)
    ap.add_argument("--train-iters", type=int, default=None, help="default: --iters; 0 skips the training step")
    ap.add_argument("--warmup", type=int, default=3)
    add_threads_option(ap)
    ap.add_argument("--device", default="cpu", help="cpu or cuda")
    kw_help = "network kwargs as JSON over the preset, e.g. '{\"down_dims\": [32, 64]}'"
    ap.add_argument("--net-kw", type=json.loads, default=None, help=kw_help)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--compile", action="store_true", help="torch.compile the sampling loop (run.compile)")
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    args = ap.parse_args(argv)
    set_threads(args.threads)
    try:
        rec = bench(
            args.preset,
            args.batch_size,
            args.sampler,
            args.inference_steps,
            args.train_batch_size,
            args.iters,
            args.warmup,
            args.train_iters,
            args.device,
            args.net_kw,
            args.seed,
            args.compile,
        )
    except ValueError as e:
        ap.error(str(e))
    if args.json:
        print(json.dumps(rec), flush=True)
    else:
        train = f"{rec['train_step_ms']:.1f} ms" if rec["train_step_ms"] is not None else "not timed"
        print(
            f"{rec['preset']}: {rec['params']:,} params; {rec['sampler']}-{rec['inference_steps']} sample "
            f"{rec['sample_ms']:.1f} ms at batch {rec['batch_size']}; train step {train} at batch "
            f"{rec['train_batch_size']}; {rec['threads']} threads, {rec['device']}, torch {rec['torch']}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
