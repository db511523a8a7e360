"""HIEM's proxy (section 3.3.3): the intrinsic low level Q_l^i(s, sg, a), pre-trained by Eq. 3.6 to
approach a sub-goal object from where it is in view, then frozen and handed to HIEM's training
(`agents.hiem.train_hiem`) as the explorer of its first episodes.

`approach_env` is the proxy's task (one option's steps to reach a sub-goal's goal poses), `train_proxy`
its Double-DQN pre-training with r^i = 1 at the goal poses (`hiem.intrinsic_target`), and
`ProxyPolicy` the trained proxy alone as a test policy on that task.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

from .. import budget as _budget
from ..utils.seeding import seed_everything
from .common import NUM_ACTIONS, Learner, ReplayBuffer, TrainConfig, epsilon_greedy_choices
from .hiem import SubgoalSpace, curve_point, intrinsic_target
from .nets import LowLevelNet
from .search import SearchInputs, SearchTask, state_spec, subgoal_inputs


def train_proxy(task: SearchTask, train: TrainConfig, max_option_steps: int = 25,
                desc: str = "proxy", quiet: bool | None = None) -> tuple[LowLevelNet, dict]:
    """Pre-train the proxy Q_l^i(s, sg, a) by Eq. 3.6: approach a sub-goal object from where it is
    in view, within an option's `max_option_steps`; r^i = 1 at the object's goal poses. Returns
    the net (frozen: the public code fixes it after pre-training) and its training record.
    quiet: no progress bar (None: `budget.is_quiet()`)."""
    seed_everything(train.seed)
    rng = np.random.default_rng(train.seed)
    tables = task.tables
    space = SubgoalSpace(task.context, tables=tables)
    env = approach_env(task, train.num_envs, max_option_steps)
    net = LowLevelNet(NUM_ACTIONS, size=task.size)
    learner = Learner(net, train.lr, "adam", clip=10.0, target_update=train.target_update)
    spec = state_spec(0)
    replay = ReplayBuffer(train.buffer, {**spec, **{"next_" + k: v for k, v in spec.items()}, "channel": ((), np.int64),
                                         "action": ((), np.int64), "reward": ((), np.float32), "done": ((), np.float32)})
    inputs = SearchInputs(train.num_envs, tables)
    obs, info = env.reset(seed=train.seed)
    no_target = np.zeros((train.num_envs, 0), np.float32)  # the proxy does not see the final goal
    inputs.start(np.arange(train.num_envs), info["pose_id"], no_target)
    channel = np.array([tables.channel(t) for t in info["target"]])
    successes: list[bool] = []
    curve: list[tuple] = []
    bar = _budget.progress(None, total=train.steps, desc=desc, unit="step", quiet=quiet)
    for step in range(0, train.steps, train.num_envs):
        state = inputs.state()
        with torch.no_grad():
            q = net(*subgoal_inputs(state, tables, channel))
        actions = epsilon_greedy_choices(q, train.epsilon(step), rng, draws="coins_first")
        obs, reward, terminated, truncated, info = env.step(actions)
        ended = terminated | truncated
        nxt = inputs.step({"target": no_target}, info)
        replay.add_batch(**state, **{"next_" + k: v for k, v in nxt.items()}, channel=channel, action=actions,
                         reward=reward.astype(np.float32), done=terminated.astype(np.float32))
        channel = np.where(ended, [tables.channel(t) for t in info["target"]], channel)  # new episodes' sub-goals
        successes.extend(terminated[ended].tolist())
        if len(replay) >= train.learning_starts:
            for _ in range(train.updates_per_step):
                b = replay.sample(train.batch_size, rng)
                x = subgoal_inputs(b, tables, b["channel"].numpy())
                x_next = subgoal_inputs({"poses": b["next_poses"]}, tables, b["channel"].numpy())
                q_taken = net(*x).gather(1, b["action"][:, None]).squeeze(1)
                with torch.no_grad():  # Eq. 3.6, the max taken the Double-DQN way
                    y = intrinsic_target(b["reward"], b["done"], 0.99, learner.q_target(*x_next), net(*x_next))
                learner.step(q_taken, y)
        curve_point(curve, step, successes, 100 * train.num_envs)
        bar.update(train.num_envs)
    bar.close()
    env.close()
    for p in net.parameters():
        p.requires_grad_(False)
    return net.eval(), {"curve": curve, "episodes": len(successes)}


class ProxyPolicy:
    """The proxy pi_l^p(a | s, sg) alone as a test policy for `evaluate` on the approach env of
    `approach_env`: it approaches each episode's target as its sub-goal (epsilon-greedy)."""

    def __init__(self, task: SearchTask, proxy: LowLevelNet, epsilon: float = 0.05, seed: int = 0) -> None:
        self.tables, self.proxy, self.epsilon = task.tables, proxy.eval(), float(epsilon)
        self.rng = np.random.default_rng(seed)

    def reset(self, obs: dict, info: dict) -> None:
        n = len(info["pose_id"])
        self.inputs = SearchInputs(n, self.tables)
        self.inputs.start(np.arange(n), info["pose_id"], np.zeros((n, 0), np.float32))
        self.first = True

    def __call__(self, obs: dict, info: dict) -> np.ndarray:
        if not self.first:
            self.inputs.step({"target": np.zeros((len(info["pose_id"]), 0), np.float32)}, info)
        self.first = False
        channel = np.array([self.tables.channel(t) for t in info["target"]])
        with torch.no_grad():
            q = self.proxy(*subgoal_inputs(self.inputs.state(), self.tables, channel))
        return epsilon_greedy_choices(q, self.epsilon, self.rng, draws="coins_first")


def approach_env(task: SearchTask, num_envs: int, max_option_steps: int = 25):
    """The proxy's task as a vector env: approach a sub-goal category from where it is in view,
    within one option's steps (the env the proxy pre-trains in)."""
    return gym.make_vec("vgpl/ObjectApproach-v0", num_envs=num_envs, house=task.house,
                        target=list(SubgoalSpace(task.context).names[:-1]), observation=("depth10",),
                        max_steps=max_option_steps, autoreset_mode="same_step")
