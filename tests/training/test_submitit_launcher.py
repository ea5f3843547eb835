"""The submitit launchers of conf/hydra/launcher/: jobs land in the single command's run folders.

`hydra/launcher=local` runs a tiny sweep through submitit's local executor (pickled jobs, one process
each, logs in runs/.submitit/); `hydra/launcher=slurm` is run against stand-ins for `srun`/`sbatch`
that keep the batch script submitit writes and refuse the submission, so the SLURM options of
slurm.yaml are checked without a cluster. The commands run in a temporary working folder.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

from omegaconf import OmegaConf

from herd.io.checkpoint import load_checkpoint, resolve_checkpoint

SEEDS = (0, 1)
NAMED = (  # the overrides that name a run, seed aside (as in test_sweep_resume.py)
    "+experiment=sam",
    "env=small_empty",
    "env.inactivity_cutoff=4",
    "trainer.total_steps=10",
    "trainer.learning_starts=5",
    "trainer.batch_size=2",
    "trainer.buffer_size=16",
    "run.log_every=1",
)
UNNAMED = ("eval.episodes=0", "logger=csv", "run.progress_bar=false", "run.threads=1")  # 2 jobs, 2 cores
ENV = {**os.environ, "RL_LOGGING_LEVEL": "WARNING", "WANDB_MODE": "disabled"}


def _multirun(cwd: Path, *args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    seeds = ",".join(map(str, SEEDS))
    cmd = [sys.executable, "-m", "herd.train", "-m", *args, *NAMED, f"seed={seeds}", *UNNAMED]
    return subprocess.run(cmd, capture_output=True, text=True, env=env or ENV, cwd=cwd, timeout=300)


def _results(log: Path) -> list[dict]:
    decoder, text = json.JSONDecoder(), log.read_text()
    starts, at = [], text.find('{"frames"')
    while at >= 0:
        starts.append(at)
        at = text.find('{"frames"', at + 1)
    return [decoder.raw_decode(text, at)[0] for at in starts]


def test_a_submitit_local_sweep_trains_every_job_in_its_run_folder(tmp_path):
    out = _multirun(tmp_path, "hydra/launcher=local")
    assert out.returncode == 0, out.stdout + out.stderr
    runs = tmp_path / "runs"
    launcher = OmegaConf.load(runs / "multirun.yaml").hydra.launcher
    assert launcher._target_.endswith("submitit_launcher.LocalLauncher") and launcher.timeout_min == 60
    # each job's stdout is in submitit's log, runs/.submitit/<job id>/<job id>_0_log.out
    logs = sorted((runs / ".submitit").glob("*/*_0_log.out"))
    assert len(logs) == len(SEEDS), out.stdout + out.stderr
    results = [r for log in logs for r in _results(log)]
    from herd.io.run_names import run_name
    from herd.training.run_folder import name_free_keys

    named = {seed: run_name([*NAMED, f"seed={seed}", *UNNAMED], name_free_keys()) for seed in SEEDS}
    folders = {runs / "sam" / name: seed for seed, name in named.items()}  # the single command's names
    assert sorted(r["run_dir"] for r in results) == sorted(map(str, folders))  # the single command's folders
    for result in results:
        assert result["finished"] and result["resumed_from"] is None and result["frames"] == 15
    for run_dir, seed in folders.items():
        state, config = load_checkpoint(resolve_checkpoint(run_dir))
        assert state["counters"]["frames"] == 15 and config["seed"] == seed


def test_the_slurm_launcher_submits_one_array_with_the_configured_sbatch_options(tmp_path):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "srun").write_text("#!/bin/sh\nexit 0\n")  # submitit only checks that it exists
    (bin_dir / "sbatch").write_text('#!/bin/sh\ncp "$1" "$SBATCH_RECORD"\necho "sbatch: no cluster" >&2\nexit 1\n')
    for tool in ("srun", "sbatch"):
        (bin_dir / tool).chmod(0o755)
    script = tmp_path / "sbatch_script.sh"
    env = {
        **ENV,
        "PATH": f"{bin_dir}{os.pathsep}{ENV['PATH']}",
        "SBATCH_RECORD": str(script),
        "HERD_SLURM_PARTITION": "gpu",
    }
    out = _multirun(tmp_path, "hydra/launcher=slurm", env=env)
    assert out.returncode != 0 and "sbatch: no cluster" in out.stderr, out.stdout + out.stderr
    lines = set(script.read_text().splitlines())
    submitit = tmp_path / "runs" / ".submitit"
    for option in (
        f"--array=0-{len(SEEDS) - 1}%{len(SEEDS)}",  # one array task per job
        "--time=240",
        "--cpus-per-task=8",
        "--gpus-per-node=1",
        "--mem=32GB",
        "--partition=gpu",  # from $HERD_SLURM_PARTITION
        "--signal=USR2@120",
        f"--output={submitit}/%A_%a/%A_%a_0_log.out",
    ):
        assert f"#SBATCH {option}" in lines, script.read_text()
    assert not any(line.startswith("#SBATCH --account") for line in lines)  # unset: the user's default
