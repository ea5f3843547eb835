"""make_env from names, dicts and the Hydra `env` / `reward` groups; conf/ mirrors the config dataclasses."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from herd.envs import LAYOUTS, REWARD_PRESETS, BoxDeliveryEnv, make_env
from herd.world import WorldConfig
from herd.world.config import RewardConfig

CONF = Path(__file__).resolve().parents[2] / "conf"


def _compose(*overrides: str):
    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        return compose("config", overrides=list(overrides))


def test_one_env_group_file_per_layout():
    assert set(LAYOUTS) == {
        "small_empty",
        "small_columns",
        "large_columns",
        "large_divider",
        "large_empty",
        "large_mixed",
        "small_mixed",
        "apartment",  # the HeRD authors' later layout (furniture rectangles)
    }
    assert {p.stem for p in (CONF / "env").glob("*.yaml")} == {*LAYOUTS, "_world"}


def test_root_config_defaults_and_seed():
    cfg = _compose()
    assert cfg.env.layout == "small_empty" and cfg.reward.progress == "sum" and cfg.seed == 0
    defaults = yaml.safe_load((CONF / "config.yaml").read_text())["defaults"]
    assert defaults[:2] == [{"env": "small_empty"}, {"reward": "sam"}] and defaults[-1] == "_self_"
    assert not any("experiment" in d for d in defaults if isinstance(d, dict))  # +experiment=... style


@pytest.mark.parametrize("layout", LAYOUTS)
def test_every_layout_group_builds_the_same_env_as_its_name(layout):
    cfg = _compose(f"env={layout}", "seed=7")
    env = make_env(cfg)
    assert isinstance(env, BoxDeliveryEnv)
    assert env.world.config == WorldConfig.from_dict(layout=layout)
    assert env.world.config == make_env(layout).world.config
    assert env.low_level == "spfa" and not env.from_pixels
    assert env._pending_seed == 7  # cfg.seed seeds the first reset


def test_reward_groups_match_the_presets_and_the_paper():
    sam = make_env(_compose("reward=sam")).world.config.reward
    herd = make_env(_compose("reward=herd")).world.config.reward
    assert (sam.progress, sam.step_distance_penalty) == ("sum", False)
    assert (herd.progress, herd.step_distance_penalty, herd.step_distance_beta) == ("max", True, 8.0)
    for name in ("sam", "herd"):
        from_yaml = make_env(_compose(f"reward={name}")).world.config.reward
        assert from_yaml == make_env("small_empty", reward=name).world.config.reward
        assert from_yaml == RewardConfig(**REWARD_PRESETS[name])


def test_yaml_defaults_equal_the_dataclass_defaults():
    """conf/ lists every option; a default changed in herd/world/config.py must be changed here too."""
    world = asdict(WorldConfig())
    reward = world.pop("reward")
    env_yaml = yaml.safe_load((CONF / "env" / "_world.yaml").read_text())
    assert env_yaml.pop("low_level") == "spfa" and env_yaml.pop("from_pixels") is False
    assert env_yaml == world
    sam_yaml = yaml.safe_load((CONF / "reward" / "sam.yaml").read_text())
    assert sam_yaml == reward


def test_overrides_reach_the_world_and_the_env():
    cfg = _compose("env=large_columns", "reward=herd", "env.physics.dt=0.01", "env.low_level=herd")
    env = make_env(cfg)
    assert env.world.config.physics.dt == 0.01 and env.world.config.layout == "large_columns"
    assert env.low_level == "herd" and env.world.config.reward.progress == "max"
    # the env group alone, a plain dict and keywords give the same
    alone = make_env(cfg.env, reward="herd")
    as_dict = make_env(OmegaConf.to_container(cfg), seed=None)
    keywords = make_env("large_columns", reward="herd", low_level="herd", physics={"dt": 0.01})
    for other in (alone, as_dict, keywords):
        assert other.world.config == env.world.config and other.low_level == "herd"


def test_keywords_win_over_the_config():
    cfg = {"env": {"layout": "small_columns", "low_level": "herd"}, "reward": {"progress": "max"}, "seed": 1}
    env = make_env(cfg, seed=5, low_level="spfa", reward={"collision": -1.0})
    assert env._pending_seed == 5 and env.low_level == "spfa"
    assert env.world.config.reward.progress == "max" and env.world.config.reward.collision == -1.0
    assert make_env().world.config == WorldConfig()


def test_bad_config_values_name_the_problem():
    with pytest.raises(ValueError, match="progress"):
        make_env({"env": {"layout": "small_empty"}, "reward": {"progress": "mean"}})
    with pytest.raises(ValueError, match="unknown world.physics option"):
        make_env("small_empty", physics={"dtt": 0.01})
    with pytest.raises(ValueError, match="mapping"):
        make_env(3)
