"""Every paper experiment composes, trains a few steps with its own low level and reward, and evaluates.

The shipped lite diffusion checkpoint is the low level of the HeRD rows, so the path policy in the loop
is a trained one; each run is tiny (a few steps, short episodes).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from herd.io.checkpoint import resolve_checkpoint
from herd.policies.hierarchical import HierarchicalLowLevel
from herd.policies.registry import load_policy
from herd.train import train
from herd.training.settings import ConfigError

CONF = str(Path(__file__).resolve().parents[2] / "conf")
DIFFUSION = str(Path(__file__).resolve().parents[2] / "experiments" / "diffusion_paths" / "checkpoint_best")
TINY = (
    "env=small_empty",
    "env.inactivity_cutoff=4",
    "trainer.total_steps=6",
    "trainer.learning_starts=4",
    "trainer.batch_size=2",
    "trainer.buffer_size=16",
    "run.log_every=1",
    "run.eval_every=0",
    "run.progress_bar=false",
    "run.threads=1",
    "eval.layouts=[small_empty]",
    "eval.episodes=1",
    "eval.videos=0",
    "logger=csv",
)
# experiment -> (env.low_level, policy.type, reward.progress, reward.step_distance_penalty, stop rule)
EXPECTED = {
    "sam": ("spfa", "spatial_q", "sum", False, "paper"),
    "herd": ("herd", "herd", "max", True, "main"),
    "no_diffusion": ("spfa", "spatial_q", "max", True, "paper"),
    "only_diffusion": ("diffusion", "q_diffusion", "max", True, "main"),
    "cumulative_progress": ("herd", "herd", "sum", True, "main"),
    "no_step_penalty": ("herd", "herd", "max", False, "main"),
}


def compose_config(*overrides: str):
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("config", overrides=list(overrides))


def _config(experiment: str, *extra: str):
    diffusion = () if experiment in ("sam", "no_diffusion") else (f"policy.checkpoints.diffusion={DIFFUSION}",)
    return compose_config(f"+experiment={experiment}", *TINY, *diffusion, *extra)


@pytest.mark.parametrize("experiment", sorted(EXPECTED))
def test_each_experiment_trains_a_few_steps_and_evaluates(experiment, tmp_path):
    cfg = _config(experiment)
    low_level, policy_type, progress, penalty, stop_rule = EXPECTED[experiment]
    assert cfg.name == experiment
    assert (cfg.env.low_level, cfg.policy.type) == (low_level, policy_type)
    assert (cfg.reward.progress, cfg.reward.step_distance_penalty) == (progress, penalty)
    assert cfg.env.controller.stop_rule == stop_rule
    assert cfg.env.layout == "small_empty"  # overridden here; the HeRD rows train on large_mixed by default
    result = train(cfg, tmp_path / "run")
    assert result["finished"] and result["frames"] >= 10
    assert result["eval"][policy_type if policy_type != "spatial_q" else "dqn"]["small_empty"]["episodes"] == 1
    recorded = json.loads((resolve_checkpoint(tmp_path / "run") / "config.json").read_text())
    assert recorded["policy"]["type"] == policy_type
    fractions = list((tmp_path / "run" / "logs").rglob("scalars/train/diffusion_fraction.csv"))
    assert bool(fractions) == (low_level == "herd")  # HeRD logs the share of steps the diffusion model drew
    policy = load_policy(tmp_path / "run")
    routers = [m for m in policy.module.modules() if isinstance(m, HierarchicalLowLevel)]
    assert len(routers) == (1 if low_level == "herd" else 0)


@pytest.mark.parametrize("experiment", ["herd", "no_diffusion", "only_diffusion"])
def test_the_herd_rows_train_on_large_mixed_and_compose_with_the_paper_presets(experiment):
    cfg = compose_config(f"+experiment={experiment}", "qnet=paper", "diffusion=paper")
    assert cfg.env.layout == "large_mixed"
    assert (cfg.qnet.name, cfg.diffusion.name) == ("paper", "paper")
    assert list(cfg.eval.layouts) == ["small_empty", "small_columns", "large_columns", "large_divider"]
    # the paper's text and design, DDIM-15, whatever the preset (docs/low_level.md, "Sampler")
    for preset in (cfg, compose_config(f"+experiment={experiment}")):
        assert (preset.diffusion.sampler, preset.diffusion.inference_steps) == ("ddim", 15)


def test_the_stall_penalty_row_is_herd_with_turning_in_place_charged():
    herd, row = compose_config("+experiment=herd"), compose_config("+experiment=herd_stall_penalty")
    assert row.name == "herd_stall_penalty" and row.reward.non_movement_turn_deg == 360.0
    for key in ("env", "policy", "trainer", "qnet", "diffusion", "eval"):
        assert row[key] == herd[key], key  # one change from HeRD: the reward's non-movement turn threshold
    assert {k: v for k, v in row.reward.items() if k != "non_movement_turn_deg"} == {
        k: v for k, v in herd.reward.items() if k != "non_movement_turn_deg"
    }


def test_a_diffusion_checkpoint_of_another_preset_is_refused_before_training(tmp_path):
    from herd.train import check_before_start

    with pytest.raises(ConfigError, match="holds the lite network"):
        check_before_start(_config("herd", "diffusion=paper"))
    with pytest.raises(ConfigError, match="policy.checkpoints.diffusion"):
        check_before_start(_config("herd", f"policy.checkpoints.diffusion={tmp_path / 'missing'}"))
    with pytest.raises(ConfigError, match="trains policy.type=herd"):
        check_before_start(_config("herd", "policy.type=q_diffusion"))


def test_a_stopped_herd_run_resumes_to_the_weights_of_an_uninterrupted_one(tmp_path):
    """The diffusion noise streams are checkpointed with the run, so the resumed run draws the same paths."""
    import torch

    from herd.io.checkpoint import load_checkpoint

    steps = ("trainer.total_steps=40", "trainer.learning_starts=8", "run.checkpoint_every=8", "eval.episodes=0")
    full = train(_config("herd", *steps), tmp_path / "full")
    stopped = train(_config("herd", *steps, "run.max_wall_minutes=1e-9"), tmp_path / "stopped")
    assert not stopped["finished"] and stopped["frames"] < full["frames"]
    resumed = train(_config("herd", *steps), tmp_path / "stopped")
    assert resumed["finished"] and resumed["resumed_from"] and resumed["frames"] == full["frames"]
    want = load_checkpoint(resolve_checkpoint(tmp_path / "full"))[0]
    got = load_checkpoint(resolve_checkpoint(tmp_path / "stopped"))[0]
    assert want["path_noise"] == got["path_noise"]
    for key, value in want["qnet"].items():
        assert torch.equal(value, got["qnet"][key]), key


@pytest.mark.parametrize("experiment", ["herd", "no_diffusion"])
@pytest.mark.parametrize("warmup", ["uniform", "policy"])
def test_the_warm_up_is_uniform_or_the_policy_whatever_the_low_level(experiment, warmup, tmp_path):
    """trainer.warmup=uniform draws random pixels before learning starts (reference); policy keeps the
    epsilon-greedy actor (eps_init, here 0: greedy), as fine-tuning from trainer.init_qnet wants."""
    import copy

    from herd.policies.q_actor import make_qvalue_actor
    from herd.training.dqn_trainer import DQNTrainer

    cfg = _config(
        experiment,
        "trainer.total_steps=1",
        "trainer.learning_starts=12",
        "trainer.eps_init=0.0",
        "trainer.eps_end=0.0",
        f"trainer.warmup={warmup}",
        "eval.episodes=0",
    )
    with DQNTrainer(cfg, tmp_path / "run") as trainer:
        initial = make_qvalue_actor(copy.deepcopy(trainer.net).eval())
        trainer.run()
        warm = trainer.buffer.storage[:12]
    greedy = initial(warm.select("observation").clone())["action"]
    same = (greedy == warm["action"]).float().mean().item()
    assert same == 1.0 if warmup == "policy" else same < 0.5


def test_herd_trains_with_parallel_envs(tmp_path):
    """num_envs > 1: the router asks each ParallelEnv worker about its own row inside TorchRL's Collector."""
    result = train(_config("herd", "run.num_envs=2", "eval.episodes=0"), tmp_path / "run")
    assert result["finished"] and result["frames"] >= 10
    (fractions,) = (tmp_path / "run" / "logs").rglob("scalars/train/diffusion_fraction.csv")
    assert all(0.0 <= float(line.split(",")[1]) <= 1.0 for line in fractions.read_text().split())


def test_the_runs_sampler_options_apply_to_the_checkpoints_model(tmp_path):
    """diffusion.sampler / inference_steps of the HeRD run, not the diffusion checkpoint's, in training and after."""
    from herd.policies.diffusion_path import DiffusionPathPolicy
    from herd.training.dqn_trainer import build_low_level

    cfg = _config("herd", "diffusion.sampler=ddpm", "diffusion.inference_steps=5", "eval.episodes=0")
    low = build_low_level(cfg, seed=0)
    assert (low.path_policy.sampler.sampler, low.path_policy.sampler.inference_steps) == ("ddpm", 5)
    train(cfg, tmp_path / "run")
    (path_policy,) = [m for m in load_policy(tmp_path / "run").module.modules() if isinstance(m, DiffusionPathPolicy)]
    assert (path_policy.sampler.sampler, path_policy.sampler.inference_steps) == ("ddpm", 5)
