"""The diffusion path policy (reference §10): state + goal in, a 32-waypoint world-frame path out.

`DiffusionPathPolicy` samples with the EMA weights its checkpoint holds and the normaliser fitted on the
training demonstrations; waypoint 0 is the robot and the last the goal, exactly (inpainted during
sampling, written back after unnormalising). It touches no world object, so it runs on the stacked
tensordict of a ParallelEnv in the main process; the env makes the path feasible before executing it
(`env.feasibility`).

Noise: every env row of the batch has its own generator, seeded from (seed, row, episode of that row).
A row's episode count moves on when the tensordict marks a fresh episode (`is_init` from TorchRL's
InitTracker, or `step_count == 0` from StepCounter); without either key the rows' streams simply continue.
So an evaluation is reproducible, and calls within an episode draw fresh noise (the reference reseeds on
every call and draws the same noise each time). `reset(seed)` restarts every stream.

`ActionGoal` maps the Q actor's pixel to its world goal (reference §6.1) from `robot_pose` and the room
size, which it reads off the state: the receptacle's outer corner is the room's (+x, +y) corner
(herd.world.layout puts the receptacle there), so no world object and no extra key are needed.
`make_q_diffusion_policy` chains Q actor -> ActionGoal -> DiffusionPathPolicy: with `env.low_level=
diffusion` that is the paper's "only diffusion" ablation, with `herd` the env's box-in-path test picks
between its shortest path and this one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torch import nn

from herd.data.normalizer import DemoNormalizer
from herd.models import make_unet
from herd.policies.diffusion_sampler import DiffusionSampler, sample_waypoints
from herd.world.config import LOCAL_MAP_PIXELS, LOCAL_MAP_WIDTH_M, NUM_ACTIONS, PX_PER_M

STATE_FORMAT = 1  # version of the "diffusion" entry of a checkpoint's state.pt
RECEPTACLE_OUTER_CORNER = slice(20, 22)  # state: robot corners 0-7, 4 boxes 8-15, receptacle (+,+) corner 20-21
SAMPLER_KEYS = ("sampler", "inference_steps", "train_steps", "timestep_spacing", "eta", "horizon")
_M64 = (1 << 64) - 1


def episode_seed(seed: int, row: int, episode: int) -> int:
    """A 63-bit seed per (seed, env row, episode): splitmix64's mixer, so nearby inputs give unrelated streams."""
    x = (int(seed) * 0x9E3779B97F4A7C15 + int(row) * 0xD1B54A32D192ED03 + int(episode) * 0x8CB92BA72F3D8DD7) & _M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _M64
    return (x ^ (x >> 31)) >> 1


def diffusion_state(model: nn.Module, normalizer: DemoNormalizer, diffusion_cfg: Mapping[str, Any]) -> dict:
    """The checkpoint entry (state.pt["diffusion"]) a DiffusionPathPolicy is rebuilt from.

    `model` carries the weights to sample with (the trainer passes its EMA copy); `diffusion_cfg` is the
    run's `diffusion` section (network name and kwargs, sampler options). Tensors and plain values only.
    """
    cfg = dict(diffusion_cfg)
    return {
        "format": STATE_FORMAT,
        "network": {"name": str(cfg["name"]), "kwargs": _plain(cfg.get("kwargs") or {})},
        "sampler": {k: _plain(cfg[k]) for k in SAMPLER_KEYS if k in cfg},
        "weights": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        "normalizer": {"dims": {k: m.dim for k, m in normalizer.fields.items()}, "state": normalizer.state_dict()},
    }


