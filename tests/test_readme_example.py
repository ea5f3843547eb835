"""The Python example users copy (README "Use from Python"), read from the README and run as written,
plus `herd`'s one import place: every exported name resolves, and `import herd` stays cheap (no torch)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHECKPOINT = ROOT / "experiments/sam_small_empty/seed0/checkpoint_best"


def readme_snippet() -> str:
    """The first ```python block under README's "## Use from Python": the test runs the README's own text."""
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Use from Python", 1)
    assert len(section) == 2, 'README.md has no "## Use from Python" section'
    block = section[1].split("```python\n", 1)
    assert len(block) == 2, 'README.md\'s "Use from Python" section has no ```python block'
    return block[1].split("\n```", 1)[0] + "\n"


SNIPPET = readme_snippet()


@pytest.mark.skipif(not CHECKPOINT.is_dir(), reason="the shipped SAM checkpoint is not in this checkout")
def test_snippet_runs_and_reads_boxes_and_distance(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)  # the snippet's path is relative to the repository root, as a user runs it
    ns: dict = {}
    exec(compile(SNIPPET, "README-snippet", "exec"), ns)
    env, policy = ns["env"], ns["policy"]
    assert 1 <= ns["rollout"].shape[0] <= 8
    assert isinstance(ns["boxes"], int) and ns["boxes"] >= 0
    assert ns["distance"] > 0.0  # a push drives the robot
    # the env is the checkpoint's, not make_env(layout)'s defaults (issue 19: another stop rule)
    stored = policy.config["env"]
    assert env.world.config.layout == stored["layout"]
    assert env.world.config.controller.stop_rule == stored["controller"]["stop_rule"]


def test_exports_resolve_and_import_stays_light() -> None:
    import herd

    assert sorted(herd.__all__) == sorted([*herd._EXPORTS, *herd._SUBMODULES])
    assert callable(herd.train)  # the Python entry point: herd.train("+experiment=sam", ...)
    for name in herd.__all__:
        assert getattr(herd, name) is not None, name
    with pytest.raises(AttributeError):
        herd.no_such_name  # noqa: B018
    code = "import sys, herd; assert 'torch' not in sys.modules, 'import herd pulled in torch'"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
