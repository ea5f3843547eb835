"""BoxDeliveryEnv: the world as a TorchRL EnvBase, so collectors, buffers, losses and transforms just work."""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import EnvBase

from herd.envs.specs import (
    FEASIBILITY_KEYS,
    LOW_LEVEL_MODES,
    MAX_WAYPOINTS,
    REWARD_TERMS,
    STEP_COUNT_KEYS,
    STEP_FLOAT_KEYS,
    action_spec,
    done_spec,
    observation_spec,
    reward_spec,
)
from herd.world import BoxDeliveryWorld, StepResult, WorldConfig
from herd.world.actions import check_action
from herd.world.feasibility import FeasiblePath, feasible_path

_FALSE = torch.zeros(1, dtype=torch.bool)


class BoxDeliveryEnv(EnvBase):
    """One box-delivery room (batch_size ()); batch it with SerialEnv / ParallelEnv.

    Reads `action` (pixel 0..9215) and, unless `low_level='spfa'`, `waypoints` (32, 2) with
    `waypoints_valid` (32,): the valid points, in order, are the path, start first (no valid point:
    none supplied). With `feasibility` on (WorldConfig, default), such a path is made feasible here, in
    the world's process, before the world follows it: waypoint 0 becomes the robot's exact position, then
    herd.world.feasibility projects, prunes and repairs it on the world's c-spaces (counts in
    specs.FEASIBILITY_KEYS). Writes `observation`, `state`, `robot_pose`, and the step outputs of
    specs.STEP_KEYS (zero at reset). For the distance-based discount point TD0 at specs.DISCOUNT_STEPS_KEY.

    `shortest_path_pushes(action)` answers HeRD's routing question before the step (reference §9): does
    the shortest path of this pixel pass through a box? With `low_level='herd'` the step takes that path
    when it does and the given one otherwise; the answer is kept, so the step does not plan it twice.
    `batch_row` is this env's row in a batched env (make_parallel_env sets it per worker), so a query
    dispatched to every worker (`pushes_in_batch`) is answered by each for its own row.
    """

    def __init__(
        self,
        config: WorldConfig | dict | None = None,
        *,
        seed: int | None = None,
        low_level: str = "spfa",
        from_pixels: bool = False,
        device: torch.device | str = "cpu",
        batch_row: int = 0,
    ) -> None:
        if low_level not in LOW_LEVEL_MODES:
            raise ValueError(f"low_level must be one of {LOW_LEVEL_MODES}, got {low_level!r}")
        super().__init__(device=device, batch_size=torch.Size([]))
        self.world = BoxDeliveryWorld(config)
        self.low_level = low_level
        self.batch_row = int(batch_row)
        self._route: tuple[int, bool] | None = None  # (action, pushes) asked since the last step or reset
        self.from_pixels = bool(from_pixels)
        pixels_shape = None
        if self.from_pixels:  # the frame size depends on the room; measure it on a scratch world
            scratch = BoxDeliveryWorld(self.world.config)
            scratch.reset(0)
            pixels_shape = tuple(scratch.render().shape)
        self.observation_spec = observation_spec(pixels_shape)
        self.full_action_spec = action_spec(with_waypoints=low_level != "spfa")
        self.reward_spec = reward_spec()
        self.full_done_spec = done_spec()
        self._pending_seed: int | None = None
        self._last_path: np.ndarray | None = None
        self._feasibility: FeasiblePath | None = None  # what the pipeline did this step (None: it did not run)
        if seed is not None:
            self.set_seed(seed)

    # --- TorchRL hooks --------------------------------------------------------------------------
    def _set_seed(self, seed: int | None) -> None:
        """The next reset calls world.reset(seed); later resets continue that stream."""
        if seed is not None and not 0 <= int(seed) < 2**32:
            raise ValueError(f"seed must be an integer in 0..2**32-1 (numpy RandomState), got {seed}")
        self._pending_seed = None if seed is None else int(seed)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        seed, self._pending_seed = self._pending_seed, None
        obs = self.world.reset(seed)
        self._last_path = None
        self._route = None
        out = self._obs_dict(obs)
        for key in STEP_FLOAT_KEYS:
            out[key] = torch.zeros(1, dtype=torch.float32)
        for key in (*STEP_COUNT_KEYS, *FEASIBILITY_KEYS):
            out[key] = torch.zeros(1, dtype=torch.int64)
        out["collision"] = _FALSE.clone()
        out["reward_terms"] = {k: torch.zeros(1, dtype=torch.float32) for k in REWARD_TERMS}
        out["done"], out["terminated"], out["truncated"] = _FALSE.clone(), _FALSE.clone(), _FALSE.clone()
        return TensorDict(out, batch_size=(), device=self.device)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        res = self._execute(_action(tensordict.get("action", None)), tensordict)
        self._last_path, self._route = res.path, None
        done = res.terminated or res.truncated
        terms = res.reward_terms
        floats = torch.tensor(
            [
                res.reward,
                res.ministeps,
                res.robot_distance,
                res.odometry,
                *(terms[k] for k in REWARD_TERMS),
            ],
            dtype=torch.float32,
        ).unsqueeze(-1)  # (9, 1): one storage, one row per key
        flags = torch.tensor([[done], [res.terminated], [res.truncated], [res.collision]])
        fz = self._feasibility
        changed = (0, 0, 0, 0) if fz is None else (fz.projected, fz.pruned + fz.dropped, fz.repaired, fz.blocked)
        counts = torch.tensor(
            [[res.boxes_delivered], [res.boxes_total], [res.teleports], *([n] for n in changed)], dtype=torch.int64
        )
        out = self._obs_dict(res.obs)
        out.update(
            reward=floats[0],
            steps_to_next_obs=floats[1],
            robot_distance=floats[2],
            odometry=floats[3],
            reward_terms=dict(zip(REWARD_TERMS, floats[4:], strict=True)),
            done=flags[0],
            terminated=flags[1],
            truncated=flags[2],
            collision=flags[3],
            boxes_delivered=counts[0],
            boxes_total=counts[1],
            teleports=counts[2],
            **dict(zip(FEASIBILITY_KEYS, counts[3:], strict=True)),
        )
        return TensorDict(out, batch_size=(), device=self.device)

    # --- HeRD routing ---------------------------------------------------------------------------
    def shortest_path_pushes(self, action: int) -> bool:
        """Reference §9: whether the shortest path of `action`, as the step would execute it (with the
        last-segment fix), comes within half a box size of a box. Asked before the step."""
        if self.world.layout is None:
            raise RuntimeError("call reset() before shortest_path_pushes()")
        action = check_action(int(action))
        if self._route is None or self._route[0] != action:
            self._route = (action, self.world.path_pushes_box(self.world.action_path(action)))
        return self._route[1]

    def pushes_in_batch(self, actions: list[int]) -> tuple[int, bool]:
        """(batch_row, shortest_path_pushes(actions[batch_row])): one query sent to every worker alike."""
        if not 0 <= self.batch_row < len(actions):
            raise IndexError(f"batch_row {self.batch_row} is outside the {len(actions)} actions given")
        return self.batch_row, self.shortest_path_pushes(actions[self.batch_row])

    # --- exact training resume ------------------------------------------------------------------
    def episode_rng_state(self) -> tuple:
        """The world's RandomState at the start of the current episode."""
        return self.world.episode_rng_state

    def replay_episode(self, rng_state: tuple) -> None:
        """Make the next reset redraw the episode that started from `rng_state` (exact resume)."""
        self._pending_seed = None
        self.world.rng.set_state(rng_state)

    # --- rendering ------------------------------------------------------------------------------
    def render(self) -> np.ndarray:
        """uint8 (H, W, 3) top-down RGB frame of the room, with the path executed by the last step."""
        if self.world.layout is None:
            raise RuntimeError("call reset() before render()")
        return self.world.render(self._last_path)

    # --- internals ------------------------------------------------------------------------------
    def _obs_dict(self, obs: dict[str, np.ndarray]) -> dict:
        # The world returns fresh arrays every call, so sharing their memory is safe.
        out = {k: torch.from_numpy(obs[k]) for k in ("observation", "state", "robot_pose")}
        if self.from_pixels:
            out["pixels"] = torch.from_numpy(self.world.render(self._last_path))
        return out

    def _execute(self, action: int, tensordict: TensorDictBase) -> StepResult:
        """Run the pixel with the configured low level: world shortest path, given path, or HeRD's choice.

        A given path is made feasible first (in this process, on this world's c-spaces) unless the world
        config's `feasibility` is off; self._feasibility keeps what the pipeline changed.
        """
        world, mode = self.world, self.low_level
        self._feasibility = None
        if mode == "spfa":
            return world.step(action=action)
        waypoints = _waypoints(tensordict)
        if mode == "herd" and self.shortest_path_pushes(action):
            return world.step(action=action)
        if waypoints is None:
            raise ValueError(
                f"low_level={mode!r} needs a path this step: set 'waypoints' ({MAX_WAYPOINTS}, 2) and "
                "'waypoints_valid' with at least 2 valid points (a policy that writes no path, such as a "
                "Q-network alone, drives with low_level='spfa': herd.evaluate --set env.low_level=spfa)"
            )
        if world.config.feasibility:
            waypoints[0] = world.robot_pose[:2]  # the policy's start is a float32 (maybe rounded) copy
            self._feasibility = feasible_path(world, waypoints)
            waypoints = self._feasibility.path
        return world.step(path=waypoints)


