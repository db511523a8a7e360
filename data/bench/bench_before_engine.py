"""Training throughput of the code at c03f882 (before the engine issue), beside CartPole."""
import json, sys, time
sys.path.insert(0, "/tmp/old")  # a worktree of commit c03f882 (see README.md)
import numpy as np, torch, gymnasium as gym
torch.set_num_threads(1)
from vgpl_edu.bench import steps_per_second
import vgpl_edu.envs


def yardstick():  # as bench.yardstick: CartPole's best of 5 x 10,000 random steps, measured beside each training
    return max(steps_per_second(gym.make("CartPole-v1"), 10_000, seed=k) for k in range(5))


def conv_yardstick():  # as bench.conv_yardstick: calls/s of a (256, 50, 4, 4) -> 100-channel 3x3 convolution
    conv, x = torch.nn.Conv2d(50, 100, 3, padding=1), torch.rand(256, 50, 4, 4, generator=torch.Generator().manual_seed(0))
    best = 0.0
    with torch.no_grad():
        for _ in range(5):
            t = time.perf_counter()
            for _ in range(20):
                conv(x)
            best = max(best, 20 / (time.perf_counter() - t))
    return best


cart, conv = {}, {}
rows = {}
updates = {}  # high-level updates per 1000 env steps
# HRL-GRG on GoalGrid, lesson-like settings of experiments.goal_grid.hierarchical (update_every=4)
from vgpl_edu.agents.dqn import QNetwork, DQNConfig, train_dqn
from vgpl_edu.agents.hrl_grg import HRLConfig, train_hierarchical
from vgpl_edu.experiments.goal_grid import make_env
torch.manual_seed(0)  # the untrained low level of bench.py's rows (the same weights)
low = QNetwork(2, 4)
# warm-up, as bench.py: a short untimed training (the first yardsticks after the imports read ~35% low otherwise)
train_hierarchical(HRLConfig(episodes=16, learning_starts=8), make_env("train", curriculum_episodes=8), QNetwork(2, 4), desc="warm-up")
for method in ("hrl-grg", "h-dqn"):
    cfg = HRLConfig(method=method, episodes=150, eps_episodes=50, curriculum_episodes=75, update_every=4, seed=0)
    env = make_env("train", curriculum_episodes=75)
    steps = [0]
    orig = env.step
    def step(a, orig=orig):
        steps[0] += 1
        return orig(a)
    env.step = step
    cart[method] = yardstick()
    conv[method] = conv_yardstick()
    t = time.perf_counter(); agent, _ = train_hierarchical(cfg, env, low, desc=method); dt = time.perf_counter() - t
    rows[method] = steps[0] / dt
    updates[method] = 1000 * agent.learner.updates / steps[0]
# flat DQN (update_every=8 as flat_dqn)
cfg = DQNConfig(variant="dqn", episodes=100, eps_episodes=33, curriculum_episodes=50, update_every=8, seed=0)
env = make_env("train", curriculum_episodes=50)
steps = [0]; orig = env.step
def step(a):
    steps[0] += 1
    return orig(a)
env.step = step
cart["dqn"] = yardstick()
conv["dqn"] = conv_yardstick()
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
cart["a2c"] = yardstick()
conv["a2c"] = conv_yardstick()
t = time.perf_counter(); train_a2c(cfg, [sc], quiet=True); rows["a2c"] = cfg.total_steps / (time.perf_counter() - t)
rows = {k: round(v, 1) for k, v in rows.items()}
rows["ratios"] = {k: round(v / cart[k], 5) for k, v in rows.items()}
rows["cartpole"] = {k: round(v, 1) for k, v in cart.items()}
rows["conv"] = {k: round(v, 2) for k, v in conv.items()}
rows["x_conv"] = {k: round(rows[k] / conv[k], 3) for k in conv}
rows["updates_per_1000_steps"] = {k: round(v, 2) for k, v in updates.items()}
print(json.dumps(rows, indent=1))
