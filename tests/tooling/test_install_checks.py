"""`make`'s torch check: quiet before numpy is installed, and still a check.

The install runs the torch wheel first and the project (numpy with it) after, so a check that imports
torch in between printed "UserWarning: Failed to initialize NumPy". Here make runs a copy of the Makefile
whose .venv/bin/python forwards to this interpreter with numpy absent until the fake pip has installed
the project (`-e .`), as on a fresh clone; nothing is installed and nothing needs the network.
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
echo "fake pip: $*"
for arg in "$@"; do
  if [ "$arg" = "-e" ]; then touch "$(dirname "$0")/../project-installed"; fi
done
"""
# numpy is absent (None in sys.modules: `import numpy` fails, as when it is not installed) until then
PYTHON = """#!/bin/sh
if [ -e "$(dirname "$0")/../project-installed" ]; then exec {python} "$@"; fi
PYTHONPATH="$(dirname "$0")/../no_numpy" exec {python} "$@"
"""


def _project(tmp_path: Path, pin: str = "2.13.0") -> Path:
    text = (ROOT / "Makefile").read_text()
    (tmp_path / "Makefile").write_text(text.replace("2.13.0", pin))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    (tmp_path / ".venv" / "no_numpy").mkdir(parents=True)
    (tmp_path / ".venv" / "no_numpy" / "sitecustomize.py").write_text("import sys\nsys.modules['numpy'] = None\n")
    bin_dir = tmp_path / ".venv" / "bin"
    bin_dir.mkdir()
    for name, script in (("python", PYTHON.format(python=sys.executable)), ("fake-pip", FAKE_PIP)):
        (bin_dir / name).write_text(script)
        (bin_dir / name).chmod(0o755)
    return tmp_path


def _install(project: Path) -> subprocess.CompletedProcess:
    cmd = ["make", "-C", str(project), ".venv/.installed", f"PIP={project / '.venv/bin/fake-pip'}"]
    env = {key: value for key, value in os.environ.items() if key != "PYTHONPATH"}
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)


def test_the_stand_in_python_has_no_numpy_before_the_project_install(tmp_path):
    python = _project(tmp_path) / ".venv" / "bin" / "python"
    out = subprocess.run([str(python), "-c", "import numpy"], capture_output=True, text=True, timeout=60)
    assert out.returncode != 0 and "ModuleNotFoundError" in out.stderr


def test_the_torch_check_before_numpy_prints_no_numpy_warning(tmp_path):
    project = _project(tmp_path)
    out = _install(project)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "UserWarning" not in out.stdout + out.stderr and "Failed to initialize NumPy" not in out.stderr
    assert (project / ".venv/.installed").exists()


def test_a_torch_of_another_version_still_stops_the_install_before_the_project(tmp_path):
    project = _project(tmp_path, pin="2.12.0")  # the installed torch (2.13) is then the wrong one
    out = _install(project)
    assert out.returncode != 0 and "AssertionError" in out.stderr, out.stdout + out.stderr
    assert "fake pip: -e ." not in out.stdout and not (project / ".venv/.installed").exists()
