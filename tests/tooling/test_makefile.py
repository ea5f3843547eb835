"""`make`'s install recipes: a failed pip install fails make; the noisy "is ignored" lines are filtered.

Each test runs make in a copy of the Makefile whose .venv/bin/python forwards to this interpreter, with
PIP overridden, so the real virtual environment is never installed into and nothing needs the network.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
ROOT = Path(__file__).resolve().parents[2]
FAKE_PIP = """#!/bin/sh
echo "WARNING: the option --foo is ignored"
echo "fake pip: $*"
for arg in "$@"; do
  if [ "$arg" = "$FAIL_ON" ]; then echo "ERROR: fake pip failed on $arg"; exit 1; fi
done
"""


def _project(tmp_path: Path) -> Path:
    """A copy of the Makefile and pyproject.toml with a .venv whose python is this one."""
    for name in ("Makefile", "pyproject.toml"):
        shutil.copy(ROOT / name, tmp_path / name)
    bin_dir = tmp_path / ".venv" / "bin"
    bin_dir.mkdir(parents=True)
    for name, text in (("python", f'#!/bin/sh\nexec {sys.executable} "$@"\n'), ("fake-pip", FAKE_PIP)):
        (bin_dir / name).write_text(text)
        (bin_dir / name).chmod(0o755)
    return tmp_path


def _make(project: Path, target: str, pip: str, fail_on: str = "") -> subprocess.CompletedProcess:
    env = {**os.environ, "FAIL_ON": fail_on}
    cmd = ["make", "-C", str(project), target, f"PIP={pip}"]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)


@pytest.mark.parametrize("pip", ["fake-pip", "true"])  # true: a quiet pip prints nothing, and that passes too
def test_successful_installs_pass_and_only_the_is_ignored_lines_are_dropped(pip, tmp_path):
    project = _project(tmp_path)
    out = _make(project, ".venv/.installed-dev", str(project / ".venv/bin" / pip) if pip == "fake-pip" else pip)
    assert out.returncode == 0, out.stdout + out.stderr
    assert (project / ".venv/.installed").exists() and (project / ".venv/.installed-dev").exists()
    if pip == "true":
        return
    assert "fake pip: -e .[dev,sweep,tensorboard,teleop,deploy]" in out.stdout
    assert "fake pip: torch==2.13.0" in out.stdout and "--foo is ignored" not in out.stdout + out.stderr


@pytest.mark.parametrize(
    ("target", "fail_on"),
    [(".venv/.installed", "."), (".venv/.installed-dev", ".[dev,sweep,tensorboard,teleop,deploy]")],
)
def test_a_failed_install_fails_make(target, fail_on, tmp_path):
    project = _project(tmp_path)
    if target.endswith("-dev"):
        (project / ".venv/.installed").touch()  # the base install is done; only the dev extras fail
    out = _make(project, target, str(project / ".venv/bin/fake-pip"), fail_on)
    assert out.returncode != 0, out.stdout + out.stderr
    assert f"ERROR: fake pip failed on {fail_on}" in out.stdout
    assert not (project / target).exists()


def test_pip_itself_failing_offline_fails_make(tmp_path):
    """The real pip, failing fast on a local path that does not exist (--dry-run: it could install nothing)."""
    project = _project(tmp_path)
    pip = f"{sys.executable} -m pip install --dry-run --no-index --disable-pip-version-check ./does-not-exist"
    out = _make(project, ".venv/.installed", pip)
    assert out.returncode != 0, out.stdout + out.stderr
    assert "does-not-exist" in out.stdout and not (project / ".venv/.installed").exists()
