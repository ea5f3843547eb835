"""The Hydra CLIs' front doors without the optional extras and with misspelt options: `--help` works
without the `sweep` extra (hydra_plugins), a misspelt experiment, room or launcher gets one line with a
did-you-mean over the public options only, a sweep without the extra gets the install command, and
herd.collect has a --help page of its own.

"Without the extra" is a subprocess whose sitecustomize puts None in sys.modules for the blocked names:
`import hydra_plugins` then fails and `find_spec("hydra_plugins")` answers None, as when it is not installed.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from herd.io.override_typos import closest_options, installed, unknown_options

ENV = {**os.environ, "RL_LOGGING_LEVEL": "WARNING", "WANDB_MODE": "disabled", "OMP_NUM_THREADS": "1"}
BLOCKER = """import os, sys
sys.modules.update(dict.fromkeys(n for n in os.environ["HERD_TEST_ABSENT"].split(",") if n))
"""


def _run(cwd: Path, *args: str, absent: str = "") -> subprocess.CompletedProcess:
    """`python -m <args>` in cwd; the modules named in `absent` (comma-separated) are not importable."""
    env = dict(ENV)
    if absent:
        site = cwd / "absent_site"
        site.mkdir(exist_ok=True)
        (site / "sitecustomize.py").write_text(BLOCKER)
        env |= {
            "HERD_TEST_ABSENT": absent,
            "PYTHONPATH": os.pathsep.join(filter(None, [str(site), env.get("PYTHONPATH")])),
        }
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=300)


def test_the_blocker_makes_hydra_plugins_absent(tmp_path):
    out = _run(tmp_path, "herd.io.override_typos", absent="hydra_plugins")  # a module without a main: no output
    assert out.returncode == 0, out.stderr
    code = "import importlib.util as u; print(u.find_spec('hydra_plugins')); import hydra_plugins"
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=ENV | {"HERD_TEST_ABSENT": "hydra_plugins", "PYTHONPATH": str(tmp_path / "absent_site")},
        timeout=120,
    )
    assert out.stdout.strip() == "None" and "ModuleNotFoundError" in out.stderr


@pytest.mark.parametrize(
    ("module", "flag"), [("herd.train", "--help"), ("herd.train", "-h"), ("herd.collect", "--help")]
)
def test_help_works_without_the_sweep_extra(module, flag, tmp_path):
    out = _run(tmp_path, module, flag, absent="hydra_plugins")
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr
    assert out.stdout.startswith(f"usage: python -m {module}")
    if module == "herd.train":
        assert (
            "joblib (hydra.launcher.n_jobs=N in parallel) (needs the sweep extra: pip install -e '.[sweep]')"
            in out.stdout
        )


def test_installed_is_false_for_a_module_whose_parent_package_is_missing():
    assert installed("herd.io.threads") and not installed("no_such_package_here.module")


def test_herd_collect_help_lists_keys_demonstrators_rooms_and_examples_not_the_private_parts(tmp_path):
    out = _run(tmp_path, "herd.collect", "--help")
    assert out.returncode == 0, out.stderr
    page = out.stdout
    for word in (
        "demonstrator=NAME",
        "scripted",
        "teleop",
        "small_columns",
        "episodes=1000",
        "out=<required>",
        "drives_per_reset=50",
        "checkpoint=null",
        "examples:",
        "--cfg job",
    ):
        assert word in page, word
    assert "_world" not in page and "_herd_base" not in page and "experiment" not in page
    assert "== Config ==" not in page and len(page.splitlines()) < 50  # not Hydra's page with the whole config


@pytest.mark.parametrize(
    ("module", "typed", "expected"),
    [
        (
            "herd.train",
            "+experiment=sma",
            "+experiment=sma: experiment has no option sma; did you mean sam? (experiment: cumulative_progress, "
            "diffusion, herd, herd_stall_penalty, no_diffusion, no_step_penalty, only_diffusion, sam)",
        ),
        (
            "herd.train",
            "env=small_emtpy",
            "env=small_emtpy: env has no option small_emtpy; did you mean small_empty? (env: apartment, "
            "large_columns, large_divider, large_empty, large_mixed, small_columns, small_empty, small_mixed)",
        ),
        (
            "herd.collect",
            "env=small_emtpy",
            "env=small_emtpy: env has no option small_emtpy; did you mean small_empty? (env: apartment, "
            "large_columns, large_divider, large_empty, large_mixed, small_columns, small_empty, small_mixed)",
        ),
    ],
)
def test_a_misspelt_option_gets_one_line_with_the_public_options(module, typed, expected, tmp_path):
    args = [typed, f"out={tmp_path / 'demos'}"] if module == "herd.collect" else [typed]
    out = _run(tmp_path, module, *args)
    assert out.returncode == 1 and out.stdout == "", out.stdout
    assert out.stderr.strip() == f"python -m {module}: error: {expected}"
    assert not (tmp_path / "runs").exists() and not (tmp_path / "demos").exists()


@pytest.mark.parametrize("launcher", ["joblib", "local", "slurm"])
def test_a_sweep_without_the_sweep_extra_names_the_install_command(launcher, tmp_path):
    args = ("herd.train", "-m", f"hydra/launcher={launcher}", "+experiment=sam", "seed=0,1")
    out = _run(tmp_path, *args, absent="hydra_plugins")
    assert out.returncode == 1 and "Traceback" not in out.stderr
    line = out.stderr.strip()
    assert line.startswith(f"python -m herd.train: error: hydra/launcher={launcher}: the {launcher} launcher")
    assert line.endswith("needs the sweep extra: pip install -e '.[sweep]'") and "\n" not in line
    assert not (tmp_path / "runs").exists()


def test_sweeps_are_checked_at_every_value_and_valid_options_pass():
    assert unknown_options(["+experiment=sam", "env=small_empty,small_columns", "qnet=paper", "seed=0,1"]) is None
    assert unknown_options(["~env", "logger=csv", "run.threads=1", "trainer.total_steps=5"]) is None
    assert unknown_options(["env=_world"]) is None  # private, but asked for by name: Hydra's to judge
    message = unknown_options(["env=small_empty,small_colums", "+experiment=herb"])
    assert "env has no option small_colums; did you mean small_columns?" in message
    assert "experiment has no option herb; did you mean herd?" in message and "_herd_base" not in message
    assert unknown_options(["hydra/launcher=jobib"]).startswith("hydra/launcher=jobib: hydra/launcher has no option")
    if installed("hydra_plugins.hydra_joblib_launcher"):
        assert unknown_options(["hydra/launcher=joblib", "hydra/launcher=local"]) is None


def test_closest_options_keep_only_the_clear_favourite():
    rooms = ["large_empty", "small_columns", "small_empty", "small_mixed"]
    assert closest_options("small_emtpy", rooms) == ["small_empty"]
    assert closest_options("zzz", rooms) == []
