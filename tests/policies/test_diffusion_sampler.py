"""DiffusionSampler: inpainted endpoints, seeded noise, scheduler options; the diffusion bench's JSON."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from herd.bench.diffusion import bench
from herd.data.normalizer import DemoNormalizer
from herd.models import ConditionalUnet1D
from herd.policies.diffusion_sampler import DiffusionSampler, sample_waypoints

ROOT = Path(__file__).resolve().parents[2]
TINY = {"down_dims": (8, 16), "kernel_size": 3, "n_groups": 4, "step_embed_dim": 8}


# 2 OpenMP threads on the shared 2-core machine stall each op under load (seconds per sample); 1 is fast
pytestmark = pytest.mark.usefixtures("one_torch_thread")


@pytest.fixture(scope="module")
def net():
    torch.manual_seed(0)
    return ConditionalUnet1D(**TINY).eval()


def _inputs(b=3, seed=1):
    g = torch.Generator().manual_seed(seed)
    cond = torch.rand(b, 26, generator=g) * 2 - 1
    return cond, torch.rand(b, 2, generator=g) * 2 - 1, torch.rand(b, 2, generator=g) * 2 - 1


@pytest.mark.parametrize("kind,steps", [("ddim", 15), ("ddpm", 15), ("ddim", 4)])
def test_endpoints_held_exactly(net, kind, steps):
    cond, start, goal = _inputs()
    x = DiffusionSampler(net, sampler=kind, inference_steps=steps).sample(
        cond, start, goal, torch.Generator().manual_seed(0)
    )
    assert x.shape == (3, 32, 2) and torch.isfinite(x).all()
    assert torch.equal(x[:, 0], start) and torch.equal(x[:, -1], goal)
    assert x.abs().max() <= 3.0  # clipped x0 keeps the path near [-1, 1]


def test_inpainting_before_every_model_call(net):
    cond, start, goal = _inputs()
    seen = []

    def spy(sample, t, c):
        seen.append(sample.clone())
        return net(sample, t, c)

    DiffusionSampler(spy, inference_steps=5).sample(cond, start, goal, torch.Generator().manual_seed(0))
    assert len(seen) == 5
    for s in seen:
        assert torch.equal(s[:, 0], start) and torch.equal(s[:, -1], goal)


@pytest.mark.parametrize("kind", ["ddim", "ddpm"])
def test_seeded_generator_reproduces_and_differs(net, kind):
    cond, start, goal = _inputs()
    s = DiffusionSampler(net, sampler=kind, inference_steps=6)
    a = s.sample(cond, start, goal, torch.Generator().manual_seed(7))
    b = s.sample(cond, start, goal, torch.Generator().manual_seed(7))
    c = s.sample(cond, start, goal, torch.Generator().manual_seed(8))
    assert torch.equal(a, b)
    assert (a - c).abs().max() > 1e-4
    # one generator carried through an episode: consecutive calls draw fresh noise
    g = torch.Generator().manual_seed(7)
    first, second = s.sample(cond, start, goal, g), s.sample(cond, start, goal, g)
    assert torch.equal(first, a) and (second - first).abs().max() > 1e-4


@pytest.mark.parametrize("kind", ["ddim", "ddpm"])
def test_one_generator_per_element_is_batch_independent(net, kind):
    cond, start, goal = _inputs(b=3)
    s = DiffusionSampler(net, sampler=kind, inference_steps=5)
    batch = s.sample(cond, start, goal, [torch.Generator().manual_seed(i) for i in (10, 11, 12)])
    alone = s.sample(cond[1:2], start[1:2], goal[1:2], [torch.Generator().manual_seed(11)])
    assert torch.allclose(batch[1], alone[0], atol=1e-5)  # element 1's path does not depend on its batch
    with pytest.raises(ValueError, match="generators"):
        s.sample(cond, start, goal, [torch.Generator()])


def test_scheduler_options(net):
    assert (DiffusionSampler(net).sampler, DiffusionSampler(net).inference_steps) == ("ddim", 15)  # the paper's text
    ddpm15 = DiffusionSampler(net, sampler="ddpm")  # the reference code's sampler (docs/low_level.md, "Sampler")
    assert ddpm15.timesteps == list(range(84, -1, -6))  # the reference's sampler: leading spacing
    assert type(ddpm15.scheduler).__name__ == "DDPMScheduler"
    ddim = DiffusionSampler(net, sampler="ddim")
    assert type(ddim.scheduler).__name__ == "DDIMScheduler" and len(ddim.timesteps) == 15
    assert ddim.timesteps == ddpm15.timesteps
    assert DiffusionSampler(net, sampler="ddpm", inference_steps=100).timesteps == list(range(99, -1, -1))
    trailing = DiffusionSampler(net, sampler="ddim", timestep_spacing="trailing")
    assert trailing.timesteps[0] == 99 and len(trailing.timesteps) == 15
    tr = ddim.training_scheduler
    cfg = tr.config
    assert (cfg.num_train_timesteps, cfg.beta_schedule, cfg.prediction_type) == (100, "squaredcos_cap_v2", "epsilon")
    assert cfg.clip_sample and cfg.variance_type == "fixed_small"
    assert ddim.scheduler.config.clip_sample  # DDIM inherits the training config
    x0, n = torch.zeros(2, 32, 2), torch.ones(2, 32, 2)
    assert tr.add_noise(x0, n, torch.tensor([0, 99])).shape == (2, 32, 2)
    for bad in (
        {"sampler": "euler"},
        {"inference_steps": 0},
        {"inference_steps": 101},
        {"timestep_spacing": "x"},
        {"eta": -1.0},
    ):
        with pytest.raises(ValueError):
            DiffusionSampler(net, **bad)


def test_sample_waypoints_raw_endpoints(net):
    g = torch.Generator().manual_seed(0)
    norm = DemoNormalizer.fit(
        {
            "state": torch.rand(50, 24, generator=g) * 10,
            "goal": torch.rand(50, 2, generator=g) * 10,
            "waypoints": torch.rand(50, 32, 2, generator=g) * 10,
        }
    )
    state, goal, start = torch.rand(2, 24) * 10, torch.rand(2, 2) * 10, torch.rand(2, 2) * 10
    path = sample_waypoints(DiffusionSampler(net, inference_steps=3), norm, state, goal, start, g)
    assert path.shape == (2, 32, 2)
    assert torch.equal(path[:, 0], start) and torch.equal(path[:, -1], goal)


def test_bench_cli_json():
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    cmd = [sys.executable, "-m", "herd.bench.diffusion", "--preset", "lite", "--batch-size", "2", "--sampler", "ddim"]
    cmd += ["--inference-steps", "3", "--train-batch-size", "8", "--iters", "2", "--warmup", "1", "--threads", "1"]
    cmd += ["--net-kw", json.dumps({"down_dims": [8, 16], "n_groups": 4, "step_embed_dim": 8}), "--json"]
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=120, check=True)
    lines = [ln for ln in out.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1
    rec = json.loads(lines[0])
    for key in (
        "sample_ms",
        "train_step_ms",
        "params",
        "preset",
        "batch_size",
        "sampler",
        "inference_steps",
        "threads",
        "torch",
        "train_batch_size",
    ):
        assert key in rec, key
    assert rec["sample_ms"] > 0 and rec["train_step_ms"] > 0 and rec["params"] > 0
    assert (rec["preset"], rec["batch_size"], rec["inference_steps"], rec["threads"]) == ("lite", 2, 3, 1)


def test_bench_defaults_and_errors():
    kw = {"down_dims": [8], "n_groups": 4, "step_embed_dim": 8}
    rec = bench("lite", sampler="ddpm", iters=1, warmup=0, train_iters=0, net_kw=kw)
    assert rec["inference_steps"] == 100 and rec["train_step_ms"] is None
    with pytest.raises(ValueError, match="iters"):
        bench("lite", iters=0)


@pytest.mark.parametrize("kind", ["ddim", "ddpm"])
def test_precomputed_film_path_equals_plain_forward(net, kind):
    # the sampler's fast path (FiLM of all steps in one call, then denoise) is the model's forward
    cond, start, goal = _inputs()
    s_fast = DiffusionSampler(net, sampler=kind, inference_steps=5)
    s_plain = DiffusionSampler(lambda x, t, c: net(x, t, c), sampler=kind, inference_steps=5)
    a = s_fast.sample(cond, start, goal, torch.Generator().manual_seed(3))
    b = s_plain.sample(cond, start, goal, torch.Generator().manual_seed(3))
    assert torch.allclose(a, b, atol=1e-5)


@pytest.mark.parametrize("steps,spacing", [(15, "leading"), (4, "trailing"), (7, "linspace")])
def test_eta0_ddim_loop_equals_diffusers_step_bit_for_bit(net, steps, spacing):
    """The 4-op DDIM update (eta 0) against diffusers' DDIMScheduler.step on the same noise."""
    cond, start, goal = _inputs()
    fast = DiffusionSampler(net, inference_steps=steps, timestep_spacing=spacing)
    reference = DiffusionSampler(net, inference_steps=steps, timestep_spacing=spacing)
    reference._ddim = None  # diffusers' step, as before the fast loop
    a = fast.sample(cond, start, goal, torch.Generator().manual_seed(5))
    b = reference.sample(cond, start, goal, torch.Generator().manual_seed(5))
    assert torch.equal(a, b)


