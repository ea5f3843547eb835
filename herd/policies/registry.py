"""One registry that rebuilds any policy from checkpoint folders.

A checkpoint's `config.json` records `policy.type` (what the run's checkpoints act as) and `trainer.name`
(what wrote them). A policy type names the trained components it is built from (`spatial_q`: a Q-network;
`herd`: a Q-network and a diffusion model); each component is read from the checkpoint that holds it,
so a policy can be composed from more than one checkpoint:

    policy = load_policy("runs/herd/...", components={"diffusion": "runs/diffusion/..."})
    env.rollout(1000, policy.module)

Register new types with `register_policy` and new components with `register_component`.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tensordict.nn import TensorDictModuleBase
from torch import nn

from herd.envs import BoxDeliveryEnv, make_env
from herd.io.checkpoint import CheckpointError, load_checkpoint, resolve_checkpoint
from herd.models import make_qnet
from herd.policies.binding import required_low_level
from herd.policies.q_actor import make_qvalue_actor
from herd.policies.random_goal import RandomGoalPolicy

# Checkpoints written before the registry existed hold a Q-network only, trained by the DQN trainer.
LEGACY_POLICY_TYPE, LEGACY_TRAINER = "spatial_q", "dqn"


@dataclass(frozen=True)
class Component:
    """A trained part a checkpoint can hold: its key in state.pt and how to rebuild it from the config."""

    name: str
    state_key: str
    load: Callable[[Any, dict, Path], nn.Module]  # (state[state_key], the checkpoint's config, folder)


@dataclass(frozen=True)
class PolicyType:
    """How to build one kind of policy from its components (all loaded, eval mode) and a seed."""

    name: str
    components: tuple[str, ...]
    build: Callable[[Mapping[str, nn.Module], dict, int], TensorDictModuleBase]  # (parts, config, seed)
    description: str
    acts_in_env: bool = True  # False: a part of a policy (a path policy needs a goal), not evaluated alone


@dataclass
class LoadedPolicy:
    """A rebuilt policy, the config of the checkpoint it came from, and where each component came from."""

    type: str
    module: TensorDictModuleBase
    config: dict
    sources: dict[str, Path] = field(default_factory=dict)


COMPONENTS: dict[str, Component] = {}
POLICY_TYPES: dict[str, PolicyType] = {}


def register_component(component: Component) -> None:
    COMPONENTS[component.name] = component


def register_policy(policy_type: PolicyType) -> None:
    unknown = [c for c in policy_type.components if c not in COMPONENTS]
    if unknown:
        raise ValueError(f"policy type {policy_type.name!r} needs unregistered component(s) {unknown}")
    POLICY_TYPES[policy_type.name] = policy_type


def policy_type_of(config: Mapping) -> str:
    """The policy type a checkpoint's config records (legacy checkpoints: spatial_q)."""
    return str((config.get("policy") or {}).get("type", LEGACY_POLICY_TYPE))


def trainer_name_of(config: Mapping) -> str:
    """The trainer a checkpoint's config records (legacy checkpoints: dqn)."""
    return str((config.get("trainer") or {}).get("name", LEGACY_TRAINER))


def check_policy_type(name: str) -> PolicyType:
    if name not in POLICY_TYPES:
        raise ValueError(f"unknown policy type {name!r}; registered: {', '.join(sorted(POLICY_TYPES))}")
    return POLICY_TYPES[name]


def given_components(checkpoints: Mapping[str, Any] | None) -> dict[str, str]:
    """{component: folder} of a `policy.checkpoints` mapping: a null or empty entry is a component not given
    (conf/config.yaml declares every component's key, so that `policy.checkpoints.qnet=RUN` needs no `+`)."""
    return {str(k): str(v) for k, v in (checkpoints or {}).items() if v not in (None, "")}


def make_policy(name: str, parts: Mapping[str, nn.Module] | None = None, config: dict | None = None, seed: int = 0):
    """Build a registered policy from components already in memory (e.g. the trainer's own network)."""
    policy_type = check_policy_type(name)
    parts = dict(parts or {})
    missing = [c for c in policy_type.components if c not in parts]
    if missing:
        raise ValueError(f"policy type {name!r} needs component(s) {missing}; given: {sorted(parts)}")
    return policy_type.build(parts, config or {}, seed)


