"""The diffusion trainer end to end: a real tiny dataset, a few steps of a tiny network, stop and resume,
the checkpoint rebuilt by the policy registry with its normaliser, and its paths driven in an env."""

import os
from pathlib import Path

import pytest
import torch

from herd.io.checkpoint import Checkpointer, CheckpointError, load_checkpoint, resolve_checkpoint
from herd.training.settings import ConfigError, check_config

pytest.importorskip("herd.data.scripted_demonstrator")

STEPS = 6
STOP_NOW = "run.max_wall_minutes=1e-9"  # stops after the first step (a resume-free key)


def _tiny(dataset: Path, *more: str) -> tuple[str, ...]:
    return (
        "+experiment=diffusion",
        f"trainer.dataset={dataset}",
        "diffusion.kwargs.down_dims=[8,16]",
        "diffusion.kwargs.step_embed_dim=8",
        "diffusion.inference_steps=4",
        f"trainer.total_steps={STEPS}",
        "trainer.warmup_steps=2",
        "trainer.batch_size=32",
        "trainer.val_fraction=0.25",  # a few demonstrations in val
        "trainer.val_noise_draws=2",
        "run.log_every=1",
        "run.eval_every=2",
        "run.checkpoint_every=4",
        "run.progress_bar=false",
        "logger=csv",
        *more,
    )


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    """Twelve scripted drives in large_empty, collected with herd.collect's Python API."""
    from herd.collect import collect
    from herd.world import WorldConfig

    out = tmp_path_factory.mktemp("demos") / "ds"
    cfg = WorldConfig.from_dict({"layout": "large_empty", "inactivity_cutoff": 10000})
    result = collect(out, episodes=12, world_config=cfg, seed=0, progress=False)
    assert result.kept >= 8
    return out


def compose_config(*overrides: str):
    from hydra import compose, initialize_config_dir

    conf = str(Path(__file__).resolve().parents[2] / "conf")
    with initialize_config_dir(version_base="1.3", config_dir=conf):
        return compose("config", overrides=list(overrides))


@pytest.fixture(scope="module")
def compose(dataset):
    return lambda *more: compose_config(*_tiny(dataset, *more))


def _train(cfg, run_dir: Path) -> dict:
    from herd.train import train

    return train(cfg, run_dir)


@pytest.fixture(scope="module")
def uninterrupted(compose, one_torch_thread, tmp_path_factory) -> tuple[Path, dict]:
    run_dir = tmp_path_factory.mktemp("uninterrupted")
    return run_dir, _train(compose(), run_dir)


@pytest.fixture(scope="module")
def resumed(compose, one_torch_thread, tmp_path_factory) -> tuple[Path, dict, dict]:
    run_dir = tmp_path_factory.mktemp("resumed")
    stopped = _train(compose(STOP_NOW), run_dir)
    return run_dir, stopped, _train(compose(), run_dir)


def _state(run_dir: Path) -> dict:
    return load_checkpoint(resolve_checkpoint(run_dir))[0]


def test_a_run_trains_validates_keeps_the_best_and_logs(uninterrupted, logged_scalar, compose):
    run_dir, result = uninterrupted
    assert result["finished"] and result["frames"] == STEPS and result["dataset_val_demonstrations"] >= 1
    root = run_dir / "checkpoints"
    assert os.readlink(root / "last") == f"step_{STEPS:08d}" and (root / "step_00000004").is_dir()
    best = Checkpointer(root).best_score()
    assert best is not None and best["step"] in (2, 4, 6) and best["best_on"] == "ema"
    assert [s for s, _ in logged_scalar(run_dir, "train/loss")] == list(range(1, STEPS + 1))
    val = logged_scalar(run_dir, "val/loss_ema")
    assert [s for s, _ in val] == [2, 4, 6] and best["val_loss"] == min(v for _, v in val)
    assert [s for s, _ in logged_scalar(run_dir, "val/loss")] == [2, 4, 6]
    state = _state(run_dir)
    assert state["counters"]["steps"] == STEPS and state["ema"]["updates"] == STEPS
    lr = logged_scalar(run_dir, "train/lr")
    peak = compose().trainer.lr  # half of it after the first of 2 warm-up steps, 0 at the end of the cosine
    assert lr[0][1] == pytest.approx(peak / 2) and lr[-1][1] == pytest.approx(0.0, abs=1e-12)


def test_a_stopped_run_resumes_to_the_same_weights_as_an_uninterrupted_one(resumed, uninterrupted):
    run_dir, stopped, rerun = resumed
    assert not stopped["finished"] and stopped["frames"] == 1
    assert rerun["finished"] and rerun["resumed_from"] == str(run_dir / "checkpoints" / "step_00000001")
    assert rerun["frames"] == STEPS
    want, got = _state(uninterrupted[0]), _state(run_dir)
    assert all(torch.equal(want["model"][k], got["model"][k]) for k in want["model"])
    ema_w, ema_g = want["diffusion"]["weights"], got["diffusion"]["weights"]
    assert all(torch.equal(ema_w[k], ema_g[k]) for k in ema_w)


def test_a_finished_run_started_again_trains_nothing(compose, uninterrupted):
    run_dir, result = uninterrupted
    again = _train(compose(), run_dir)
    assert again["finished"] and again["frames"] == STEPS and again["resumed_from"].endswith(f"step_{STEPS:08d}")


def test_another_config_on_the_same_folder_is_refused(compose, uninterrupted):
    with pytest.raises(CheckpointError, match="trainer.lr"):
        _train(compose("trainer.lr=0.0002"), uninterrupted[0])


