"""The joint online forward (observations and next observations in one batch) against TorchRL's DQNLoss.

    .venv/bin/python experiments/speed/joint_forward.py --rounds 8 > experiments/speed/joint_forward.json

DQNLoss runs the online network twice (s with grad, s' without, for the double-DQN argmax) and the target
network once. Joining the two online forwards halves their calls but puts s' into the autograd graph: the
backward then computes weight gradients over 2B samples whose s' half carries zero gradient. This measures
both on one thread, interleaved in one process (blocks of updates, alternating), and checks that the joint
loss equals DQNLoss's to float tolerance on the same batch, so the comparison is of equal work.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import torch
import torch.nn.functional as F

from herd.bench.cli import machine
from herd.models import make_qnet
from herd.training.double_dqn import DoubleDQN, make_double_dqn, random_batch


def joint_loss(dqn: DoubleDQN, batch, gamma: float = 0.99) -> torch.Tensor:
    """Double DQN smooth-L1 TD(0) loss with one online forward over [s; s'] (the reference's arithmetic)."""
    net = dqn.actor.module[0].module  # QValueActor -> its value network
    s, s2 = batch["observation"], batch["next", "observation"]
    q = net(torch.cat([s, s2]))
    q_s, q_s2 = q[: len(s)], q[len(s) :].detach()
    pred = q_s.gather(-1, batch["action"].unsqueeze(-1))
    next_action = q_s2.argmax(-1, keepdim=True)
    with torch.no_grad(), dqn.loss.target_value_network_params.to_module(dqn.loss.value_network):
        next_value = net(s2).gather(-1, next_action)
    discount = gamma ** batch["next", "steps_to_next_obs"]
    target = batch["next", "reward"] + discount * (~batch["next", "terminated"]).int() * next_value
    return F.smooth_l1_loss(pred, target)


def update_joint(dqn: DoubleDQN, batch) -> None:
    loss = joint_loss(dqn, batch)
    dqn.optimizer.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(dqn.loss.parameters(), dqn.grad_clip)
    dqn.optimizer.step()
    dqn.updater.step()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=8)
    p.add_argument("--block", type=int, default=10)
    args = p.parse_args()
    torch.set_num_threads(1)
    batch = random_batch(32, torch.Generator().manual_seed(0))
    torch.manual_seed(0)
    check = make_double_dqn(make_qnet("lite"))
    reference = check.loss(batch.clone())["loss"].item()
    joint = joint_loss(check, batch.clone()).item()
    dqns = {}
    for name in ("dqnloss", "joint"):
        torch.manual_seed(0)
        dqns[name] = make_double_dqn(make_qnet("lite"))
    times: dict[str, list[float]] = {name: [] for name in dqns}
    for r in range(args.rounds + 1):
        for name, dqn in dqns.items():
            for _ in range(args.block):
                b = batch.clone()
                tic = time.perf_counter()
                dqn.update(b) if name == "dqnloss" else update_joint(dqn, b)
                if r:  # round 0 warms both up
                    times[name].append(1e3 * (time.perf_counter() - tic))
    med = {name: statistics.median(ts) for name, ts in times.items()}
    record = {
        "loss_dqnloss": reference,
        "loss_joint": joint,
        "update_ms": med,
        "joint_over_dqnloss": med["joint"] / med["dqnloss"],
        "updates_each": len(times["joint"]),
        **machine(),
    }
    print(json.dumps(record))


if __name__ == "__main__":
    main()
