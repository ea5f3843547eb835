"""The policy registry: a checkpoint's config names its policy type, components may come from other checkpoints."""

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModuleBase

from herd.io.checkpoint import Checkpointer, CheckpointError
from herd.models import make_qnet
from herd.policies import registry
from herd.policies.registry import Component, PolicyType, load_policy, make_policy

QNET = {"name": "lite", "kwargs": {}}


def _save(root, state, policy=None) -> str:
    config = {"qnet": QNET, "trainer": {"name": "dqn"}}
    if policy is not None:
        config["policy"] = policy
    return str(Checkpointer(root).save(1, state, config))


class _Pair(TensorDictModuleBase):
    """A test policy built from two components: it writes a number from each, to show where they came from."""

    in_keys, out_keys = ["observation"], ["action"]

    def __init__(self, qnet, aux) -> None:
        super().__init__()
        self.qnet, self.aux = qnet, aux

    def forward(self, td):
        td["action"] = self.aux.weight.detach().reshape(()).long()
        return td


@pytest.fixture
def pair_type(monkeypatch):
    monkeypatch.setitem(registry.COMPONENTS, "aux", Component("aux", "aux", lambda w, cfg, folder: _aux(w)))
    spec = PolicyType("pair", ("qnet", "aux"), lambda parts, cfg, seed: _Pair(parts["qnet"], parts["aux"]), "test")
    monkeypatch.setitem(registry.POLICY_TYPES, "pair", spec)


def _aux(weights):
    module = torch.nn.Linear(1, 1, bias=False)
    module.load_state_dict(weights)
    return module


def _aux_weights(value: float):
    return {"weight": torch.full((1, 1), value)}


def test_a_legacy_checkpoint_without_policy_type_is_the_spatial_q_actor(tmp_path):
    folder = _save(tmp_path, {"qnet": make_qnet("lite").state_dict()})
    loaded = load_policy(folder)
    assert loaded.type == "spatial_q"
    out = loaded.module(TensorDict(observation=torch.zeros(2, 4, 96, 96, dtype=torch.uint8), batch_size=[2]))
    assert out["action"].shape == (2,) and out["action_value"].shape == (2, 9216)
    assert not any(m.training for m in loaded.module.modules())  # evaluation mode


def test_a_policy_is_composed_from_two_checkpoints(tmp_path, pair_type):
    qnet_run = _save(tmp_path / "a", {"qnet": make_qnet("lite").state_dict()}, {"type": "pair", "checkpoints": {}})
    aux_run = _save(tmp_path / "b", {"aux": _aux_weights(7.0)})
    loaded = load_policy(qnet_run, components={"aux": aux_run})
    assert loaded.type == "pair" and loaded.sources["aux"].parent == tmp_path / "b"
    assert int(loaded.module(TensorDict(observation=torch.zeros(4, 96, 96)))["action"]) == 7
    # the config may name the other checkpoint itself; an explicit component wins over it
    other = _save(tmp_path / "c", {"aux": _aux_weights(3.0)})
    named = _save(
        tmp_path / "d", {"qnet": make_qnet("lite").state_dict()}, {"type": "pair", "checkpoints": {"aux": aux_run}}
    )
    assert int(load_policy(named).module(TensorDict(observation=torch.zeros(4, 96, 96)))["action"]) == 7
    assert int(load_policy(named, {"aux": other}).module(TensorDict(observation=torch.zeros(4, 96, 96)))["action"]) == 3


def test_a_missing_component_names_the_option_that_gives_it(tmp_path, pair_type):
    folder = _save(tmp_path, {"qnet": make_qnet("lite").state_dict()}, {"type": "pair", "checkpoints": {}})
    with pytest.raises(
        CheckpointError, match="needs a aux and checkpoint .* holds none; give one with --component aux="
    ):
        load_policy(folder)


def test_unknown_policy_type_and_component_are_one_clear_error(tmp_path):
    folder = _save(tmp_path, {"qnet": make_qnet("lite").state_dict()}, {"type": "diffusionz", "checkpoints": {}})
    with pytest.raises(
        CheckpointError,
        match="unknown policy type 'diffusionz'; registered: diffusion_path, greedy, herd, q_diffusion, random, "
        "rrt, spatial_q",
    ):
        load_policy(folder)
    good = _save(tmp_path / "g", {"qnet": make_qnet("lite").state_dict()})
    with pytest.raises(ValueError, match=r"has no component\(s\) \['diffusion'\]"):
        load_policy(good, components={"diffusion": good})


def test_make_policy_checks_its_components():
    assert make_policy("random", seed=3) is not None
    with pytest.raises(ValueError, match=r"needs component\(s\) \['qnet'\]"):
        make_policy("spatial_q")
