"""Chapter 5 trainings at 1000 episodes on today's code (64 envs, as the paper budget); see README.md."""
import time, json, torch
from vgpl_edu.agents.dqn import DQNConfig, train_dqn, QNetwork
from vgpl_edu.agents.hrl_grg import HRLConfig, train_hierarchical
torch.optim.Adam([torch.zeros(1, requires_grad=True)])
E = 1000
cfg = DQNConfig(variant="dqn", episodes=E, eps_episodes=E // 3, curriculum_episodes=E // 2, update_every=8, seed=0, num_envs=64)
t = time.perf_counter(); _, out = train_dqn(cfg, desc="new"); print(json.dumps({"code": "new", "model": "DQN", "episodes": E, "steps": int(out.steps.sum()), "seconds": round(time.perf_counter() - t, 1)}), flush=True)
torch.manual_seed(0); low = QNetwork(2, 4)
cfg = HRLConfig(method="hrl-grg", episodes=E, eps_episodes=E // 3, curriculum_episodes=E // 2, update_every=4, seed=0, num_envs=64)
t = time.perf_counter(); _, out = train_hierarchical(cfg, low, desc="new"); print(json.dumps({"code": "new", "model": "HRL-GRG", "episodes": E, "steps": int(out.steps.sum()), "seconds": round(time.perf_counter() - t, 1)}), flush=True)