def test_the_checkpoint_round_trips_with_its_normaliser(uninterrupted, dataset):
    from herd.data import DemoDataset
    from herd.policies import load_policy
    from herd.policies.diffusion_path import DiffusionPathPolicy

    run_dir, _ = uninterrupted
    loaded = load_policy(run_dir, seed=3)
    assert loaded.type == "diffusion_path" and isinstance(loaded.module, DiffusionPathPolicy)
    fitted = DemoDataset(dataset, "train", val_fraction=0.25).normalizer
    saved = loaded.module.normalizer.state_dict()
    assert all(torch.equal(v, saved[k]) for k, v in fitted.state_dict().items())  # the train split's

    state = _state(run_dir)["diffusion"]
    assert state["sampler"]["inference_steps"] == 4 and state["network"]["kwargs"]["down_dims"] == [8, 16]
    again = DiffusionPathPolicy.from_state(state, seed=3)
    from tensordict import TensorDict

    data = DemoDataset(dataset, "val", val_fraction=0.25)
    items = [data[i] for i in range(2)]
    td = TensorDict(
        state=torch.stack([i["state"] for i in items]),
        goal=torch.stack([i["goal"] for i in items]),
        robot_pose=torch.stack([torch.cat((i["waypoints"][0], torch.zeros(1))) for i in items]),
        batch_size=[2],
    )
    a, b = loaded.module(td.clone())["waypoints"], again(td.clone())["waypoints"]
    assert torch.equal(a, b)  # same weights, normaliser and generator seed: the same samples
    assert torch.equal(a[:, -1], td["goal"]) and torch.equal(a[:, 0], td["robot_pose"][:, :2])


def test_q_diffusion_from_two_checkpoints_drives_an_env_with_the_diffusion_low_level(uninterrupted, tmp_path):
    from herd.envs import make_env
    from herd.models import make_qnet
    from herd.policies import load_policy

    qnet = {"name": "lite", "kwargs": {"widths": [8, 8, 8], "blocks": [0, 0, 0]}}
    q_run = Checkpointer(tmp_path / "q" / "checkpoints").save(
        1, {"qnet": make_qnet("lite", **qnet["kwargs"]).state_dict()}, {"qnet": qnet}
    )
    run_dir, _ = uninterrupted
    loaded = load_policy(run_dir, components={"qnet": q_run}, policy_type="q_diffusion", seed=0)
    assert loaded.sources["qnet"] == q_run and loaded.sources["diffusion"] == resolve_checkpoint(run_dir)
    env = make_env("large_empty", seed=0, low_level="diffusion", inactivity_cutoff=50)
    td = env.rollout(2, loaded.module)
    assert td["waypoints"].shape == (2, 32, 2) and td["waypoints_valid"].all()
    assert torch.equal(td["waypoints"][:, -1], td["goal"])
    assert (td["next", "robot_distance"] > 0).any()  # the env followed the sampled paths


def test_train_skips_the_env_evaluation_of_a_path_policy(compose, uninterrupted, capsys):
    _train(compose("eval.episodes=3"), uninterrupted[0])
    assert "no env evaluation: policy.type=diffusion_path" in capsys.readouterr().out


@pytest.mark.parametrize("network", ["lite", "paper"])
def test_the_shipped_experiment_passes_its_checks(dataset, network):
    from herd.train import check_before_start

    check_before_start(compose_config("+experiment=diffusion", f"diffusion={network}", f"trainer.dataset={dataset}"))


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["+trainer.lrr=0.1"], r"trainer\.lrr: unknown key \(did you mean trainer\.lr\?\)"),
        (["trainer.batch_size=0"], r"trainer\.batch_size must be positive"),
        (["trainer.val_fraction=1.0"], r"trainer\.val_fraction must be in \[0, 1\)"),
        (["trainer.best_on=last"], r"trainer\.best_on must be ema or model"),
        (["trainer.lr_schedule=warp"], r"trainer\.lr_schedule must be one of cosine"),
        (["trainer.max_train_episodes=0"], r"trainer\.max_train_episodes must be >= 1 or null"),
        (["diffusion.sampler=euler"], r"diffusion\.sampler must be ddim or ddpm"),
        (["diffusion.timestep_spacing=even"], r"diffusion\.timestep_spacing must be leading, trailing or linspace"),
        (["diffusion.inference_steps=200"], r"diffusion\.inference_steps must be <= train_steps"),
        (["trainer.warmup_steps=100"], r"trainer\.warmup_steps=100 exceeds trainer\.total_steps=6"),
        (["diffusion.name=huge"], r"diffusion\.name=huge: unknown network"),
        (["policy.type=spatial_q"], r"policy\.type=spatial_q needs component\(s\) \['qnet'\]"),
    ],
)
def test_a_bad_setting_is_one_error_before_the_run(compose, overrides, message):
    from herd.train import check_before_start

    with pytest.raises(ConfigError, match=message):
        check_before_start(compose(*overrides))


def test_a_missing_dataset_or_network_section_is_named(tmp_path):
    from herd.train import check_before_start

    with pytest.raises(ConfigError, match=r"trainer\.dataset=.*nowhere: the folder does not exist.*herd\.collect"):
        check_before_start(compose_config("+experiment=diffusion", f"trainer.dataset={tmp_path / 'nowhere'}"))
    cfg = compose_config("trainer=diffusion", "policy.type=diffusion_path", f"trainer.dataset={tmp_path}")
    check_config(cfg)  # the schema alone is satisfied ...
    with pytest.raises(ConfigError, match=r"diffusion: missing .*\+experiment=diffusion.*not a demonstration dataset"):
        check_before_start(cfg)  # ... the trainer names both problems
