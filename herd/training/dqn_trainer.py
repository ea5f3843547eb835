"""Double DQN training of the spatial Q-network with TorchRL's Collector, replay buffer, loss and updater.

One run folder per experiment and overrides; starting the same command again resumes from its `last`
checkpoint. A checkpoint restores networks, target network, optimizer, target-copy counter, epsilon,
counters, RNG states and the replay buffer (read only when training goes on: a finished run that is
started again only evaluates). The pymunk scene is not checkpointed, so with one env
checkpoints are taken at the first episode end after each `run.checkpoint_every` steps, together with the
world's RNG state at the start of the next episode: a killed run resumed from there replays exactly and
ends with the same weights as an uninterrupted one. With `num_envs > 1` the workers' episodes in
progress are lost at a resume; the resumed run starts fresh episodes and differs from then on.

With env.low_level herd or diffusion the collector runs the Q actor, epsilon-greedy and the path low
level (herd.policies.hierarchical, the diffusion path policy of `policy.checkpoints.diffusion`); the
replay buffer and the loss only see the pixel, as for SAM. The path noise streams are checkpointed too.

With `run.eval_every > 0` the greedy policy is also evaluated at those same episode ends after each
`run.eval_every` steps, on held-out seeds (herd.training.periodic_eval), without changing training; each
improvement of its score is written to `checkpoints/best/`.

With `run.collector=overlap` the updates run in a learner process beside the collector, one update round
behind it (herd.training.overlap); the loop drains it before each checkpoint, evaluation and stop. The
default, `auto`, overlaps on two or more cores (herd.training.collector_choice).

The first Ctrl-C or SIGTERM stops training after the step in progress: the learner drained and shut
down, a checkpoint at that step, one line ("stopped at step N; the same command resumes") and exit status
130 (SIGINT) or 143 (SIGTERM) (herd.training.stop_signal). Stopped mid-episode, the resumed run starts a
fresh episode (as with several envs), so it is no longer bit-identical to an unbroken one; no step is lost.
"""

from __future__ import annotations

import copy
import json
import logging
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import OmegaConf
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.collectors import Collector

from herd.envs.specs import REWARD_TERMS
from herd.io.allocator import retain_freed_memory
from herd.io.checkpoint import (
    Checkpointer,
    load_checkpoint,
    numpy_state,
    numpy_tuple,
    rng_state,
    set_rng_state,
)
from herd.io.progress import ProgressBar
from herd.io.threads import set_threads
from herd.policies.q_actor import make_qvalue_actor
from herd.training.builders import (
    BUFFER_KEYS,
    build_buffer,
    build_dqn,
    build_env,
    build_exploration,
    build_qnet,
    resolve_device,
)
from herd.training.collector_choice import choose_collector, usable_cores
from herd.training.double_dqn import compile_qnet
from herd.training.overlap import LearnerProcess, copy_weights
from herd.training.periodic_eval import PeriodicEval, Score, check_options
from herd.training.registry import check_policy_config
from herd.training.replay_files import ReplayFiles, load_replay
from herd.training.run_logger import RunLogger
from herd.training.settings import ConfigError, check_config
from herd.training.stop_signal import StopRequest, TrainingStopped
from herd.world.actions import pixel_distances
from herd.world.config import NUM_ACTIONS

_log = logging.getLogger(__name__)


# env.low_level -> the policy type whose checkpoints the DQN trainer writes with it in the loop
POLICY_OF_LOW_LEVEL = {"spfa": "spatial_q", "herd": "herd", "diffusion": "q_diffusion"}


