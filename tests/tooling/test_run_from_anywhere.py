"""herd works from any working folder: the clone's parent folder does not shadow the package, and the
shipped checkpoints (`experiments/...`, also as named inside shipped configs) resolve from the repository.

A clone is a folder named `herd` holding the package `herd/`; run from its parent, `import herd` met the
clone first, an empty namespace package (`cannot import name 'bind_env' from 'herd' (unknown location)`),
because setuptools' editable finder comes after the path search. The first test builds the editable
wheel that `pip install -e .` would install (setuptools' PEP 660 hook, in a copy of the project named
`herd`), unpacks it into a site folder of its own and imports herd from the copy's parent folder.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from herd.io.checkpoint import REPO, resolve_checkpoint, shipped_path

ROOT = Path(__file__).resolve().parents[2]
DIFFUSION = "experiments/diffusion_paths/checkpoint_best"
HERD = "experiments/tables_60k/runs/herd_seed0/checkpoints/best"


def _clone_copy(parent: Path) -> Path:
    """The project's build inputs in `parent/herd`, as a clone named herd holds them."""
    clone = parent / "herd"
    clone.mkdir(parents=True)
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, clone / name)
    shutil.copytree(ROOT / "herd", clone / "herd", ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return clone


def test_an_editable_install_imports_the_package_from_the_clones_parent_folder(tmp_path):
    clone = _clone_copy(tmp_path / "parent")
    wheels, site = tmp_path / "wheels", tmp_path / "site"
    build = "import sys; from setuptools import build_meta; print(build_meta.build_editable(sys.argv[1]))"
    out = subprocess.run(
        [sys.executable, "-c", build, str(wheels)], capture_output=True, text=True, cwd=clone, timeout=300
    )
    assert out.returncode == 0, out.stderr[-2000:]
    with zipfile.ZipFile(wheels / out.stdout.strip().splitlines()[-1]) as wheel:
        wheel.extractall(site)
    # -S: only this site folder, not the environment's own install of herd
    probe = f"import site; site.addsitedir({str(site)!r}); import herd; print(herd.__file__); print(herd.__all__[0])"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    ran = subprocess.run(
        [sys.executable, "-S", "-c", probe], capture_output=True, text=True, cwd=clone.parent, env=env, timeout=120
    )
    assert ran.returncode == 0, ran.stderr
    assert ran.stdout.splitlines() == [str(clone / "herd" / "__init__.py"), "BoxDeliveryEnv"]


def test_shipped_checkpoints_resolve_from_any_working_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resolve_checkpoint(DIFFUSION) == REPO / DIFFUSION
    assert resolve_checkpoint(HERD) == REPO / HERD
    assert shipped_path("runs/sam") == Path("runs/sam")  # only the repository's experiments/
    own = tmp_path / DIFFUSION
    own.mkdir(parents=True)
    (own / "state.pt").touch()
    assert resolve_checkpoint(DIFFUSION) == Path(DIFFUSION)  # a working folder's own experiments/ comes first


def test_the_shipped_herd_policy_loads_with_its_diffusion_low_level_from_elsewhere(tmp_path, monkeypatch):
    """Its config names the diffusion checkpoint relative to the repository (experiments/diffusion_paths/...)."""
    from herd.policies.registry import load_policy

    if not (REPO / HERD).is_dir():
        pytest.skip("the shipped HeRD checkpoint is not in this tree")
    monkeypatch.chdir(tmp_path)
    loaded = load_policy(HERD)
    assert loaded.config["policy"]["checkpoints"]["diffusion"] == DIFFUSION
    assert Path(loaded.sources["diffusion"]).resolve() == (REPO / DIFFUSION).resolve()