def test_the_fast_loop_inpaints_before_every_denoise(net):
    cond, start, goal = _inputs()
    sampler = DiffusionSampler(net, inference_steps=5)
    seen, denoise = [], net.denoise

    def spy(sample, film):
        seen.append(sample.clone())
        return denoise(sample, film)

    net.denoise = spy
    try:
        sampler.sample(cond, start, goal, torch.Generator().manual_seed(0))
    finally:
        del net.denoise
    assert len(seen) == 5
    for s in seen:
        assert torch.equal(s[:, 0], start) and torch.equal(s[:, -1], goal)


def test_the_compiled_loop_matches_the_eager_one_to_float_tolerance():
    torch.manual_seed(0)
    small = ConditionalUnet1D(**TINY).eval()
    cond, start, goal = _inputs(b=1)
    eager = DiffusionSampler(small, inference_steps=3)
    compiled = DiffusionSampler(small, inference_steps=3).compile()
    assert compiled._loop is not compiled._denoising_loop
    a = eager.sample(cond, start, goal, torch.Generator().manual_seed(2))
    b = compiled.sample(cond, start, goal, torch.Generator().manual_seed(2))
    assert torch.allclose(a, b, atol=1e-5) and torch.equal(b[:, 0], start) and torch.equal(b[:, -1], goal)
    assert DiffusionSampler(small, sampler="ddpm", inference_steps=3).compile()._loop.__name__ == "_denoising_loop"