def check_low_level(cfg: Any) -> None:
    """env.low_level and policy.type must agree; a path low level needs its trained diffusion checkpoint."""
    low_level = str(cfg.env.get("low_level", "spfa"))
    if low_level not in POLICY_OF_LOW_LEVEL:
        raise ConfigError(f"env.low_level must be one of {sorted(POLICY_OF_LOW_LEVEL)}, got {low_level!r}")
    expected, policy_type = POLICY_OF_LOW_LEVEL[low_level], str(cfg.policy.type)
    if policy_type != expected:
        raise ConfigError(
            f"env.low_level={low_level} trains policy.type={expected}, but policy.type={policy_type}; "
            f"set policy.type={expected} (or the matching env.low_level)"
        )
    if low_level == "spfa":
        return
    from herd.io.checkpoint import CheckpointError, resolve_checkpoint

    given = cfg.policy.checkpoints.get("diffusion")
    try:
        folder = resolve_checkpoint(given)
        trained = json.loads((folder / "config.json").read_text()).get("diffusion") or {}
    except (CheckpointError, OSError, ValueError) as err:
        raise ConfigError(
            f"policy.checkpoints.diffusion={given}: {err} (train the low level first: python -m herd.collect, then "
            "python -m herd.train +experiment=diffusion; docs/experiments.md, 'HeRD end to end')"
        ) from None
    wanted = cfg.get("diffusion")
    if wanted is not None and trained and (wanted.name, dict(wanted.kwargs)) != (trained["name"], trained["kwargs"]):
        raise ConfigError(
            f"diffusion={wanted.name}, but policy.checkpoints.diffusion={given} holds the {trained['name']} network; "
            f"train one with python -m herd.train +experiment=diffusion diffusion={wanted.name} and give its folder"
        )


def build_low_level(cfg: Any, seed: int) -> nn.Module | None:
    """The path low level that follows the Q actor (and its exploration) for env.low_level herd | diffusion.

    herd: HierarchicalLowLevel (bound to the env it acts in later); diffusion: the pixel's goal, then the
    diffusion path to it, every step (the only-diffusion ablation). None for spfa.
    """
    low_level = str(cfg.env.get("low_level", "spfa"))
    if low_level == "spfa":
        return None
    from herd.policies.diffusion_path import ActionGoal
    from herd.policies.hierarchical import HierarchicalLowLevel
    from herd.policies.registry import load_component

    options = OmegaConf.to_container(cfg.diffusion, resolve=True) if cfg.get("diffusion") is not None else None
    path_policy = load_component("diffusion", cfg.policy.checkpoints.diffusion).use_sampler(options).reset(seed)
    decimals = cfg.env.get("action_pose_decimals", 2)
    if low_level == "herd":
        return HierarchicalLowLevel(path_policy, None, decimals)
    path_policy.pose_decimals = decimals
    return TensorDictSequential(ActionGoal(decimals), path_policy)


class UniformWarmup(TensorDictModuleBase):
    """While `active`, replaces `action` by uniform random pixels (the global torch RNG, as TorchRL's
    random frames): the reference's warm-up, for a collection policy that must still run its low level."""

    in_keys = ["action"]
    out_keys = ["action"]

    def __init__(self) -> None:
        super().__init__()
        self.active = True

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self.active:
            action = tensordict.get("action")
            tensordict.set("action", torch.randint(0, NUM_ACTIONS, action.shape, device=action.device))
        return tensordict


