"""The flat learners of Table 3.1 on the high level's trunk: DQN (Mnih et al. 2015) and A2C, our
stand-in for A3C (Mnih et al. 2016; the synchronous version on N vector envs, as chapter 2).

Both see what HIEM's high level sees (section 3.4.2, "a similar network architecture as our
high-level network"): 4 frames of the 10 x 10 segmentation (its channels reduced by a 1 x 1
convolution) and depth, and the target's one-hot, through `SearchTrunk`. DQN puts one Q per atomic
action on it, Q^e(s, g, a), learned with Double DQN (chapter 5's core) from the sparse extrinsic
reward; A2C puts the policy pi(a | s, g) and the value V^e(s, g), learned from 10-step returns
with chapter 2's loss (entropy weight 0.01) by the actor-critic loop SCENE PRIORS shares
(`search.train_actor_critic`). Both test with `search.FlatPolicy`.
"""
from __future__ import annotations

import numpy as np
import torch
from torch import nn

from .. import budget as _budget
from .common import NUM_ACTIONS, Learner, ReplayBuffer, TrainConfig, double_dqn_targets, epsilon_greedy_choices
from .nets import SearchTrunk
from .search import HIDDEN, SIZE, AnySearchTask, start_training, state_spec, to_tensors, train_actor_critic


class FlatNet(nn.Module):
    """The trunk and one head: Q^e(s, g, a) (DQN, `value=False`) or pi's logits and V^e (A2C)."""

    def __init__(self, n_classes: int, n_targets: int, value: bool = False, hidden: int = HIDDEN,
                 size: int = SIZE) -> None:
        super().__init__()
        self.trunk = SearchTrunk(n_classes, n_targets, size=size, hidden=hidden)
        self.head = nn.Linear(hidden, NUM_ACTIONS)
        self.value = nn.Linear(hidden, 1) if value else None

    def forward(self, semantic: torch.Tensor, depth: torch.Tensor, target: torch.Tensor):
        z = self.trunk(semantic, depth, target)
        return self.head(z) if self.value is None else (self.head(z), self.value(z).squeeze(1))


def train_dqn(task: AnySearchTask, train: TrainConfig, desc: str = "DQN", net: nn.Module | None = None,
              curriculum_episodes: int | None = None) -> tuple[dict[str, nn.Module], dict]:
    """DQN with Double-DQN targets, epsilon-greedy, one replay of atomic transitions. `net`: the Q
    network (default `FlatNet` on the task's channels), any module of the trunk's inputs;
    `curriculum_episodes`: section 5.4.1's curriculum (`search.start_training`; None: none)."""
    rng = np.random.default_rng(train.seed)
    env, inputs, T = start_training(task, train, curriculum_episodes)
    net = net if net is not None else FlatNet(len(task.tables.categories), T, size=task.size)
    learner = Learner(net, train.lr, "adam", clip=10.0, target_update=train.target_update)
    spec = state_spec(T)
    replay = ReplayBuffer(train.buffer, {**spec, **{"next_" + k: v for k, v in spec.items()}, "action": ((), np.int64),
                                         "reward": ((), np.float32), "done": ((), np.float32)})
    successes: list[bool] = []
    curve: list[tuple[int, float]] = []
    bar = _budget.progress(None, total=train.steps, desc=desc, unit="step")
    for step in range(0, train.steps, train.num_envs):
        state = inputs.state()
        with torch.no_grad():
            q = net(*inputs.tensors(state))
        actions = epsilon_greedy_choices(q, train.epsilon(step), rng, draws="coins_first")
        obs, reward, terminated, truncated, info = env.step(actions)
        nxt = inputs.step(obs, info)
        replay.add_batch(**state, **{"next_" + k: v for k, v in nxt.items()}, action=actions,
                         reward=reward.astype(np.float32), done=terminated.astype(np.float32))
        successes.extend(terminated[terminated | truncated].tolist())
        if len(replay) >= train.learning_starts:
            for _ in range(train.updates_per_step):
                b = replay.sample(train.batch_size, rng)
                x = to_tensors(b, inputs.tables)
                x_next = to_tensors({"poses": b["next_poses"], "target": b["next_target"]}, inputs.tables)
                q_taken = net(*x).gather(1, b["action"][:, None]).squeeze(1)
                with torch.no_grad():
                    y = double_dqn_targets(b["reward"], torch.full_like(b["reward"], 0.99), b["done"], net(*x_next),
                                           learner.q_target(*x_next))
                learner.step(q_taken, y)
        if successes and (step // train.num_envs) % 100 == 0:
            curve.append((step, float(np.mean(successes[-100:]))))
        bar.update(train.num_envs)
    bar.close()
    env.close()
    return {"net": net}, {"curve": curve, "episodes": len(successes)}


def train_a2c(task: AnySearchTask, train: TrainConfig, n_steps: int = 10, entropy_weight: float = 0.01,
              desc: str = "A2C", net: nn.Module | None = None, curriculum_episodes: int | None = None
              ) -> tuple[dict[str, nn.Module], dict]:
    """A2C (`search.train_actor_critic`: `n_steps`-step rollouts, chapter 2's n-step returns and loss)
    on `FlatNet` with a value head, built once the training is seeded; or on `net`, any actor-critic
    of the trunk's inputs; `curriculum_episodes` as `train_dqn`'s."""
    def make(num_targets: int) -> nn.Module:
        return net if net is not None else FlatNet(len(task.tables.categories), num_targets, value=True,
                                                   size=task.size)
    return train_actor_critic(task, train, make, n_steps, entropy_weight, desc, curriculum_episodes)