def load_policy(
    checkpoint: str | Path,
    components: Mapping[str, str | Path] | None = None,
    policy_type: str | None = None,
    seed: int = 0,
    edit_config: Callable[[dict], dict] | None = None,
) -> LoadedPolicy:
    """Rebuild the policy a checkpoint's config names, its components from the checkpoints that hold them.

    A component comes from, in order: `components` (e.g. `--component diffusion=FOLDER`), the config's
    `policy.checkpoints` (entries the type does not use are ignored), or the checkpoint itself. One
    CheckpointError or ValueError names what is missing or does not fit, before anything runs.
    `edit_config` rewrites the stored config before anything is built from it (herd.evaluate's `--set`),
    so a policy option such as `diffusion.sampler` reaches the policy, not only the env.
    """
    folder = resolve_checkpoint(checkpoint)
    state, config = load_checkpoint(folder)
    if edit_config is not None:
        config = edit_config(config)
    name = policy_type or policy_type_of(config)
    try:
        spec = check_policy_type(name)
    except ValueError as err:
        raise CheckpointError(f"checkpoint {folder}: {err}") from None
    unused = sorted(set(components or {}) - set(spec.components))
    if unused:
        raise ValueError(f"policy type {name!r} has no component(s) {unused}; it is built from {spec.components}")
    # the run's own sources of parts this type does not use (a herd run's diffusion, evaluated as rrt) are ignored
    stored = given_components((config.get("policy") or {}).get("checkpoints"))
    given = {**{k: v for k, v in stored.items() if k in spec.components}, **dict(components or {})}
    parts: dict[str, nn.Module] = {}
    sources: dict[str, Path] = {}
    for part in spec.components:
        source, source_state, source_config = folder, state, config
        if part in given:
            source = resolve_checkpoint(given[part])
            source_state, source_config = load_checkpoint(source)
        parts[part] = _load_component(COMPONENTS[part], source, source_state, source_config, name)
        sources[part] = source
    return LoadedPolicy(name, spec.build(parts, config, seed).eval(), config, sources)


def make_env_for(
    policy: LoadedPolicy, layout: str | None = None, seed: int | None = None, device: str = "cpu"
) -> BoxDeliveryEnv:
    """The env `policy` was trained in, from its checkpoint's stored `env`, `reward` and `seed`.

    Why not `make_env(layout)`: the defaults differ from a run's config (e.g. the SAM runs' stop rule), so
    only the stored config reproduces the training env. As herd.evaluation does, the low level is the one the
    policy's modules need (greedy: diffusion), else the stored one; `layout` and `seed` override the stored ones.
    """
    low_level = required_low_level(policy.module)
    options = {**({"layout": layout} if layout else {}), **({"low_level": low_level} if low_level else {})}
    return make_env(policy.config, seed=seed, device=device, **options)


def load_component(name: str, checkpoint: str | Path) -> nn.Module:
    """One trained component (e.g. `diffusion`) from the checkpoint folder that holds it, in eval mode."""
    if name not in COMPONENTS:
        raise ValueError(f"unknown component {name!r}; registered: {', '.join(sorted(COMPONENTS))}")
    folder = resolve_checkpoint(checkpoint)
    state, config = load_checkpoint(folder)
    return _load_component(COMPONENTS[name], folder, state, config, name)


def _load_component(component: Component, folder: Path, state: dict, config: dict, policy: str) -> nn.Module:
    if component.state_key not in state:
        raise CheckpointError(
            f"policy type {policy!r} needs a {component.name} and checkpoint {folder} holds none; "
            f"give one with --component {component.name}=FOLDER"
        )
    try:
        module = component.load(state[component.state_key], config, folder)
    except (KeyError, TypeError, ValueError, RuntimeError) as err:
        detail = textwrap.shorten(" ".join(str(err).split()), 160) or type(err).__name__
        raise CheckpointError(
            f"checkpoint {folder}: its {component.name} weights do not fit its config ({detail})"
        ) from None
    return module.eval()


def _load_qnet(weights: Any, config: dict, folder: Path) -> nn.Module:
    qnet = config["qnet"]
    net = make_qnet(qnet["name"], **(qnet.get("kwargs") or {}))
    net.load_state_dict(weights)
    return net


register_component(Component("qnet", "qnet", _load_qnet))
register_policy(
    PolicyType(
        "spatial_q",
        ("qnet",),
        lambda parts, config, seed: _spatial_q(parts["qnet"]),
        "greedy spatial Q actor over the 96x96 action map, shortest-path low level (SAM, no_diffusion)",
    )
)
register_policy(
    PolicyType(
        "greedy",
        (),
        lambda parts, config, seed: _greedy(),
        "the greedy heuristic baseline (reference §12, later code): the scripted pusher lines up behind the box "
        "nearest the receptacle and pushes it there; plans on the env's world, with low_level=diffusion",
    )
)
register_policy(
    PolicyType(
        "random",
        (),
        lambda parts, config, seed: RandomGoalPolicy(seed),
        "a uniformly random pixel each step (the random-goal baseline)",
    )
)


