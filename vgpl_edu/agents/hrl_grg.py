"""HRL-GRG (section 5.3) and H-DQN in the goal grid world, with the ablations of Table 5.4.

One agent class; the methods are flags of `HRLConfig`:

| method         | high level                                   | relation | termination |
|----------------|----------------------------------------------|----------|-------------|
| `h-dqn`        | Q over all goals + random, one-hot final goal | -        | -           |
| `hrl-grg`      | one Q per candidate, map x C(tau*(sg, g))     | yes      | yes         |
| `-relation`    | same network, candidate map not weighted      | no       | yes         |
| `-termination` | as hrl-grg                                    | yes      | no          |
| `-high-level`  | no network: the candidate with the best C     | yes      | yes         |

Candidates (the sub-goal space) are the goals visible in the 7x7 window plus a back-up
"random" sub-goal (GRG node 16), under which the low level acts at random. The low level is
the pre-trained goal-reaching DQN of `vgpl_edu.agents.dqn`, frozen here, given the sub-goal's
position as its "designated goal" channel. An option ends when the sub-goal is reached, after
`max_low_steps` (N_max^l = 10) steps, or, with termination, as soon as a goal on the planned
path tau*(sg, g) after sg appears (section 5.3.4; "appears": it was not in view when the
option began, else the high level could have chosen it). Every option updates the GRG.
"""
from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import torch

from ..budget import progress
from ..graphs.grg import GoalsRelationalGraph
from ..world.gridworld import NUM_GOALS, WINDOW, load_maps
from .common import Learner, ReplayBuffer, double_dqn_targets, linear_epsilon
from .dqn import QNetwork

RANDOM = NUM_GOALS  # the back-up "random" sub-goal, GRG node 16
NUM_NODES = NUM_GOALS + 1
METHODS = ("h-dqn", "hrl-grg", "-relation", "-termination", "-high-level")


@dataclass
class HRLConfig:
    """A hierarchical method of Tables 5.3 / 5.4 and its training hyperparameters."""

    method: str = "hrl-grg"
    """one of METHODS"""
    episodes: int = 3000
    """training episodes"""
    max_steps: int = 100
    """N_max, the episode cap"""
    max_low_steps: int = 10
    """N_max^l, the low level's steps per option"""
    gamma: float = 0.99
    """discount factor (also the GRG's gamma in x_k = gamma^(k-1))"""
    lr: float = 5e-4
    """learning rate of the high level"""
    optimizer: str = "adam"
    """'rmsprop' (Table 5.2) or 'adam'"""
    batch_size: int = 64
    """batch size"""
    replay_size: int = 10_000
    """replay capacity (options)"""
    update_every: int = 1
    """options between high-level updates"""
    target_update: int = 300
    """updates between target-network copies"""
    learning_starts: int = 200
    """options collected before the first update"""
    eps_start: float = 1.0
    """initial exploration rate of the high level"""
    eps_end: float = 0.1
    """final exploration rate"""
    eps_episodes: int = 1000
    """episodes over which epsilon anneals"""
    low_epsilon: float = 0.1
    """random actions of the frozen low level (the authors' code: 0.1)"""
    softmax_temperature: float = 0.1
    """exploration samples a candidate from softmax(C / T) (the authors' code)"""
    curriculum_episodes: int = 1000
    """episodes of the start-near-the-goal curriculum"""
    seed: int = 0
    """training seed"""

    @property
    def use_relation(self) -> bool:
        return self.method in ("hrl-grg", "-termination", "-high-level")

    @property
    def use_termination(self) -> bool:
        return self.method in ("hrl-grg", "-relation", "-high-level")

    @property
    def uses_grg(self) -> bool:
        return self.method != "h-dqn"

    @property
    def high_network(self) -> str | None:
        return {"h-dqn": "onehot", "-high-level": None}.get(self.method, "candidate")