def _action(action: torch.Tensor | None) -> int:
    if action is None:
        raise ValueError("the input tensordict has no 'action' (a pixel index in 0..9215)")
    if action.numel() != 1:
        raise ValueError(f"action must be one pixel index per env, got shape {tuple(action.shape)}")
    if action.dtype.is_floating_point or action.dtype == torch.bool:
        raise ValueError(f"action must be an integer pixel index, got dtype {action.dtype}")
    return check_action(action.item())


def _waypoints(tensordict: TensorDictBase) -> np.ndarray | None:
    """The valid waypoints as float64 (N, 2), None when no point is valid, or one ValueError."""
    wp, valid = tensordict.get("waypoints", None), tensordict.get("waypoints_valid", None)
    if wp is None and valid is None:
        return None
    if wp is None or valid is None:
        raise ValueError("'waypoints' and 'waypoints_valid' must be given together")
    if tuple(wp.shape) != (MAX_WAYPOINTS, 2):
        raise ValueError(f"waypoints must have shape ({MAX_WAYPOINTS}, 2), got {tuple(wp.shape)}")
    if tuple(valid.shape) != (MAX_WAYPOINTS,) or valid.dtype != torch.bool:
        raise ValueError(
            f"waypoints_valid must be bool of shape ({MAX_WAYPOINTS},), got {valid.dtype} of shape {tuple(valid.shape)}"
        )
    points = wp.detach().cpu().numpy().astype(np.float64)
    if not np.isfinite(points).all():
        raise ValueError("waypoints contain NaN or infinite values")
    mask = valid.cpu().numpy()
    count = int(mask.sum())
    if count == 0:
        return None
    if count < 2:
        raise ValueError("waypoints_valid marks 1 point; a path needs at least 2 (start, goal), or 0 for none supplied")
    return points[mask]
