"""The repository ships code, slim checkpoints and small figures: tracked experiments/ stays in budget."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# bytes of tracked files under experiments/: the lite-60k tables are 19 runs of about 0.75 MB (a 0.48 MB
# network, its CSV logs and evaluations); networks of superseded and side runs leave the tree once their
# results are committed (their READMEs say how to restore them), so a clone stays lean as new runs arrive.
# 22 MB since the strategic low level (1.15 MB), the HeRD run trained with it (0.75 MB) and the harness
# trials' two GIFs (0.58 MB) arrived; the next side run's network is the first to leave
EXPERIMENTS_BUDGET = 22_000_000
GIF_BUDGET = 1_100_000  # one figure GIF (reduced size and frame rate)
CHECKPOINT_BUDGET = 2_000_000  # one shipped state.pt (herd.io.ship: no optimizer, target net or buffer)


def _tracked(under: str) -> list[Path]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    out = subprocess.run(["git", "ls-files", "-z", under], cwd=ROOT, capture_output=True, check=True)
    return [ROOT / name for name in out.stdout.decode().split("\0") if name and (ROOT / name).is_file()]


def test_tracked_experiments_stay_within_the_budget():
    files = _tracked("experiments")
    total = sum(p.stat().st_size for p in files)
    biggest = sorted(files, key=lambda p: p.stat().st_size)[-3:]
    assert total <= EXPERIMENTS_BUDGET, f"{total / 1e6:.1f} MB tracked; biggest: {[str(p) for p in biggest]}"


def test_every_tracked_gif_and_checkpoint_is_small():
    files = _tracked("experiments")
    big_gifs = [str(p) for p in files if p.suffix == ".gif" and p.stat().st_size > GIF_BUDGET]
    big_states = [str(p) for p in files if p.name == "state.pt" and p.stat().st_size > CHECKPOINT_BUDGET]
    assert not big_gifs, f"GIFs over {GIF_BUDGET / 1e6} MB (shrink with herd.evaluation.side_by_side): {big_gifs}"
    assert not big_states, f"checkpoints not slimmed (python -m herd.io.ship FOLDER): {big_states}"
