"""Real run folders, made by `python -m herd.train`, passed back unquoted through every key that takes a run.

In a temporary working folder: a tiny SAM run; a tiny diffusion run that is evaluated as q_diffusion
with that SAM run as `policy.checkpoints.qnet`; then the SAM folder as `trainer.init_qnet` and as
herd.collect's `checkpoint=`, the diffusion folder as `policy.checkpoints.diffusion`, and a run folder of
the old spelling resumed in place.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_dir

from herd.io.checkpoint import RESUME_FREE_KEYS, resolve_checkpoint
from herd.io.run_names import legacy_run_name

pytest.importorskip("herd.data.scripted_demonstrator")

CONF = str(Path(__file__).resolve().parents[2] / "conf")
ENV = {**os.environ, "RL_LOGGING_LEVEL": "WARNING", "WANDB_MODE": "disabled", "OMP_NUM_THREADS": "1"}
QUIET = ("run.progress_bar=false", "run.threads=1", "logger=csv")
SAM = (
    "+experiment=sam",
    "env=small_empty",
    "env.inactivity_cutoff=4",
    "qnet.kwargs.widths=[8,8,8]",
    "qnet.kwargs.blocks=[0,0,0]",
    "trainer.total_steps=10",
    "trainer.learning_starts=5",
    "trainer.batch_size=4",
    "trainer.buffer_size=64",
    "run.eval_every=0",
    "eval.episodes=0",
)
DIFFUSION_NET = (
    "diffusion.kwargs.down_dims=[8,16]",
    "diffusion.kwargs.step_embed_dim=8",
    "diffusion.inference_steps=4",
)
DIFFUSION = (
    "+experiment=diffusion",
    "trainer.dataset=demos",
    *DIFFUSION_NET,
    "trainer.total_steps=4",
    "trainer.warmup_steps=2",
    "trainer.batch_size=32",
    "trainer.val_fraction=0.25",
    "trainer.val_noise_draws=2",
    "run.eval_every=2",
    "run.checkpoint_every=4",
)


def _command(cwd: Path, module: str, *args: str) -> subprocess.CompletedProcess:
    out = subprocess.run(
        [sys.executable, "-m", module, *args], capture_output=True, text=True, env=ENV, cwd=cwd, timeout=300
    )
    assert out.returncode == 0, out.stdout + out.stderr
    return out


def _train(cwd: Path, *args: str) -> dict:
    """herd.train's printed result (its run_dir relative to `cwd`)."""
    out = _command(cwd, "herd.train", *args, *QUIET).stdout
    result = json.loads(next(line for line in out.splitlines() if line.startswith('{"frames"')))
    result["run_dir"] = str(Path(result["run_dir"]).relative_to(cwd))
    return result


def _compose(*overrides: str):
    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("config", overrides=list(overrides))


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict:
    from herd.collect import collect
    from herd.world import WorldConfig

    cwd = tmp_path_factory.mktemp("work")
    sam = _train(cwd, *SAM)
    world = WorldConfig.from_dict({"layout": "large_empty", "inactivity_cutoff": 10000})
    assert collect(cwd / "demos", episodes=12, world_config=world, seed=0, progress=False).kept >= 8
    diffusion = _train(  # item: policy.checkpoints.qnet, a declared key (no `+`), composes q_diffusion
        cwd,
        *DIFFUSION,
        "policy.type=q_diffusion",
        f"policy.checkpoints.qnet={sam['run_dir']}",
        "eval.episodes=1",
        "eval.layouts=[small_empty]",
        "eval.videos=0",
        "env.inactivity_cutoff=2",
    )
    return {"cwd": cwd, "sam": sam, "diffusion": diffusion}


def test_run_folder_names_hold_no_hydra_syntax(runs):
    for run in ("sam", "diffusion"):
        name = Path(runs[run]["run_dir"]).name
        assert not set(name) & set("=,+'\"[]{}:"), name


def test_policy_checkpoints_qnet_gives_the_diffusion_run_its_q_network(runs, monkeypatch):
    from herd.policies.registry import load_policy

    diffusion, sam = runs["diffusion"], runs["sam"]
    monkeypatch.chdir(runs["cwd"])  # the recorded folder is relative, as typed
    summary = json.loads((Path(diffusion["run_dir"]) / "eval" / "step_00000004" / "summary.json").read_text())
    assert diffusion["finished"] and summary["q_diffusion"]["small_empty"]["episodes"] == 1  # played in the env
    policy = load_policy(diffusion["run_dir"])  # the Q-network from the run's own policy.checkpoints.qnet
    assert policy.type == "q_diffusion" and policy.sources["qnet"] == resolve_checkpoint(sam["run_dir"])
    assert policy.config["policy"]["checkpoints"] == {"qnet": sam["run_dir"], "diffusion": None}


def test_trainer_init_qnet_takes_a_run_folder(runs, monkeypatch):
    from herd.policies.registry import load_component
    from herd.train import check_before_start

    monkeypatch.chdir(runs["cwd"])
    cfg = _compose(*SAM, *QUIET, "seed=1", f"trainer.init_qnet={runs['sam']['run_dir']}", "trainer.warmup=policy")
    check_before_start(cfg)
    assert load_component("qnet", cfg.trainer.init_qnet) is not None


def test_policy_checkpoints_diffusion_takes_a_run_folder(runs, monkeypatch):
    from herd.train import check_before_start

    monkeypatch.chdir(runs["cwd"])
    folder = runs["diffusion"]["run_dir"]
    cfg = _compose("+experiment=herd", *DIFFUSION_NET, *SAM[1:], *QUIET, f"policy.checkpoints.diffusion={folder}")
    check_before_start(cfg)  # the folder resolves and holds this config's network
    assert cfg.policy.checkpoints.diffusion == folder


def test_herd_collect_checkpoint_takes_a_run_folder(runs):
    out = _command(
        runs["cwd"],
        "herd.collect",
        f"checkpoint={runs['sam']['run_dir']}",
        "episodes=1",
        "out=more",
        "progress_bar=false",
    )
    assert "of 1 drives" in out.stdout, out.stdout


def test_a_run_folder_of_the_old_spelling_is_resumed_in_place(runs, tmp_path):
    sam = runs["cwd"] / runs["sam"]["run_dir"]
    overrides = yaml.safe_load((sam / ".hydra" / "overrides.yaml").read_text())
    old = tmp_path / "runs" / "sam" / legacy_run_name(overrides, RESUME_FREE_KEYS)
    assert "=" in old.name and "," in old.name
    shutil.copytree(sam, old)  # a run trained before the rename, under its name of then
    again = _train(tmp_path, *SAM)
    assert again["run_dir"] == str(old.relative_to(tmp_path))
    assert again["resumed_from"] == str(old / "checkpoints" / "step_00000015") and again["finished"]
    assert sorted(p.name for p in old.parent.iterdir()) == sorted([old.name, "latest"])  # no second folder