class EpisodeRecords:
    """One record per finished episode, from TorchRL's RewardSum (`episode_reward`) and StepCounter
    (`step_count`), the env's `boxes_total`, and per-episode sums the diagnostics of issue 20 need.

    Summed here, per env, because TorchRL 0.14's RewardSum only sums keys of the reward spec: the chord
    distance, the odometry, each reward term (`reward_<term>`), `stall_steps` (chord distance under
    `stall_distance`: a turn in place or a blocked push) and `near_goal_steps` (the chosen pixel within
    `arrival_radius` of the robot, before clipping to the room: the controller arrives by turning).
    """

    def __init__(self, num_envs: int, stall_distance: float = 0.05, arrival_radius: float = 0.6) -> None:
        self.keys = ("distance", "odometry", *(f"reward_{k}" for k in REWARD_TERMS), "stall_steps", "near_goal_steps")
        self.sums = torch.zeros(num_envs, len(self.keys), dtype=torch.float64)
        self.stall_distance = float(stall_distance)
        self.near_pixels = torch.from_numpy(pixel_distances() < float(arrival_radius))

    def add(self, batch: TensorDictBase) -> list[dict[str, float]]:
        """Records of the episodes that end in a collected batch ([envs, time] or [time] for one env)."""
        envs = len(self.sums)
        nxt = batch["next"].reshape(envs, -1)
        actions = batch["action"].reshape(envs, -1)
        chord = nxt["robot_distance"].reshape(envs, -1).double()
        per_step = torch.stack(
            [
                chord,
                nxt["odometry"].reshape(envs, -1).double(),
                *(nxt["reward_terms", k].reshape(envs, -1).double() for k in REWARD_TERMS),
                (chord < self.stall_distance).double(),
                self.near_pixels[actions.long()].double(),
            ],
            dim=-1,
        )  # [envs, time, keys]
        done = nxt["done"].reshape(envs, -1)
        finished = []
        for env in range(envs):
            for t in range(per_step.shape[1]):
                self.sums[env] += per_step[env, t]
                if bool(done[env, t]):
                    step = nxt[env, t]
                    record = {
                        "reward": float(step["episode_reward"]),
                        "steps": int(step["step_count"]),
                        "boxes": int(step["boxes_total"]),
                    }
                    record.update(zip(self.keys, self.sums[env].tolist(), strict=True))
                    finished.append(record)
                    self.sums[env] = 0.0
        return finished


