"""Chapter 5 trainings at 1000 episodes on the code before the engine (c03f882); see README.md."""
import sys, time, json
sys.path.insert(0, "/tmp/old")  # a worktree of commit c03f882 (see README.md)
import torch
torch.set_num_threads(1)
from vgpl_edu.agents.dqn import DQNConfig, train_dqn, QNetwork
from vgpl_edu.agents.hrl_grg import HRLConfig, train_hierarchical
from vgpl_edu.experiments.goal_grid import make_env
torch.optim.Adam([torch.zeros(1, requires_grad=True)])
E = 1000
def counted(env):
    n = [0]; orig = env.step
    def step(a):
        n[0] += 1; return orig(a)
    env.step = step
    return n
cfg = DQNConfig(variant="dqn", episodes=E, eps_episodes=E // 3, curriculum_episodes=E // 2, update_every=8, seed=0)
env = make_env("train", curriculum_episodes=cfg.curriculum_episodes); n = counted(env)
t = time.perf_counter(); train_dqn(cfg, env, desc="old"); print(json.dumps({"code": "old", "model": "DQN", "episodes": E, "steps": n[0], "seconds": round(time.perf_counter() - t, 1)}), flush=True)
torch.manual_seed(0); low = QNetwork(2, 4)
cfg = HRLConfig(method="hrl-grg", episodes=E, eps_episodes=E // 3, curriculum_episodes=E // 2, update_every=4, seed=0)
env = make_env("train", curriculum_episodes=cfg.curriculum_episodes); n = counted(env)
t = time.perf_counter(); train_hierarchical(cfg, env, low, desc="old"); print(json.dumps({"code": "old", "model": "HRL-GRG", "episodes": E, "steps": n[0], "seconds": round(time.perf_counter() - t, 1)}), flush=True)
