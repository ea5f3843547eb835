"""The Python example users copy (README "Use from Python"), run here exactly as written, plus `herd`'s
one import place: every exported name resolves, and `import herd` alone stays cheap (no torch)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHECKPOINT = ROOT / "experiments/sam_small_empty/seed0/checkpoint_best"

# Keep byte-identical to the README's snippet: the test runs this text, not a paraphrase of it.
SNIPPET = textwrap.dedent(
    """\
    from herd import bind_env, load_policy, make_env_for

    policy = load_policy("experiments/sam_small_empty/seed0/checkpoint_best")  # a greedy SAM Q actor
    env = make_env_for(policy)  # its training env: the stored env, reward and seed (stop rule included)
    bind_env(policy.module, env)  # a no-op for SAM; HeRD's router and the greedy heuristic plan on the world
    rollout = env.rollout(8, policy.module)  # 8 high-level steps, each one push (a waypoint path)
    boxes = int(rollout["next", "boxes_total"][-1])  # delivered so far in the episode
    distance = float(rollout["next", "robot_distance"].sum())  # metres driven
    print(f"{boxes} boxes, {distance:.1f} m in {rollout.shape[0]} steps")
    """
)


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

    assert sorted(herd.__all__) == sorted(herd._EXPORTS)
    for name in herd.__all__:
        assert getattr(herd, name) is not None, name
    with pytest.raises(AttributeError):
        herd.no_such_name  # noqa: B018
    code = "import sys, herd; assert 'torch' not in sys.modules, 'import herd pulled in torch'"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