class HierarchicalAgent:
    """High level (sub-goal choice) + frozen low level (actions) + the GRG."""

    def __init__(self, cfg: HRLConfig, low_net: QNetwork, grg: GoalsRelationalGraph | None = None) -> None:
        if cfg.method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}; got {cfg.method!r}")
        self.cfg = cfg
        self.low = low_net.eval()
        for p in self.low.parameters():
            p.requires_grad_(False)
        self.grg = grg if grg is not None else GoalsRelationalGraph(NUM_NODES, cfg.max_low_steps, cfg.gamma)
        self.rng = np.random.default_rng(cfg.seed)
        kind = cfg.high_network
        if kind == "candidate":  # Q_h(s, sg (.) C(tau*_{sg,g})): one value per candidate
            self.high = QNetwork(2, 1)
        elif kind == "onehot":  # H-DQN: Q over every goal + random, final goal one-hot
            self.high = QNetwork(1 + NUM_GOALS, NUM_NODES, extra_dim=NUM_GOALS)
        else:
            self.high = None
        self.learner = Learner(self.high, cfg.lr, cfg.optimizer, target_update=cfg.target_update) if self.high else None
        self.replay = self._make_replay() if self.high else None
        self.maps = load_maps()
        self.option: dict | None = None
        self.learning = False
        self.options_done = 0

    # ---------------------------------------------------------------- inputs
    def _make_replay(self) -> ReplayBuffer:
        if self.cfg.high_network == "candidate":
            x = ((2, WINDOW, WINDOW), np.float32)
            nxt = ((NUM_NODES, 2, WINDOW, WINDOW), np.float32)
            return ReplayBuffer(self.cfg.replay_size, {"x": x, "x2": nxt, "mask2": ((NUM_NODES,), bool), "r": ((), np.float32),
                                                       "discount": ((), np.float32), "done": ((), np.float32)})
        x = ((1 + NUM_GOALS, WINDOW, WINDOW), np.float32)
        return ReplayBuffer(self.cfg.replay_size, {"x": x, "g": ((NUM_GOALS,), np.float32), "sg": ((), np.int64), "x2": x,
                                                   "mask2": ((NUM_NODES,), bool), "r": ((), np.float32),
                                                   "discount": ((), np.float32), "done": ((), np.float32)})

    def candidates(self, info: dict) -> list[int]:
        """The sub-goal space: visible goals plus the back-up random sub-goal."""
        return [*info["visible_goals"], RANDOM]

    def candidate_inputs(self, window: np.ndarray, cands: list[int]) -> np.ndarray:
        """(n, 2, 7, 7): obstacles and each candidate's location map times C(tau*(sg, g))."""
        x = np.empty((len(cands), 2, WINDOW, WINDOW), dtype=np.float32)
        x[:, 0] = window[0]
        for n, c in enumerate(cands):
            loc = window[2 + c] if c != RANDOM else np.ones((WINDOW, WINDOW), np.float32)
            x[n, 1] = loc * (self.C[c, self.goal] if self.cfg.use_relation else 1.0)
        return x

    # ---------------------------------------------------------------- decisions
    def begin(self, obs: dict, info: dict, learning: bool = False) -> None:
        """Start an episode: the GRG is re-planned once per episode."""
        self.goal, self.map = int(info["goal"]), self.maps[int(info["map"])]
        self.C = self.grg.relations() if self.cfg.uses_grg else None
        self._plans: dict[int, set[int]] = {}
        self.option, self.learning = None, learning

    def _better(self, sg: int) -> set[int]:
        """Goals on tau*(sg, g) after sg: seeing one of them ends the option (section 5.3.4)."""
        if sg not in self._plans:
            path, value = self.grg.plan(sg, self.goal)
            self._plans[sg] = set(path[1:]) if value > 0 else set()
        return self._plans[sg]

    def choose(self, obs: dict, info: dict, epsilon: float) -> tuple[int, np.ndarray | None]:
        """Pick a sub-goal (and return the high-level input of the choice, for replay)."""
        cands = self.candidates(info)
        kind = self.cfg.high_network
        if kind == "onehot":
            x = obs["window"][[0, *range(2, 2 + NUM_GOALS)]]
            if self.rng.random() < epsilon:
                return int(self.rng.choice(cands)), x
            with torch.inference_mode():
                q = self.high(torch.from_numpy(x[None]), torch.from_numpy(obs["goal"][None]))[0].numpy()
            return max(cands, key=lambda c: q[c]), x
        relation = self.C[cands, self.goal]
        if self.rng.random() < epsilon:  # explore: sample by softmax of the GRG values
            p = np.exp((relation - relation.max()) / self.cfg.softmax_temperature)
            n = int(self.rng.choice(len(cands), p=p / p.sum()))
        elif kind is None:  # -high-level: graph planning alone
            best = np.flatnonzero(relation == relation.max())
            n = int(self.rng.choice(best))
        else:
            x = self.candidate_inputs(obs["window"], cands)
            with torch.inference_mode():
                q = self.high(torch.from_numpy(x)).squeeze(1).numpy()
            n = int(np.argmax(q))
        x = self.candidate_inputs(obs["window"], [cands[n]])[0] if kind == "candidate" else None
        return cands[n], x

    def act(self, obs: dict, info: dict, epsilon: float) -> int:
        """One low-level action; options begin and end inside."""
        if self.option is not None:
            self._observe(info)
            if self._option_over(info):
                self._end_option(obs, info, done=False)
        if self.option is None:
            sg, x = self.choose(obs, info, epsilon)
            self.option = {"sg": sg, "x": x, "steps": 0, "first_seen": {}, "reward": 0.0,
                           "visible_at_start": set(info["visible_goals"])}
        opt = self.option
        opt["steps"] += 1
        if opt["sg"] == RANDOM or self.rng.random() < self.cfg.low_epsilon:
            return int(self.rng.integers(4))
        x = obs["window"][[0, 2 + opt["sg"]]]  # the sub-goal as the low level's designated goal
        with torch.inference_mode():
            return int(self.low(torch.from_numpy(x[None])).argmax())

    def finish(self, obs: dict, info: dict, terminated: bool) -> None:
        """End of an episode: close the running option (success reward if terminated)."""
        if self.option is not None:
            self._observe(info)
            self.option["reward"] = 1.0 if terminated else 0.0
            self._end_option(obs, info, done=terminated)

    def _observe(self, info: dict) -> None:
        seen, k = self.option["first_seen"], self.option["steps"]
        for j in info["visible_goals"]:
            seen.setdefault(j, k)

    def _option_over(self, info: dict) -> bool:
        opt = self.option
        sg = opt["sg"]
        if sg != RANDOM and tuple(info["pose"]) == tuple(self.map.goals[sg]):
            return True
        if opt["steps"] >= self.cfg.max_low_steps:
            return True
        if self.cfg.use_termination and self.cfg.uses_grg:  # a better sub-goal has appeared
            better = self._better(sg) - opt["visible_at_start"]
            return any(j in better for j in info["visible_goals"])
        return False

    # ---------------------------------------------------------------- learning
    def _end_option(self, obs: dict, info: dict, done: bool) -> None:
        opt, self.option = self.option, None
        if not self.learning:
            return
        if self.cfg.uses_grg:
            self.grg.record(opt["sg"], opt["first_seen"])
        if self.high is None:
            return
        discount = self.cfg.gamma ** opt["steps"]  # the option ran N_t steps (SMDP form of Eq. 5.2)
        cands = self.candidates(info)
        mask = np.zeros(NUM_NODES, dtype=bool)
        if self.cfg.high_network == "candidate":
            x2 = np.zeros((NUM_NODES, 2, WINDOW, WINDOW), dtype=np.float32)
            x2[: len(cands)] = self.candidate_inputs(obs["window"], cands)
            mask[: len(cands)] = True
            self.replay.add(x=opt["x"], x2=x2, mask2=mask, r=opt["reward"], discount=discount, done=float(done))
        else:
            mask[cands] = True
            self.replay.add(x=opt["x"], g=obs["goal"], sg=opt["sg"], x2=obs["window"][[0, *range(2, 2 + NUM_GOALS)]],
                            mask2=mask, r=opt["reward"], discount=discount, done=float(done))
        self.options_done += 1
        if len(self.replay) >= self.cfg.learning_starts and self.options_done % self.cfg.update_every == 0:
            self.update()

    def update(self) -> float:
        """One Double-DQN step on the high level (Eq. 5.2 with the option's discount gamma^N_t)."""
        b = self.replay.sample(self.cfg.batch_size, self.rng)
        B = b["r"].shape[0]
        if self.cfg.high_network == "candidate":
            q_taken = self.high(b["x"]).squeeze(1)
            valid = b["x2"][b["mask2"]]  # only the real candidates of s' (the rest is padding)
            online = torch.full((B, NUM_NODES), float("-inf"))
            target = torch.zeros((B, NUM_NODES))
            with torch.no_grad():
                online[b["mask2"]] = self.high(valid).squeeze(1)
                target[b["mask2"]] = self.learner.q_target(valid).squeeze(1)
        else:
            q_taken = self.high(b["x"], b["g"]).gather(1, b["sg"][:, None]).squeeze(1)
            with torch.no_grad():
                online = self.high(b["x2"], b["g"])
                target = self.learner.q_target(b["x2"], b["g"])
        online = online.masked_fill(~b["mask2"], float("-inf"))
        y = double_dqn_targets(b["r"], b["discount"], b["done"], online, target)
        return self.learner.step(q_taken, y)


