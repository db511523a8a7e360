"""Training throughput of the code at c03f882 (before the engine issue), beside CartPole."""
import json, sys, time
sys.path.insert(0, "/tmp/old")  # a worktree of commit c03f882 (see README.md)
import numpy as np, torch, gymnasium as gym
torch.set_num_threads(1)
from vgpl_edu.bench import steps_per_second
import vgpl_edu.envs
cart = steps_per_second(gym.make("CartPole-v1"), 50_000)
rows = {"cartpole": cart}
# HRL-GRG on GoalGrid, lesson-like settings of experiments.goal_grid.hierarchical (update_every=4)
from vgpl_edu.agents.dqn import QNetwork, DQNConfig, train_dqn
from vgpl_edu.agents.hrl_grg import HRLConfig, train_hierarchical
from vgpl_edu.experiments.goal_grid import make_env
low = QNetwork(2, 4)
for method in ("hrl-grg", "h-dqn"):
    cfg = HRLConfig(method=method, episodes=150, eps_episodes=50, curriculum_episodes=75, update_every=4, seed=0)
    env = make_env("train", curriculum_episodes=75)
    steps = [0]
    orig = env.step
    def step(a, orig=orig):
        steps[0] += 1
        return orig(a)
    env.step = step
    t = time.perf_counter(); train_hierarchical(cfg, env, low, desc=method); dt = time.perf_counter() - t
    rows[method] = steps[0] / dt
# flat DQN (update_every=8 as flat_dqn)
cfg = DQNConfig(variant="dqn", episodes=100, eps_episodes=33, curriculum_episodes=50, update_every=8, seed=0)
env = make_env("train", curriculum_episodes=50)
steps = [0]; orig = env.step
def step(a):
    steps[0] += 1
    return orig(a)
env.step = step
t = time.perf_counter(); train_dqn(cfg, env, desc="dqn"); rows["dqn"] = steps[0] / (time.perf_counter() - t)
# A2C over TableSearch with random features (the policy's cost, not the detector's)
from vgpl_edu.agents.search_tables import SceneTables
from vgpl_edu.agents.a2c import A2CConfig, train_a2c
from vgpl_edu.envs.object_search import ObjectSearchEnv
from vgpl_edu.vision.dataset import house_from_key
env = ObjectSearchEnv(house=house_from_key("single_room-11"), target=("tv",), action_set="search8", backend="tabulated", observation=("depth10",))
ctx, lat = env.ctx, env.lattice
P = len(lat); rng = np.random.default_rng(0)
_, flags, dist = ctx.goals("tv")
level = lat.pitch == env.motion.level_pitch
sc = SceneTables("s", ("tv",), lat.next_pose.astype(np.int64), rng.random((P, 416), dtype=np.float32), rng.random((1, 416), dtype=np.float32),
    rng.random((1, P), dtype=np.float32), (rng.random((1, P, 25)) > 0.8).astype(np.float32), (rng.random((1, P)) * 300).astype(np.float32),
    np.array([500.0], np.float32), flags[None], dist[None].astype(np.int32), (~flags & (dist > 0) & level)[None], 64 * 48)
cfg = A2CConfig(total_steps=64_000, seed=0)
t = time.perf_counter(); train_a2c(cfg, [sc], "smoke"); rows["a2c"] = cfg.total_steps / (time.perf_counter() - t)
rows = {k: round(v, 1) for k, v in rows.items()}
rows["ratios"] = {k: round(v / cart, 5) for k, v in rows.items() if k != "cartpole"}
print(json.dumps(rows, indent=1))
