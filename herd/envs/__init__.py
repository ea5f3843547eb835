"""TorchRL environments around the box-delivery world (herd.world)."""

from herd.envs.box_delivery import BoxDeliveryEnv
from herd.envs.factory import LAYOUTS, REWARD_PRESETS, make_env, resolve_env_config
from herd.envs.parallel import make_parallel_env
from herd.envs.specs import DISCOUNT_STEPS_KEY, LOW_LEVEL_MODES, MAX_WAYPOINTS, REWARD_TERMS, STEP_KEYS

__all__ = [
    "DISCOUNT_STEPS_KEY",
    "LAYOUTS",
    "LOW_LEVEL_MODES",
    "MAX_WAYPOINTS",
    "REWARD_PRESETS",
    "REWARD_TERMS",
    "STEP_KEYS",
    "BoxDeliveryEnv",
    "make_env",
    "make_parallel_env",
    "resolve_env_config",
]