class HierarchicalPolicy:
    """A trained hierarchical agent as a policy for `vgpl_edu.evaluation.evaluate` (no learning)."""

    def __init__(self, agent: HierarchicalAgent, epsilon: float = 0.1) -> None:
        self.agent, self.epsilon = agent, epsilon

    def reset(self, obs, info) -> None:
        self.agent.begin(obs, info, learning=False)

    def __call__(self, obs, info) -> int:
        return self.agent.act(obs, info, self.epsilon)


def train_hierarchical(cfg: HRLConfig, env: gym.Env, low_net: QNetwork, desc: str | None = None) -> tuple[HierarchicalAgent, list[float]]:
    """Train a hierarchical method with the curriculum of section 5.4.1; returns (agent, returns)."""
    torch.manual_seed(cfg.seed)
    agent = HierarchicalAgent(cfg, low_net)
    returns = []
    for episode in progress(range(cfg.episodes), desc=desc or cfg.method):
        obs, info = env.reset(seed=cfg.seed * 100_003 + episode, options={"curriculum": episode})
        agent.begin(obs, info, learning=True)
        eps = linear_epsilon(episode, cfg.eps_start, cfg.eps_end, cfg.eps_episodes)
        done, total = False, 0.0
        while not done:
            obs, r, terminated, truncated, info = env.step(agent.act(obs, info, eps))
            total += r
            done = terminated or truncated
        agent.finish(obs, info, terminated)
        returns.append(total)
    return agent, returns
