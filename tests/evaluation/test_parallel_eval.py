"""Evaluation in worker processes: the serial run's rows and files, one clear error, nothing played lost."""

import csv
from pathlib import Path

import pytest
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from herd.evaluate import evaluate, main, prepare
from herd.evaluation.parallel import EpisodeError, plan_units, resolve_workers
from herd.policies.random_goal import RandomGoalPolicy
from herd.world.config import NUM_ACTIONS

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
HERD = EXPERIMENTS / "tables_60k" / "runs" / "herd_seed0" / "checkpoints" / "best"
SAM = EXPERIMENTS / "sam_small_empty" / "seed0" / "checkpoint_best"


def _rows(folder: Path) -> list[dict[str, str]]:
    return list(csv.DictReader((folder / "episodes.csv").open()))


def test_two_workers_give_the_serial_rows_and_files_of_a_shipped_herd_checkpoint(tmp_path, one_torch_thread):
    """HeRD (Q-network, router, diffusion noise per episode) and the random baseline (one stream across its
    episodes, so played whole by one worker), two rooms, three episodes each; short episodes."""
    args = dict(layouts=["small_empty", "small_columns"], episodes=3, videos=1, baselines=("random",), max_steps=6)
    serial, parallel = tmp_path / "serial", tmp_path / "parallel"
    evaluate(HERD, out_dir=serial, progress=False, workers=1, **args)
    evaluate(HERD, out_dir=parallel, progress=False, workers=2, **args)
    rows = _rows(serial)
    assert len(rows) == 12 and {r["policy"] for r in rows} == {"herd", "random"}
    assert len({r["layout_id"] for r in rows}) == 6  # each room's stream gives three different rooms
    assert _rows(parallel) == rows
    for name in ("episodes.csv", "summary.json", "table.md"):
        assert (parallel / name).read_bytes() == (serial / name).read_bytes(), name
    gifs = sorted(p.name for p in (serial / "videos").iterdir())
    assert gifs == sorted(p.name for p in (parallel / "videos").iterdir()) and len(gifs) == 4
    for name in gifs:
        assert (parallel / "videos" / name).read_bytes() == (serial / "videos" / name).read_bytes(), name


def test_units_follow_the_serial_order_and_a_policy_with_its_own_stream_stays_whole():
    units = plan_units({"a": torch.nn.Identity(), "random": RandomGoalPolicy(1)}, ["small_empty", "large_divider"], 2)
    assert [len(u) for u in units] == [1, 1, 1, 1, 4]
    items = [item for unit in units for item in unit]
    assert [item.order for item in items] == list(range(8))
    assert [(i.layout, i.episode, i.played_before) for i in items[:4]] == [
        ("small_empty", 0, 0),
        ("small_empty", 1, 1),
        ("large_divider", 0, 2),
        ("large_divider", 1, 3),
    ]


def test_worker_counts():
    assert resolve_workers("auto", 1) == resolve_workers(None, 1) == 1
    assert 1 <= resolve_workers("auto", 1000) <= 1000
    assert resolve_workers("3", 1) == resolve_workers(3, 1) == 3
    for bad in (0, -1, "two", "1.5", True):
        with pytest.raises(ValueError, match="workers must be a positive integer or 'auto'"):
            resolve_workers(bad, 4)


def test_a_bad_worker_count_is_a_usage_error_before_anything_runs(capsys):
    with pytest.raises(SystemExit) as stop:
        main([str(SAM), "--workers", "0"])
    assert stop.value.code == 2
    assert "--workers must be a positive integer or 'auto', got '0'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="workers must be"):
        prepare(SAM, workers="many")


class FailsInSecondEpisode(TensorDictModuleBase):
    """Random pixels from its own generator (so its episodes stay in one worker, in order); fails in episode 1."""

    in_keys = ["observation"]
    out_keys = ["action"]
    env_low_level = "spfa"

    def __init__(self) -> None:
        super().__init__()
        self.generator = torch.Generator().manual_seed(0)
        self.episodes = 0

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        if "is_init" in td.keys():  # noqa: SIM118 (a TensorDict)
            self.episodes += 1
        if self.episodes == 2:
            raise ValueError("no path in this room")
        td.set("action", torch.randint(0, NUM_ACTIONS, td.batch_size, generator=self.generator))
        return td


def test_a_failing_episode_is_named_once_and_the_episodes_played_are_kept(tmp_path, capsys):
    plan = prepare(SAM, episodes=2, videos=0, out_dir=tmp_path, workers=2)
    plan.policies["broken"] = FailsInSecondEpisode()
    plan.max_steps = 3
    with pytest.raises(EpisodeError, match=r"^episode 1 of broken in small_empty failed in an evaluation worker: "):
        plan.run(progress=False)
    assert "the 3 episodes played are in" in capsys.readouterr().err
    played = list(csv.DictReader((tmp_path / "episodes.partial.csv").open()))
    assert [(r["policy"], r["episode"]) for r in played] == [("dqn", "0"), ("dqn", "1"), ("broken", "0")]
    assert not (tmp_path / "summary.json").exists()
