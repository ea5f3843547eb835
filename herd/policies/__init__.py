"""Everything that acts: each policy is a TensorDict module for `env.rollout`, collectors and evaluation.

The registry (herd.policies.registry) rebuilds any of them from checkpoint folders.
"""

from herd.policies.q_actor import make_egreedy_policy, make_qvalue_actor
from herd.policies.random_goal import RandomGoalPolicy
from herd.policies.registry import POLICY_TYPES, LoadedPolicy, load_policy, make_env_for, make_policy
from herd.policies.scripted_pusher import ScriptedPusher, ScriptedPusherPolicy

__all__ = [
    "POLICY_TYPES",
    "LoadedPolicy",
    "RandomGoalPolicy",
    "ScriptedPusher",
    "ScriptedPusherPolicy",
    "load_policy",
    "make_egreedy_policy",
    "make_env_for",
    "make_policy",
    "make_qvalue_actor",
]
