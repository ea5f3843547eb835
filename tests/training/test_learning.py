"""A cheap learning test: the trainer's Double DQN update fits a fixed batch to its Bellman targets.

The trainer is built from the Hydra config as `herd.train` builds it, its replay buffer holds only a
fixed set of 16 hand-made transitions, and `learn` runs its update rounds on them. The target network
is never copied during the test, so the values the online network must reach are known in closed form:
  - 8 terminal transitions (s_i, a_i, r_i): Q(s_i, a_i) -> r_i;
  - 8 transitions (c_j, b_j, q_j) -> s_j, not terminal, K ministeps long:
    Q(c_j, b_j) -> q_j + gamma**K * Q_target(s_j, argmax_a Q(s_j, a)), with Q_target the initial network.
A broken optimizer step leaves the loss where it was; a broken target (the online network bootstrapped
from, terminal transitions bootstrapped, the distance discount ignored) moves the fixed point.
"""

import copy

import torch
from tensordict import TensorDict

from herd.world.config import NUM_ACTIONS

N, K, GAMMA, UPDATES = 8, 20.0, 0.99, 400


def _fixed_batch(generator: torch.Generator) -> tuple[TensorDict, dict[str, torch.Tensor]]:
    def obs() -> torch.Tensor:
        return torch.randint(0, 256, (N, 4, 96, 96), dtype=torch.uint8, generator=generator)

    end, chain, after_end = obs(), obs(), obs()
    a, b = (torch.randint(0, NUM_ACTIONS, (N,), generator=generator) for _ in range(2))
    r = 1 + 2 * torch.rand(N, 1, generator=generator)  # terminal rewards in [1, 3]
    q = torch.rand(N, 1, generator=generator) - 0.5  # chain rewards in [-0.5, 0.5]
    terminal = torch.cat([torch.ones(N, 1, dtype=torch.bool), torch.zeros(N, 1, dtype=torch.bool)])
    nxt = {
        "observation": torch.cat([after_end, end]),  # a chain transition leads to an end state
        "reward": torch.cat([r, q]),
        "done": terminal,
        "terminated": terminal.clone(),
        "steps_to_next_obs": torch.full((2 * N, 1), K),  # discount gamma ** K
    }
    batch = TensorDict({"observation": torch.cat([end, chain]), "action": torch.cat([a, b]), "next": nxt}, [2 * N])
    return batch, {"end": end, "chain": chain, "a": a, "b": b, "r": r[:, 0], "q": q[:, 0]}


def test_the_double_dqn_update_fits_a_fixed_batch_to_its_bellman_targets(tiny_config, one_torch_thread, tmp_path):
    from herd.training.dqn_trainer import DQNTrainer

    cfg = tiny_config("trainer.batch_size=16", "trainer.buffer_size=16", "trainer.target_update_every=1000000")
    assert cfg.trainer.gamma == GAMMA
    trainer = DQNTrainer(cfg, tmp_path)
    batch, t = _fixed_batch(torch.Generator().manual_seed(0))
    trainer.buffer.extend(batch)
    initial = copy.deepcopy(trainer.net).eval()  # the target network for the whole test

    losses = trainer.learn(UPDATES)
    assert len(losses) == UPDATES and trainer.updates == UPDATES
    first, last = sum(losses[:10]) / 10, sum(losses[-10:]) / 10
    assert last < first / 100, f"loss {first:.3g} -> {last:.3g}"

    rows = torch.arange(N)
    with torch.no_grad():
        q_end, q_chain = trainer.net(t["end"]), trainer.net(t["chain"])
        greedy = q_end.argmax(-1)  # Double DQN: the online network picks, the target network values
        want_chain = t["q"] + GAMMA**K * initial(t["end"])[rows, greedy]
    assert torch.allclose(q_end[rows, t["a"]], t["r"], atol=0.02), (q_end[rows, t["a"]], t["r"])
    assert torch.allclose(q_chain[rows, t["b"]], want_chain, atol=0.02), (q_chain[rows, t["b"]], want_chain)
