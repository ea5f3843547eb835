"""make_env: a BoxDeliveryEnv from a layout name or the Hydra `env` / `reward` groups (conf/)."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from omegaconf import DictConfig, OmegaConf

from herd.envs.box_delivery import BoxDeliveryEnv
from herd.world import WorldConfig
from herd.world.layout import LAYOUT_NAMES, MIXED_LAYOUTS

LAYOUTS = (*LAYOUT_NAMES, *MIXED_LAYOUTS)  # every value of cfg.env.layout; one conf/env/<name>.yaml each
# conf/reward/{sam,herd}.yaml: SAM sums the progress of every box; HeRD rewards the box that moved most
# and charges 0.2 / 8 per metre driven (reference §7).
REWARD_PRESETS: dict[str, dict[str, Any]] = {
    "sam": {"progress": "sum", "step_distance_penalty": False},
    "herd": {"progress": "max", "step_distance_penalty": True, "step_distance_beta": 8.0},
}
ENV_OPTIONS = ("low_level", "from_pixels")  # cfg.env keys read by the env, not by the world


def make_env(
    cfg: str | Mapping | None = None,
    *,
    seed: int | None = None,
    reward: str | Mapping | None = None,
    low_level: str | None = None,
    from_pixels: bool | None = None,
    device: str = "cpu",
    **world_overrides: Any,
) -> BoxDeliveryEnv:
    """Build the env from a layout name, a full config (`env`, `reward`, `seed` keys) or an `env` group alone.

    Keyword arguments win over `cfg`: `reward` is a preset name or RewardConfig fields, and further
    keywords are WorldConfig fields (nested ones as mappings, e.g. physics={"dt": 0.01}).
    """
    world_cfg, options, cfg_seed = resolve_env_config(
        cfg, reward=reward, low_level=low_level, from_pixels=from_pixels, **world_overrides
    )
    return BoxDeliveryEnv(world_cfg, seed=seed if seed is not None else cfg_seed, device=device, **options)


def resolve_env_config(
    cfg: str | Mapping | None = None,
    *,
    reward: str | Mapping | None = None,
    low_level: str | None = None,
    from_pixels: bool | None = None,
    **world_overrides: Any,
) -> tuple[WorldConfig, dict[str, Any], int | None]:
    """(WorldConfig, env options {low_level, from_pixels}, cfg seed) for make_env's arguments."""
    env_cfg, reward_cfg, cfg_seed = _split(cfg)
    if reward is not None:
        reward_cfg = {**reward_cfg, **_reward_fields(reward)}
    env_cfg = _merge(env_cfg, _plain(world_overrides))
    options = {k: env_cfg.pop(k) for k in ENV_OPTIONS if k in env_cfg}
    if low_level is not None:
        options["low_level"] = low_level
    if from_pixels is not None:
        options["from_pixels"] = bool(from_pixels)
    env_cfg["reward"] = {**_plain(env_cfg.get("reward") or {}), **reward_cfg}
    return WorldConfig.from_dict(env_cfg), options, cfg_seed


def _split(cfg: str | Mapping | None) -> tuple[dict, dict, int | None]:
    """(env group, reward fields, seed) from whatever form the caller used."""
    if cfg is None:
        return {}, {}, None
    if isinstance(cfg, str):
        return {"layout": cfg}, {}, None
    if not isinstance(cfg, Mapping | DictConfig):
        raise ValueError(f"make_env takes a layout name or a mapping, got {type(cfg).__name__}")
    data = _plain(cfg)
    if "env" not in data:  # the env group on its own
        return data, {}, None
    env_cfg = data["env"]  # other top-level groups (trainer, logger, ...) belong to other builders
    if not isinstance(env_cfg, dict):
        raise ValueError(f"cfg.env must be a mapping of env options, got {env_cfg!r}")
    reward = data.get("reward")
    return dict(env_cfg), _reward_fields(reward) if reward is not None else {}, data.get("seed")


def _reward_fields(reward: str | Mapping) -> dict:
    if isinstance(reward, str):
        if reward not in REWARD_PRESETS:
            raise ValueError(f"unknown reward preset {reward!r}; known: {sorted(REWARD_PRESETS)}")
        return dict(REWARD_PRESETS[reward])
    if isinstance(reward, Mapping | DictConfig):
        return _plain(reward)
    raise ValueError(f"reward must be a preset name or a mapping of RewardConfig fields, got {reward!r}")


def _plain(obj: Any) -> Any:
    """Deep copy into plain dicts (WorldConfig.from_dict recognises nested dicts, not DictConfig)."""
    if isinstance(obj, DictConfig):
        return OmegaConf.to_container(obj, resolve=True)
    if isinstance(obj, Mapping):
        return {k: _plain(v) for k, v in obj.items()}
    return copy.deepcopy(obj)


def _merge(base: dict, extra: dict) -> dict:
    out = dict(base)
    for key, value in extra.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out