def _plain(value: Any) -> Any:
    """Lists, dicts and scalars only (an OmegaConf node or a tuple would not load with weights_only)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple) or type(value).__name__ == "ListConfig":
        return [_plain(v) for v in value]
    return value


class DiffusionPathPolicy(TensorDictModuleBase):
    """Reads `state` [*B, 24], `goal` [*B, 2] (world frame) and `robot_pose` [*B, 3]; writes `waypoints`
    [*B, 32, 2] (world frame; waypoint 0 = the robot, the last = the goal) and `waypoints_valid` (all true).

    `*B` is () for one env or (n,) for a batch of envs, sampled in one call. `pose_decimals` rounds the
    start as the reference's policy reads the pose (None: the exact pose).
    """

    in_keys = ["state", "goal", "robot_pose"]
    out_keys = ["waypoints", "waypoints_valid"]

    def __init__(
        self,
        model: nn.Module,
        normalizer: DemoNormalizer,
        sampler: str = "ddim",
        inference_steps: int = 15,
        train_steps: int = 100,
        timestep_spacing: str = "leading",
        eta: float = 0.0,
        horizon: int = 32,
        seed: int = 0,
        pose_decimals: int | None = None,
    ) -> None:
        super().__init__()
        self.model, self.normalizer = model, normalizer
        self.sampler = DiffusionSampler(model, sampler, inference_steps, train_steps, timestep_spacing, eta, horizon)
        self.pose_decimals = pose_decimals
        self.seed = int(seed)
        self._generators: list[torch.Generator] = []
        self._episodes: list[int] = []
        self.network: dict[str, Any] | None = None  # name and kwargs, when rebuilt from a checkpoint

    @classmethod
    def from_state(cls, state: Mapping[str, Any], seed: int = 0, **overrides: Any) -> DiffusionPathPolicy:
        """Rebuild from a checkpoint's `diffusion` entry (diffusion_state); `overrides` change sampler options."""
        if state.get("format") != STATE_FORMAT:
            raise ValueError(f"diffusion state format {state.get('format')!r}, expected {STATE_FORMAT}")
        net = state["network"]
        model = make_unet(net["name"], **dict(net["kwargs"]))
        model.load_state_dict(state["weights"])
        norm = DemoNormalizer.from_state_dict(state["normalizer"]["state"], state["normalizer"]["dims"])
        missing = [k for k in ("state", "goal", "waypoints") if k not in norm.fields]
        if missing:
            raise ValueError(f"the saved normaliser lacks {missing}")
        policy = cls(model.eval(), norm.eval(), **{**dict(state.get("sampler") or {}), **overrides}, seed=seed)
        policy.network = {"name": str(net["name"]), "kwargs": dict(net["kwargs"])}
        return policy

    def reset(self, seed: int | None = None) -> DiffusionPathPolicy:
        """Restart every row's noise stream (from `seed` if given): the next call is episode 0 of each row."""
        if seed is not None:
            self.seed = int(seed)
        self._generators, self._episodes = [], []
        return self

    def use_sampler(self, options: Mapping[str, Any] | None) -> DiffusionPathPolicy:
        """Sample with a run's `diffusion` options (sampler, inference_steps, timestep_spacing, eta) instead of
        the checkpoint's; the network (name and kwargs) and the training schedule must be the checkpoint's."""
        if not options:
            return self
        opts, s = dict(options), self.sampler
        if self.network is not None and "name" in opts:
            want = (str(opts["name"]), _plain(opts.get("kwargs") or {}))
            have = (self.network["name"], _plain(self.network["kwargs"]))
            if want != have:
                raise ValueError(
                    f"diffusion={want[0]} (kwargs {want[1]}), but the diffusion checkpoint holds the "
                    f"{have[0]} network (kwargs {have[1]}); train one with python -m herd.train +experiment=diffusion "
                    f"diffusion={want[0]} and give it as policy.checkpoints.diffusion=FOLDER"
                )
        steps = int(opts.get("train_steps", s.train_steps))
        horizon = int(opts.get("horizon", s.horizon))
        if steps != s.train_steps or horizon != s.horizon:
            raise ValueError(
                f"diffusion.train_steps={steps} / horizon={horizon}: the checkpoint was trained with "
                f"{s.train_steps} / {s.horizon}"
            )
        self.sampler = DiffusionSampler(
            self.model,
            str(opts.get("sampler", s.sampler)),
            int(opts.get("inference_steps", s.inference_steps)),
            s.train_steps,
            str(opts.get("timestep_spacing", s.timestep_spacing)),
            float(opts.get("eta", s.eta)),
            s.horizon,
        )
        return self

    def noise_state(self) -> dict[str, Any]:
        """What a trainer checkpoints to resume the rows' noise streams: the seed and each row's episode."""
        return {"seed": self.seed, "episodes": list(self._episodes)}

    def load_noise_state(self, state: Mapping[str, Any]) -> None:
        """Resume from noise_state(): each row continues at its episode (reseeded at its next start)."""
        self.seed, episodes = int(state["seed"]), [int(e) for e in state["episodes"]]
        self._episodes = episodes
        self._generators = [
            torch.Generator().manual_seed(episode_seed(self.seed, r, max(e, 0))) for r, e in enumerate(episodes)
        ]

    def row_generators(self, n: int, starts: torch.Tensor | None) -> list[torch.Generator]:
        """One CPU generator per row (noise identical on any device), reseeded when its row starts an episode.

        Call it once per env step for every row (also rows that do not sample this step, as the
        hierarchical policy does), so each row's episode count follows its env.
        """
        while len(self._generators) < n:
            row = len(self._generators)
            self._generators.append(torch.Generator().manual_seed(episode_seed(self.seed, row, 0)))
            self._episodes.append(-1)  # not used yet: a start flag on its first call is still episode 0
        for row in range(n):
            if self._episodes[row] < 0:
                self._episodes[row] = 0
            elif starts is not None and bool(starts[row]):
                self._episodes[row] += 1
                self._generators[row].manual_seed(episode_seed(self.seed, row, self._episodes[row]))
        return self._generators[:n]

    @torch.no_grad()
    def paths(
        self, state: torch.Tensor, goal: torch.Tensor, pose: torch.Tensor, generators: list[torch.Generator]
    ) -> torch.Tensor:
        """World-frame paths [n, 32, 2] for raw state [n, 24], goal [n, 2] and robot pose [n, 3], one
        generator per row; on the model's device."""
        device = next(self.model.parameters()).device
        start = self._start(pose.reshape(-1, 3)).to(device)
        state, goal = state.to(device, torch.float32), goal.to(device, torch.float32)
        return sample_waypoints(self.sampler, self.normalizer, state, goal, start, generators)

    @torch.no_grad()
    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        for key in self.in_keys:
            if tensordict.get(key, None) is None:
                hint = " (the Q actor's pixel becomes one through ActionGoal: policy type q_diffusion)"
                raise KeyError(f"DiffusionPathPolicy needs {key!r} in the tensordict" + (hint if key == "goal" else ""))
        batch = tensordict.batch_size
        n = batch.numel()
        state = tensordict.get("state").reshape(n, -1)
        goal = tensordict.get("goal").reshape(n, 2)
        generators = self.row_generators(n, episode_starts(tensordict, n))
        path = self.paths(state, goal, tensordict.get("robot_pose").reshape(n, 3), generators)  # [n, T, 2]
        out_device = tensordict.device or tensordict.get("state").device
        tensordict.set("waypoints", path.to(out_device).reshape(*batch, self.sampler.horizon, 2))
        valid = torch.ones(*batch, self.sampler.horizon, dtype=torch.bool, device=out_device)
        tensordict.set("waypoints_valid", valid)
        return tensordict

    def _start(self, pose: torch.Tensor) -> torch.Tensor:
        xy = pose[:, :2]
        if self.pose_decimals is None:
            return xy.to(torch.float32)
        return torch.round(xy.to(torch.float64), decimals=int(self.pose_decimals)).to(torch.float32)


