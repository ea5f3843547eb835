"""Double DQN through TorchRL on a tiny stand-in net: the loss by hand, the distance discount, HardUpdate."""

import pytest
import torch
from tensordict import TensorDict
from torch import nn
from torchrl.objectives import DQNLoss, HardUpdate

from herd.policies.q_actor import make_qvalue_actor
from herd.training.double_dqn import hard_update_interval, make_double_dqn, random_batch

GAMMA = 0.99


class TinyQ(nn.Module):
    """Q(s)[pixel] = w . s[:, pixel] / 255 + b: cheap, and easy to evaluate by hand."""

    def __init__(self) -> None:
        super().__init__()
        self.conv = nn.Conv2d(4, 1, 1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.conv(obs.float() / 255).flatten(-3)


def _q(obs: torch.Tensor, w: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    return torch.einsum("c,nchw->nhw", w, obs.float() / 255).flatten(1) + b


def _set(net: TinyQ, w: list[float], b: float) -> None:
    with torch.no_grad():
        net.conv.weight.copy_(torch.tensor(w).view(1, 4, 1, 1))
        net.conv.bias.fill_(b)


def _huber(d: torch.Tensor) -> torch.Tensor:
    return torch.where(d.abs() < 1, 0.5 * d**2, d.abs() - 0.5)


@pytest.fixture
def setup():
    torch.manual_seed(0)
    net = TinyQ()
    _set(net, [-0.5, 1.0, 0.0, 2.0], 0.1)  # becomes the target: HardUpdate copies at construction
    dqn = make_double_dqn(net, gamma=GAMMA, target_update_every=3)
    _set(net, [1.0, -1.0, 0.5, 0.0], 0.0)  # the online net now differs from the target
    return net, dqn


def test_double_dqn_loss_by_hand(setup):
    net, dqn = setup
    batch = random_batch(8, torch.Generator().manual_seed(1))
    batch["next", "reward"] = torch.linspace(-3, 3, 8).view(8, 1)  # both Huber branches are hit
    batch["next", "terminated"][:2] = True
    batch["next", "terminated"][2:] = False
    batch["next", "done"] = batch["next", "terminated"].clone()
    batch["next", "steps_to_next_obs"] = torch.linspace(0.0, 7.5, 8).view(8, 1)  # distance / 2.5

    w_on, b_on = net.conv.weight.detach().view(4), net.conv.bias.detach()
    w_tg = torch.tensor([-0.5, 1.0, 0.0, 2.0])
    s, s2 = batch["observation"], batch["next", "observation"]
    q_sa = _q(s, w_on, b_on).gather(1, batch["action"].view(8, 1)).squeeze(1)
    a_online = _q(s2, w_on, b_on).argmax(1)
    q_target_next = _q(s2, w_tg, torch.tensor(0.1))
    assert (a_online != q_target_next.argmax(1)).any()  # double DQN differs from max-target DQN here
    r = batch["next", "reward"].squeeze(1)
    not_term = 1 - batch["next", "terminated"].float().squeeze(1)
    disc = GAMMA ** batch["next", "steps_to_next_obs"].squeeze(1)
    target = r + disc * q_target_next.gather(1, a_online.view(8, 1)).squeeze(1) * not_term
    d = q_sa - target
    assert (d.abs() > 1).any() and (d.abs() < 1).any()

    loss = dqn.loss(batch)["loss"]
    torch.testing.assert_close(loss, _huber(d).mean(), rtol=1e-5, atol=1e-6)
    # And it is not the plain-gamma or the max-over-target variant.
    plain = r + GAMMA * q_target_next.gather(1, a_online.view(8, 1)).squeeze(1) * not_term
    vanilla = r + disc * q_target_next.max(1).values * not_term
    assert not torch.allclose(loss, _huber(q_sa - plain).mean())
    assert not torch.allclose(loss, _huber(q_sa - vanilla).mean())


def test_loss_gradient_only_reaches_online_params(setup):
    _, dqn = setup
    loss = dqn.loss(random_batch(4, torch.Generator().manual_seed(2)))["loss"]
    loss.backward()
    assert all(p.grad is not None for p in dqn.loss.parameters())
    assert all(not p.requires_grad for p in dqn.loss.target_value_network_params.values(True, True))


def test_hard_update_interval():
    assert [hard_update_interval(k) for k in (1, 2, 1000)] == [0, 1, 999]
    for bad in (0, -3, 2.5):
        with pytest.raises(ValueError, match="positive integer"):
            hard_update_interval(bad)


def _target_equals_online(loss: DQNLoss) -> bool:
    on = loss.value_network_params.values(True, True)
    tg = loss.target_value_network_params.values(True, True)
    return all(torch.equal(a, b) for a, b in zip(on, tg, strict=True))


def _copies(updater: HardUpdate, net: TinyQ, loss: DQNLoss, calls: int) -> list[int]:
    copied = []
    for t in range(1, calls + 1):
        with torch.no_grad():
            net.conv.bias.add_(1.0)  # stands in for an optimizer step
        updater.step()
        if _target_equals_online(loss):
            copied.append(t)
    return copied


def test_hard_update_period_is_interval_plus_one():
    """The TorchRL gotcha: value_network_update_interval=K copies on the (K+1)-th step() call."""
    net = TinyQ()
    loss = DQNLoss(make_qvalue_actor(net), loss_function="smooth_l1", delay_value=True, double_dqn=True)
    assert _copies(HardUpdate(loss, value_network_update_interval=3), net, loss, 12) == [4, 8, 12]


def test_make_double_dqn_copies_every_k(setup):
    net, dqn = setup  # target_update_every=3
    assert _copies(dqn.updater, net, dqn.loss, 9) == [3, 6, 9]


def test_update_step(setup):
    net, dqn = setup
    before = net.conv.weight.detach().clone()
    target_before = dqn.loss.target_value_network_params.clone()
    loss = dqn.update(random_batch(4, torch.Generator().manual_seed(3)))
    assert torch.isfinite(loss) and not loss.requires_grad
    assert not torch.equal(net.conv.weight, before)
    assert (dqn.loss.target_value_network_params == target_before).all()  # first copy is at update 3


def test_actor_greedy_unbatched():
    net = TinyQ()
    _set(net, [1.0, 0.0, 0.0, 0.0], 0.0)
    obs = torch.zeros(4, 96, 96, dtype=torch.uint8)
    obs[0, 10, 20] = 255
    out = make_qvalue_actor(net)(TensorDict(observation=obs))
    assert out["action"].shape == () and int(out["action"]) == 10 * 96 + 20
    assert out["action_value"].shape == (9216,)


def test_update_under_bf16_autocast():
    torch.manual_seed(0)
    net = TinyQ()
    dqn = make_double_dqn(net, amp_dtype=torch.bfloat16)
    before = net.conv.weight.detach().clone()
    loss = dqn.update(random_batch(4, torch.Generator().manual_seed(4)))
    assert torch.isfinite(loss)
    assert net.conv.weight.dtype == torch.float32 and not torch.equal(net.conv.weight, before)