def _spatial_q(net: nn.Module) -> TensorDictModuleBase:
    """The Q actor alone writes no path, so it drives by shortest path (spfa) even from a HeRD run's config.

    Set on this instance only: HeRD, q_diffusion and RRT* build their own actor and give the paths themselves.
    """
    actor = make_qvalue_actor(net)
    actor.env_low_level = "spfa"
    return actor


def _greedy() -> TensorDictModuleBase:
    from herd.policies.scripted_pusher import ScriptedPusherPolicy  # bound to its env by run_episodes

    return ScriptedPusherPolicy()


# --- the diffusion low level (herd.policies.diffusion_path; imported when used: diffusers is slow to load) ---
def _load_diffusion(state: Any, config: dict, folder: Path) -> nn.Module:
    """A DiffusionPathPolicy with the EMA weights, normaliser and sampler options its checkpoint saved."""
    from herd.policies.diffusion_path import DiffusionPathPolicy

    return DiffusionPathPolicy.from_state(state)


def _build_diffusion_path(parts: Mapping[str, nn.Module], config: dict, seed: int) -> TensorDictModuleBase:
    return parts["diffusion"].reset(seed)


def _build_q_diffusion(parts: Mapping[str, nn.Module], config: dict, seed: int) -> TensorDictModuleBase:
    from herd.policies.diffusion_path import make_q_diffusion_policy

    decimals = (config.get("env") or {}).get("action_pose_decimals", 2)  # as the env plans the pixel's goal
    path_policy = parts["diffusion"].use_sampler(config.get("diffusion")).reset(seed)  # the run's sampler options
    return make_q_diffusion_policy(make_qvalue_actor(parts["qnet"]), path_policy, decimals)


def _build_herd(parts: Mapping[str, nn.Module], config: dict, seed: int) -> TensorDictModuleBase:
    from herd.policies.hierarchical import make_herd_policy

    decimals = (config.get("env") or {}).get("action_pose_decimals", 2)
    path_policy = parts["diffusion"].use_sampler(config.get("diffusion")).reset(seed)  # the run's sampler options
    return make_herd_policy(make_qvalue_actor(parts["qnet"]), path_policy, None, decimals)


register_component(Component("diffusion", "diffusion", _load_diffusion))
register_policy(
    PolicyType(
        "diffusion_path",
        ("diffusion",),
        _build_diffusion_path,
        "the diffusion path policy alone: state + goal -> 32 waypoints (a low level; the goal comes from elsewhere)",
        acts_in_env=False,
    )
)
register_policy(
    PolicyType(
        "q_diffusion",
        ("qnet", "diffusion"),
        _build_q_diffusion,
        "greedy spatial Q actor picks the goal, the diffusion policy draws the path to it "
        "(env.low_level=diffusion: the only-diffusion ablation)",
    )
)
register_policy(
    PolicyType(
        "herd",
        ("qnet", "diffusion"),
        _build_herd,
        "HeRD: greedy spatial Q actor; the shortest path where it pushes a box, else a diffusion path sampled "
        "for those envs only (env.low_level=herd; bound to its env by herd.policies.hierarchical.bind_env)",
    )
)


# --- the RRT* baseline (reference §12; herd.policies.rrt_path, imported when used) ---
def _build_rrt(parts: Mapping[str, nn.Module], config: dict, seed: int) -> TensorDictModuleBase:
    from herd.policies.rrt_path import make_rrt_policy
    from herd.policies.rrt_star import RRTStarSettings

    return make_rrt_policy(make_qvalue_actor(parts["qnet"]), RRTStarSettings.from_dict(config.get("rrt")), seed)


register_policy(
    PolicyType(
        "rrt",
        ("qnet",),
        _build_rrt,
        "the RRT* baseline (reference §12): HeRD with an RRT* planner in place of diffusion; the Q actor picks the "
        "pixel, the shortest path where it pushes a box, else RRT* on the world's c-space with the authors' push "
        "costs for boxes (env.low_level=herd; bound to its env; the Q-network from a HeRD or SAM run)",
    )
)
