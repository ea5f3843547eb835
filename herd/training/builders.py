"""Builders that turn the Hydra config into TorchRL parts: env, Q-network, exploration, buffer, logger."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import torch
from tensordict.nn import TensorDictSequential
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.data.replay_buffers import RandomSampler
from torchrl.envs import Compose, RewardSum, StepCounter, TransformedEnv
from torchrl.modules import EGreedyModule, QValueActor

from herd.envs import make_env, make_parallel_env
from herd.models import make_qnet
from herd.policies.q_actor import make_egreedy_policy
from herd.training.double_dqn import DoubleDQN, make_double_dqn
from herd.training.wandb_run import wandb_init_kwargs

# What a transition needs for the Double DQN loss; the rest of the env output is logged, not stored.
BUFFER_KEYS = (
    "observation",
    "action",
    ("next", "observation"),
    ("next", "reward"),
    ("next", "done"),
    ("next", "terminated"),
    ("next", "steps_to_next_obs"),
)


def resolve_device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name not in ("cpu", "cuda"):
        raise ValueError(f"device must be auto, cpu or cuda, got {name!r}")
    if name == "cuda" and not torch.cuda.is_available():
        raise ValueError("device=cuda but no CUDA device is available")
    return torch.device(name)


def build_env(cfg: Any, seed: int | None) -> TransformedEnv:
    """The training env: one BoxDeliveryEnv or a ParallelEnv of `run.num_envs` workers, with TorchRL's
    StepCounter (`step_count`) and RewardSum (`episode_reward`) for the episode records."""
    workers = int(cfg.run.num_envs)
    if workers < 1:
        raise ValueError(f"run.num_envs must be >= 1, got {workers}")
    env = make_env(cfg, seed=seed) if workers == 1 else make_parallel_env(workers, cfg, seed=seed)
    return TransformedEnv(env, Compose(StepCounter(), RewardSum()))


def build_qnet(cfg: Any, device: torch.device) -> torch.nn.Module:
    net = make_qnet(cfg.qnet.name, **dict(cfg.qnet.get("kwargs") or {})).to(device)
    if cfg.run.channels_last:
        net.use_channels_last()
    return net


def build_dqn(cfg: Any, net: torch.nn.Module) -> DoubleDQN:
    """Double DQN of the reference; run.bf16 autocasts its forward passes and loss (on the batch's device)."""
    t = cfg.trainer
    return make_double_dqn(
        net,
        gamma=t.gamma,
        target_update_every=t.target_update_every,
        lr=t.lr,
        momentum=t.momentum,
        weight_decay=t.weight_decay,
        grad_clip=t.grad_clip,
        amp_dtype=torch.bfloat16 if cfg.run.bf16 else None,
    )


def build_exploration(cfg: Any, actor: QValueActor, device: torch.device) -> tuple[TensorDictSequential, EGreedyModule]:
    """(actor + epsilon-greedy, the epsilon module): epsilon anneals linearly after the warm-up."""
    t = cfg.trainer
    return make_egreedy_policy(actor, t.eps_init, t.eps_end, t.eps_steps, device)


def build_buffer(cfg: Any, generator: torch.Generator | None = None) -> TensorDictReplayBuffer:
    """Uniform ring buffer of uint8 maps (about 0.7 GB for the reference's 10,000 transitions).

    `generator`: the sampler's own random stream (None: torch's global one, as the synchronous loop uses).
    """
    t = cfg.trainer
    return TensorDictReplayBuffer(
        storage=LazyTensorStorage(int(t.buffer_size)),
        sampler=RandomSampler(),
        batch_size=int(t.batch_size),
        generator=generator,
    )


def build_logger(cfg: Any, run_dir: Path):
    """TorchRL logger for `logger.backend` (csv | wandb | tensorboard | none); None for none."""
    from torchrl.record.loggers import get_logger

    backend = cfg.logger.backend
    if backend in ("none", "", None):
        return None
    if backend not in ("csv", "wandb", "tensorboard"):
        raise ValueError(f"logger.backend must be csv, wandb, tensorboard or none, got {backend!r}")
    kwargs: dict[str, Any] = {}
    if backend == "wandb":  # TorchRL 0.14.1's get_logger passes only `wandb_kwargs` on to wandb.init
        kwargs["wandb_kwargs"] = wandb_init_kwargs(cfg, run_dir)
    if backend == "csv":
        # Built here, not by get_logger: TorchRL 0.14.1's get_logger fixes the CSV videos to mp4, which needs
        # torchcodec (not a dependency); without it logged videos are stored as uint8 tensors (.pt).
        from torchrl.record.loggers import CSVLogger

        video_format = "mp4" if importlib.util.find_spec("torchcodec") is not None else "pt"
        return CSVLogger(str(cfg.name), log_dir=str(run_dir / "logs"), video_format=video_format)
    return get_logger(backend, logger_name=str(run_dir / "logs"), experiment_name=str(cfg.name), **kwargs)


def close_logger(logger: Any) -> None:
    """Finish a run's logger so nothing is lost or left open: wandb run, TensorBoard writer, CSV files.

    Hand-written because TorchRL 0.14.1 has no close that covers every backend: `Logger.close()` finishes
    the wandb run and closes TensorBoard's SummaryWriter, but the CSV experiment has no close (nor flush)
    and keeps one open file per scalar until it is garbage collected.
    """
    if logger is None:
        return
    from torchrl.record.loggers import CSVLogger

    logger.close()
    if isinstance(logger, CSVLogger):
        for handle in logger.experiment.files.values():
            handle.close()  # every line was flushed when written; a later log_scalar fails loudly