def episode_starts(tensordict: TensorDictBase, n: int) -> torch.Tensor | None:
    """[n] bool: rows at the first step of an episode, from `is_init` or `step_count`; None if neither is there."""
    is_init, step_count = tensordict.get("is_init", None), tensordict.get("step_count", None)
    if is_init is not None:
        return is_init.reshape(n).cpu()
    if step_count is not None:
        return (step_count.reshape(n) == 0).cpu()
    return None


def action_goals(action: torch.Tensor, pose: torch.Tensor, half_extent: torch.Tensor) -> torch.Tensor:
    """World goals [N, 2] of pixels [N] from poses [N, 3] in rooms of half size [N, 2] (herd.world.actions
    .action_to_goal, batched in float64): the pixel's point, clipped to the room along the ray from the robot."""
    if ((action < 0) | (action >= NUM_ACTIONS)).any():
        raise ValueError(f"action must be a pixel index in 0..{NUM_ACTIONS - 1}, got {action.tolist()}")
    action, pose, half_extent = action.long(), pose.to(torch.float64), half_extent.to(torch.float64)
    row, col = (action // LOCAL_MAP_PIXELS).to(torch.float64), (action % LOCAL_MAP_PIXELS).to(torch.float64)
    half = LOCAL_MAP_WIDTH_M / 2
    right, forward = -half + col / PX_PER_M, half - row / PX_PER_M  # no +0.5 pixel centring (reference)
    dist = torch.hypot(right, forward)
    heading = torch.remainder(pose[:, 2] + torch.atan2(-right, forward) + math.pi, 2 * math.pi) - math.pi
    origin = pose[:, :2]
    delta = torch.stack((dist * torch.cos(heading), dist * torch.sin(heading)), dim=-1)  # [N, 2]
    end = origin + delta
    outside = end.abs() > half_extent
    safe = torch.where(outside, delta, torch.ones_like(delta))  # no division by a zero step inside the room
    ratios = torch.where(outside, (torch.copysign(half_extent, end) - origin) / safe, torch.ones_like(delta))
    ratio = ratios.min(dim=-1, keepdim=True).values.clamp(max=1.0)
    return origin + ratio * delta


class ActionGoal(TensorDictModuleBase):
    """Reads `action` (pixel), `robot_pose` and `state`; writes `goal` [*B, 2] (float32), the world point the
    env's shortest path drives to. `pose_decimals` rounds x and y as the env does (env.action_pose_decimals,
    2 by the reference; None: exact). The env also rounds its heading, but the unwrapped one of its physics
    body, which the observation (wrapped to [-pi, pi)) does not carry; the exact heading is at most 0.005 rad
    from it, so a goal is within 0.005 rad x its reach (at most 3.6 cm at 7.07 m) of the env's own, a few cm
    more where it is clipped to a wall at a grazing angle. With low_level=diffusion the env drives to this
    goal; with herd its shortest path (when that pushes a box) goes to its own."""

    in_keys = ["action", "robot_pose", "state"]
    out_keys = ["goal"]

    def __init__(self, pose_decimals: int | None = 2) -> None:
        super().__init__()
        self.pose_decimals = pose_decimals

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        batch = tensordict.batch_size
        n = batch.numel()
        action = tensordict.get("action").reshape(n)
        pose, state = tensordict.get("robot_pose").reshape(n, 3), tensordict.get("state").reshape(n, -1)
        goal = pixel_goals(action, pose, state, self.pose_decimals)
        tensordict.set("goal", goal.reshape(*batch, 2).to(tensordict.get("robot_pose").device))
        return tensordict


def pixel_goals(
    action: torch.Tensor, pose: torch.Tensor, state: torch.Tensor, pose_decimals: int | None = 2
) -> torch.Tensor:
    """float32 world goals [n, 2] of pixels [n] from poses [n, 3] and states [n, 24] (the room size is read
    off the receptacle corner); x and y of the pose rounded to `pose_decimals` as the env plans (ActionGoal)."""
    pose = pose.to(torch.float64).clone()
    if pose_decimals is not None:  # the heading stays exact: see ActionGoal
        pose[:, :2] = torch.round(pose[:, :2], decimals=int(pose_decimals))
    half = state[:, RECEPTACLE_OUTER_CORNER]
    return action_goals(action.cpu(), pose.cpu(), half.cpu()).to(torch.float32)


def make_q_diffusion_policy(
    q_actor: TensorDictModuleBase, path_policy: DiffusionPathPolicy, pose_decimals: int | None = 2
) -> TensorDictSequential:
    """Q actor -> its pixel's goal -> the diffusion path to it: `action`, `goal`, `waypoints`, `waypoints_valid`.

    The path starts at the pose the goal was planned from (`pose_decimals`, as the reference's policy).
    """
    path_policy.pose_decimals = pose_decimals
    return TensorDictSequential(q_actor, ActionGoal(pose_decimals), path_policy)