class DQNTrainer(RunLogger):
    """`DQNTrainer(cfg, run_dir).run()`: train, checkpoint, resume, and return the final counters."""

    PROVIDES = ("qnet",)  # the policy components its checkpoints hold (herd.policies.registry)

    @staticmethod
    def check(cfg: Any) -> None:
        """This trainer's own start-up checks (the schema is checked before): one ConfigError."""
        check_options(cfg)
        check_low_level(cfg)

    def _resumed_config(self) -> dict | None:
        """The config of the checkpoint this run resumes from (None for a new run)."""
        folder = self.checkpoints.latest()
        return None if folder is None else json.loads((folder / "config.json").read_text())

    def __init__(self, cfg: Any, run_dir: str | Path) -> None:
        self.cfg = cfg
        self.run_dir = Path(run_dir)
        self.checkpoints = Checkpointer(self.run_dir / "checkpoints")
        self.config = OmegaConf.to_container(cfg, resolve=True)
        check_config(cfg)  # one error for every unknown, missing, mistyped or out-of-range key
        check_policy_config(cfg, self.PROVIDES)
        self.check(cfg)
        self.device = resolve_device(cfg.device)
        # run.collector=auto becomes sync or overlap here, and the config (so each checkpoint) records which
        self.collector = choose_collector(str(cfg.run.collector), int(cfg.trainer.total_steps), self._resumed_config())
        if self.collector != cfg.run.collector:
            _log.info("run.collector=%s: %s (%d usable cores)", cfg.run.collector, self.collector, usable_cores())
            cfg.run.collector = self.collector
            self.config = OmegaConf.to_container(cfg, resolve=True)
        # overlap: one process per core, so run.threads=0 is one thread each too (herd.io.threads)
        threads = set_threads(cfg.run.threads, "run.threads", per_process=self.collector == "overlap")
        retain = bool(cfg.run.get("retain_freed_memory", True))
        retain_freed_memory(retain)
        torch.manual_seed(int(cfg.seed))
        np.random.seed(int(cfg.seed) % 2**32)
        self.net = build_qnet(cfg, self.device)
        if cfg.trainer.get("init_qnet"):  # before the loss copies it into the target network; a resume overrides it
            from herd.policies.registry import load_component

            self.net.load_state_dict(load_component("qnet", cfg.trainer.init_qnet).state_dict())
        self.dqn = build_dqn(cfg, self.net)
        # run.collector=overlap: the collector acts with its own copy of the Q-network (the learner process
        # changes self.net, in shared memory, meanwhile), refreshed from self.net after each round of updates
        self.overlapped = self.collector == "overlap"
        self.act_net = copy.deepcopy(self.net) if self.overlapped else self.net
        actor = make_qvalue_actor(self.act_net) if self.overlapped else self.dqn.actor
        self.policy, self.egreedy = build_exploration(cfg, actor, self.device)
        # With a path low level the collector runs actor -> epsilon-greedy -> path policy, and uniform
        # warm-up pixels come from UniformWarmup before the path policy: the collector's own random frames
        # would draw random waypoints too. trainer.warmup=policy warms up with the epsilon-greedy actor.
        self.low_level = build_low_level(cfg, int(cfg.seed))
        uniform = self.low_level is not None and cfg.trainer.warmup == "uniform"
        self.uniform_warmup = UniformWarmup() if uniform else None
        chain = [m for m in (self.uniform_warmup, self.low_level) if m is not None]
        self.collect_policy = TensorDictSequential(self.policy, *chain) if chain else self.policy
        # the overlapped learner's batches come from their own stream (drawn here, checkpointed), apart from the
        # collector's draws on torch's global one
        self.buffer_rng = torch.Generator().manual_seed(int(cfg.seed) + 1) if self.overlapped else None
        self.buffer = build_buffer(cfg, self.buffer_rng)
        # run.collector=overlap: the Double DQN updates run in this learner process (started on first use)
        compiled = bool(cfg.run.get("compile", False))
        learner_threads = int(cfg.run.get("learner_threads", 0)) or threads
        self.learner = (
            LearnerProcess(self.dqn, self.buffer, learner_threads, compiled, retain) if self.overlapped else None
        )
        if compiled and not self.overlapped:
            compile_qnet(self.dqn)
        if compiled and self.low_level is not None and int(cfg.run.num_envs) == 1:  # batch-1 paths: one graph
            self._path_policy().sampler.compile()
        self.step_callbacks: list[Callable[[int], None]] = []  # called with the frame count each loop iteration
        self.env_callbacks: list[Callable[[Any], None]] = []  # called with the training env once it is built
        self.validator = None
        if int(cfg.run.eval_every) > 0:
            greedy = make_qvalue_actor(self.net)
            eval_low = build_low_level(cfg, int(cfg.run.eval_seed))  # its own noise: training is not touched
            eval_policy = greedy if eval_low is None else TensorDictSequential(greedy, eval_low)
            self.validator = PeriodicEval(cfg, self.net, self.device, eval_policy)
        self.best: Score | None = None
        self.frames = 0  # env steps collected, warm-up included
        self.updates = 0
        self.episodes = 0
        self.resumed_from: Path | None = None
        self._env = None
        self._episode_rng: dict | None = None  # world RNG at the start of the episode to replay on resume
        self._rng_to_restore: dict | None = None
        self._noise_to_restore: dict | None = None  # the path policy's noise streams, from the checkpoint
        self._route_seen = (0, 0)  # the low level's (samples, calls) at the last log
        self._buffer_dump: Path | None = None  # the checkpoint's replay buffer, not loaded yet
        self._restore()

    # --- checkpoints --------------------------------------------------------------------------
    def state(self) -> dict[str, Any]:
        return {
            "qnet": self.net.state_dict(),
            "loss": self.dqn.loss.state_dict(),
            "optimizer": self.dqn.optimizer.state_dict(),
            "updater": self.dqn.updater.state_dict(),
            "egreedy": self.egreedy.state_dict(),
            "counters": {"frames": self.frames, "updates": self.updates, "episodes": self.episodes},
            "rng": rng_state(),
            "episode_rng": self._episode_rng,
            **({"path_noise": self._path_policy().noise_state()} if self.low_level is not None else {}),
            **({"buffer_rng": self.buffer_rng.get_state()} if self.buffer_rng is not None else {}),
        }

    def _router(self):
        """The HierarchicalLowLevel in the collection policy (None without the herd low level)."""
        if self.low_level is None:
            return None
        from herd.policies.hierarchical import low_levels

        found = low_levels(self.low_level)
        return found[0] if found else None

    def _path_policy(self):
        """The diffusion path policy inside the low level (its noise streams are checkpointed)."""
        from herd.policies.diffusion_path import DiffusionPathPolicy

        return next(m for m in self.low_level.modules() if isinstance(m, DiffusionPathPolicy))

    def save(self) -> Path:
        self._load_buffer()  # never write (and prune down to) an empty buffer over the checkpoint's
        return self.checkpoints.save(self.frames, self.state(), self.config, ReplayFiles(self.buffer))

    def _load_buffer(self) -> None:
        if self._buffer_dump is not None:
            load_replay(self.buffer, self._buffer_dump)
            self._buffer_dump = None

    def _restore(self) -> None:
        best = self.checkpoints.best_score(expected_config=self.config)
        self.best = Score.from_dict(best) if best is not None else None  # a resumed run keeps its best
        folder = self.checkpoints.latest()
        if folder is None:
            return
        state, _ = load_checkpoint(folder, expected_config=self.config)
        self.net.load_state_dict(state["qnet"])
        self.dqn.loss.load_state_dict(state["loss"])
        self.dqn.optimizer.load_state_dict(state["optimizer"])
        self.dqn.updater.load_state_dict(state["updater"])
        self.egreedy.load_state_dict(state["egreedy"])
        counters = state["counters"]
        self.frames, self.updates, self.episodes = counters["frames"], counters["updates"], counters["episodes"]
        if (folder / "buffer").exists():  # loaded by run() only if training goes on
            self._buffer_dump = folder / "buffer"
        else:  # an older checkpoint, fallen back to because the newest was not intact
            _log.warning("%s has no replay buffer (only the newest checkpoint keeps one): it starts empty", folder)
        self._rng_to_restore = state["rng"]  # applied once the collector exists (building it draws numbers)
        self._episode_rng = state.get("episode_rng")
        self._noise_to_restore = state.get("path_noise")  # applied once the collector exists (it probes the policy)
        if self.buffer_rng is not None and "buffer_rng" in state:
            self.buffer_rng.set_state(state["buffer_rng"])
        self.resumed_from = folder

    # --- training -----------------------------------------------------------------------------
    def learn(self, updates: int) -> list[float]:
        """`updates` Double DQN steps on uniform replay samples; returns their losses.

        With run.bf16, DoubleDQN.update autocasts the forward passes and the loss only: backward,
        clipping and the SGD step stay in float32.
        """
        losses = []
        for _ in range(updates):
            sample = self.buffer.sample().to(self.device)
            losses.append(float(self.dqn.update(sample)))
            self.updates += 1
        return losses

    def run(self) -> dict[str, Any]:
        t, r = self.cfg.trainer, self.cfg.run
        target = int(t.total_steps) + int(t.learning_starts)
        if self.frames >= target:  # a finished run: nothing to train, so its buffer stays on disk
            return self.summary(finished=True)
        self._load_buffer()
        warmup_left = max(0, int(t.learning_starts) - self.frames)
        single = int(r.num_envs) == 1
        if self.resumed_from is None:
            env = build_env(self.cfg, seed=int(self.cfg.seed))
        elif single and self._episode_rng is not None:
            env = build_env(self.cfg, seed=None)
            env.replay_episode(numpy_tuple(self._episode_rng))  # the episode the checkpoint was taken before
        else:  # workers' episodes in progress are lost: fresh ones, seeded by where the run stopped
            env = build_env(self.cfg, seed=int(self.cfg.seed) + 7919 * self.frames)
        if self.uniform_warmup is not None:
            self.uniform_warmup.active = self.frames < int(t.learning_starts)
        if self.low_level is not None:
            from herd.policies.hierarchical import bind_env

            bind_env(self.collect_policy, env)  # HeRD's router asks this env's worlds
        for callback in self.env_callbacks:
            callback(env)
        if self.overlapped:
            copy_weights(self.net, self.act_net)  # a resumed run acts with the checkpoint's weights
        collector = Collector(
            env,
            self.collect_policy,
            frames_per_batch=int(t.frames_per_batch) * int(r.num_envs),
            total_frames=target - self.frames,
            init_random_frames=(warmup_left or None) if self.low_level is None and t.warmup == "uniform" else None,
            policy_device=self.device,
            storing_device="cpu",
            env_device="cpu",
            auto_register_policy_transforms=False,
        )
        if self._rng_to_restore is not None:
            set_rng_state(self._rng_to_restore)
            self._rng_to_restore = None
        if self.low_level is not None:  # the collector's probe call must not count as an episode's first step
            path_policy, noise = self._path_policy(), self._noise_to_restore
            path_policy.reset() if noise is None else path_policy.load_noise_state(noise)
            self._noise_to_restore = None
        logger = self.logger
        ctl, reward = self.cfg.env.controller, self.cfg.reward
        records = EpisodeRecords(int(r.num_envs), float(reward.non_movement_dist), float(ctl.waypoint_moving_threshold))
        bar = ProgressBar(
            total=target, initial=self.frames, disable=not r.progress_bar, unit="step", dynamic_ncols=True
        )
        started = last_log_time = time.perf_counter()
        last_log_frames, last_log_updates = self.frames, self.updates
        next_checkpoint = (self.frames // int(r.checkpoint_every) + 1) * int(r.checkpoint_every)
        next_log = (self.frames // int(r.log_every) + 1) * int(r.log_every)
        every = int(r.eval_every)
        next_eval = (self.frames // every + 1) * every if every else None
        postfix: dict[str, str] = {}
        recent: list[dict[str, float]] = []
        losses: list[float] = []
        stopped_early = boundary = False
        # Ctrl-C / SIGTERM: finish this step, checkpoint, then stop (herd.training.stop_signal)
        with StopRequest() as request:
            try:
                for batch in collector:
                    flat = batch.reshape(-1)
                    n = flat.numel()
                    self.frames += n
                    if self.uniform_warmup is not None:  # the next batch's actions: still the warm-up's?
                        self.uniform_warmup.active = self.frames < int(t.learning_starts)
                    if self.learner is not None:  # the previous round is done before the buffer grows
                        losses += self._drain()
                    self.buffer.extend(flat.select(*BUFFER_KEYS).to("cpu"))
                    done_eps = records.add(batch)
                    self.episodes += len(done_eps)
                    recent = (recent + done_eps)[-20:]
                    if self.frames > int(t.learning_starts):
                        self.egreedy.step(n)
                        if self.learner is not None:  # learns while the collector acts the next step
                            self.learner.submit(n * int(t.updates_per_step))
                            self.updates += n * int(t.updates_per_step)
                        else:
                            losses += self.learn(n * int(t.updates_per_step))
                            collector.update_policy_weights_()
                    bar.update(n)
                    if self.frames >= next_log:
                        now = time.perf_counter()
                        metrics = self._metrics(recent, losses, now - last_log_time, last_log_frames, last_log_updates)
                        if logger is not None:
                            for key, value in metrics.items():
                                logger.log_scalar(key, value, step=self.frames)
                        postfix.update(
                            eps=f"{metrics['train/epsilon']:.2f}",
                            boxes=f"{metrics.get('train/episode_boxes', float('nan')):.1f}",
                            sps=f"{metrics['time/env_steps_per_s']:.1f}",
                        )
                        bar.set_postfix(postfix)
                        losses, last_log_time, last_log_frames, last_log_updates = [], now, self.frames, self.updates
                        next_log += int(r.log_every)
                    # one env: only at an episode end, where the collector has just reset the world
                    boundary = not single or bool(flat["next", "done"][-1])
                    if boundary and single:
                        self._episode_rng = numpy_state(env.episode_rng_state())
                    evaluate = next_eval is not None and self.frames >= next_eval and boundary
                    checkpoint = self.frames >= next_checkpoint and boundary
                    limit = float(r.max_wall_minutes)
                    stop = (
                        limit > 0 and boundary and time.perf_counter() - started > 60 * limit and self.frames < target
                    )
                    stop = stop or request.requested
                    if self.learner is not None and (evaluate or checkpoint or stop):
                        losses += (
                            self._drain()
                        )  # evaluate and save the learned weights; act with them, as a resume does
                    if evaluate:
                        postfix["val"] = f"{self.validate(logger):.2f}"
                        bar.set_postfix(postfix)
                        next_eval = (self.frames // every + 1) * every
                    if checkpoint:
                        self.save()
                        next_checkpoint = (self.frames // int(r.checkpoint_every) + 1) * int(r.checkpoint_every)
                    for callback in self.step_callbacks:
                        callback(self.frames)
                    if stop:
                        stopped_early = True
                        break
                if self.learner is not None:
                    self._drain()
            finally:
                if self.learner is not None:
                    self.learner.close()
                collector.shutdown()
                bar.close()
            if single and not boundary:  # mid-episode: a resumed run cannot replay it, so it starts a fresh one
                self._episode_rng = None
            self.save()
        if request.requested:
            print(f"stopped at step {self.frames}; the same command resumes", file=sys.stderr, flush=True)
            raise TrainingStopped(request.signum, self.frames)
        return self.summary(finished=not stopped_early)

    def _drain(self) -> list[float]:
        """Wait for the learner's round in flight, then act with its weights; returns its losses."""
        losses = self.learner.wait()
        copy_weights(self.net, self.act_net)
        return losses

    def validate(self, logger: Any | None = None) -> float:
        """One periodic evaluation: log it, write `best` if the score improved; returns its mean boxes."""
        means, score = self.validator(self.frames)
        if score.beats(self.best):
            self.best = score
            self.checkpoints.save_best(self.state(), self.config, score.to_dict())
        if logger is not None:
            for key, value in means.items():
                logger.log_scalar(f"val/{key}", value, step=self.frames)
            logger.log_scalar("val/best_boxes", self.best.boxes, step=self.frames)
        return means["boxes"]

    def _metrics(
        self, recent: list[dict[str, float]], losses: list[float], seconds: float, frames0: int, updates0: int
    ) -> dict[str, float]:
        metrics = {
            "train/epsilon": float(self.egreedy.eps) if self.frames > self.cfg.trainer.learning_starts else 1.0,
            "train/buffer_size": float(len(self.buffer)),
            "time/env_steps_per_s": (self.frames - frames0) / max(seconds, 1e-9),
            "time/updates_per_s": (self.updates - updates0) / max(seconds, 1e-9),
        }
        if losses:
            metrics["train/loss"] = float(np.mean(losses))
        router = self._router()
        if router is not None and router.calls > self._route_seen[1]:  # HeRD: the share of steps drawn by diffusion
            samples, calls = router.samples - self._route_seen[0], router.calls - self._route_seen[1]
            metrics["train/diffusion_fraction"] = samples / calls
            self._route_seen = (router.samples, router.calls)
        if recent:
            for key in recent[-1]:
                metrics[f"train/episode_{key}"] = float(np.mean([e[key] for e in recent]))
        return metrics

    def summary(self, finished: bool) -> dict[str, Any]:
        return {
            "frames": self.frames,
            "updates": self.updates,
            "episodes": self.episodes,
            "finished": finished,
            "resumed_from": str(self.resumed_from) if self.resumed_from else None,
            "run_dir": str(self.run_dir),
        }
