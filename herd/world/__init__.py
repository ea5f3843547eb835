"""The box-delivery simulator: numpy + pymunk, no torch."""

from herd.world.config import NUM_ACTIONS, WorldConfig

__all__ = ["NUM_ACTIONS", "BoxDeliveryWorld", "StepResult", "WorldConfig"]


def __getattr__(name: str):
    # Lazy, so that importing the config (e.g. in a Hydra launcher) does not load pymunk and numba.
    if name in ("BoxDeliveryWorld", "StepResult"):
        from herd.world import world

        return getattr(world, name)
    raise AttributeError(name)
