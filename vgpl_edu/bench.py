"""`python -m vgpl_edu bench`: env steps/s, camera rays/s and training speed beside a yardstick.

Machines are noisy, so every figure is also given as a ratio to gymnasium's CartPole-v1
stepped through `gymnasium.make` in the same run, with the same random actions.

Three parts: the single envs; the batched vector envs at N = 1, 64 and 1024 episodes
(`gymnasium.make_vec`, random actions); and the training env-steps/s of each agent, beside
the same training measured on the code before the engine (`data/bench/before_engine.json`,
as ratios to the CartPole of its own run).
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

from .paths import DATA_DIR

BEFORE = DATA_DIR / "bench" / "before_engine.json"
VECTOR_SIZES = (1, 64, 1024)


def steps_per_second(env: gym.Env, steps: int, seed: int = 0) -> float:
    """Random-action steps per second, resets included."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def yardstick(steps: int = 10_000, repeats: int = 5) -> float:
    """CartPole-v1's random-action steps/s, the best of `repeats` runs: the rate of an
    uncontended core, so that a neighbour's burst during one run does not move every ratio."""
    return max(steps_per_second(gym.make("CartPole-v1"), steps, seed=k) for k in range(repeats))


def conv_yardstick(repeats: int = 5) -> float:
    """Calls/s of a 50 -> 100, 3x3 convolution over a (256, 50, 4, 4) batch on one thread (the
    chapter 5 networks' largest layer), the best of `repeats` runs of 20. The trainings' yardstick:
    their cost is mostly such arithmetic, and it varies with the machine far less than CartPole."""
    import torch

    from .utils import TorchThreads

    conv, x = torch.nn.Conv2d(50, 100, 3, padding=1), torch.rand(256, 50, 4, 4, generator=torch.Generator().manual_seed(0))
    best = 0.0
    with TorchThreads(1), torch.no_grad():
        for _ in range(repeats):
            start = time.perf_counter()
            for _ in range(20):
                conv(x)
            best = max(best, 20 / (time.perf_counter() - start))
    return best


def rays_per_second(house, batch: int, repeats: int) -> float:
    from .world.camera import CameraConfig, Scene, render

    cfg, scene = CameraConfig(), Scene.from_house(house)
    rng = np.random.default_rng(0)
    x = rng.uniform(1.0, house.width - 1.0, batch)
    y = rng.uniform(1.0, house.height - 1.0, batch)
    th = rng.uniform(0, 2 * np.pi, batch)
    render(scene, cfg, x, y, th, 0.0)
    start = time.perf_counter()
    for _ in range(repeats):
        render(scene, cfg, x, y, th, np.zeros(batch))
    return batch * cfg.width * repeats / (time.perf_counter() - start)


def vector_steps_per_second(env: gym.vector.VectorEnv, steps: int, seed: int = 0) -> float:
    """Random-action env-steps per second of a vector env (N episodes per step), autoresets included."""
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).integers(env.single_action_space.n, size=(64, env.num_envs))
    calls = max(20, steps // env.num_envs)
    start = time.perf_counter()
    for k in range(calls):
        env.step(actions[k % 64])
    return calls * env.num_envs / (time.perf_counter() - start)


# ---------------------------------------------------------------- training speed, as before_engine.json measured it
def a2c_training() -> tuple[float, str, dict]:
    """A2C of chapter 2 on one scene with random features (the policy's cost, not the detector's)."""
    from .agents.a2c import A2CConfig, train_a2c
    from .envs.object_search import ObjectSearchEnv
    from .vision.dataset import house_from_key
    from .vision.search_scene import GRID, SearchScene

    house = house_from_key("single_room-11")
    P = len(ObjectSearchEnv(house=house, target="tv", action_set="search8", backend="tabulated",
                            observation=("depth10",)).lattice)
    rng = np.random.default_rng(0)
    scene = SearchScene("single_room-11", house, ("tv",), rng.random((P, 416), dtype=np.float32),
                        rng.random((1, 416), dtype=np.float32), rng.random((1, P), dtype=np.float32),
                        (rng.random((1, P, GRID * GRID)) > 0.8).astype(np.float32),
                        (rng.random((1, P)) * 300).astype(np.float32), np.array([500.0], np.float32), 64 * 48)
    cfg = A2CConfig(total_steps=64_000, seed=0)
    start = time.perf_counter()
    train_a2c(cfg, [scene], quiet=True)
    return cfg.total_steps / (time.perf_counter() - start), f"{cfg.num_envs} envs, n = {cfg.n_steps}", {}


def hierarchical_training(method: str) -> tuple[float, str, dict]:
    """H-DQN / HRL-GRG on GoalGrid: 150 episodes, an update every 4 options (an untrained low level).

    Also reports the share of the time spent in the high-level updates (a Double-DQN step over
    a batch of 64 options and their next candidates): the network's arithmetic, which batching
    the envs does not shorten. Their seconds per env step bound the speed-up any env loop could
    give: before / update time."""
    from .agents.nets import QNetwork
    from .agents.hrl_grg import HierarchicalAgent, HRLConfig, train_hierarchical

    import torch

    cfg = HRLConfig(method=method, episodes=150, eps_episodes=50, curriculum_episodes=75, update_every=4, seed=0)
    torch.manual_seed(0)  # the same untrained low level every run, so the same number of updates
    low = QNetwork(2, 4)
    update, spent = HierarchicalAgent.update, [0.0]

    def timed_update(agent: HierarchicalAgent, rng: np.random.Generator) -> float:
        t = time.perf_counter()
        try:
            return update(agent, rng)
        finally:
            spent[0] += time.perf_counter() - t

    HierarchicalAgent.update = timed_update
    try:
        start = time.perf_counter()
        agent, out = train_hierarchical(cfg, low, desc=method)
        seconds = time.perf_counter() - start
    finally:
        HierarchicalAgent.update = update
    steps = float(out.steps.sum())
    return steps / seconds, f"{cfg.num_envs} envs, update every 4 options", {
        "updates per 1000 env steps": 1000 * agent.learner.updates / steps,
        "share of time in updates": spent[0] / seconds, "env-steps/s of the updates alone": steps / spent[0]}


def dqn_training() -> tuple[float, str, dict]:
    """The flat DQN on GoalGrid: 100 episodes, an update every 8 env steps."""
    from .agents.dqn import DQNConfig, train_dqn

    cfg = DQNConfig(variant="dqn", episodes=100, eps_episodes=33, curriculum_episodes=50, update_every=8, seed=0)
    start = time.perf_counter()
    _, out = train_dqn(cfg, desc="DQN")
    return float(out.steps.sum()) / (time.perf_counter() - start), f"{cfg.num_envs} envs, update every 8 env steps", {}


def hiem_training(variant: str = "HIEM") -> tuple[float, str, dict]:
    """Chapter 3: the proxy's pre-training and then HIEM (or an ablation) on Table 3.1's living room,
    20,000 atomic steps each, one update per vector step of 16 envs; reports HIEM's rate, the
    proxy's in the extras."""
    from .agents.common import TrainConfig
    from .agents.hiem import HIEMConfig, train_hiem
    from .agents.hiem_proxy import train_proxy
    from .experiments.hiem import HOUSE_3_1, search_task

    task = search_task(HOUSE_3_1)
    task.context  # the house's tables: built once, not timed
    train = TrainConfig(steps=20_000, seed=0)
    start = time.perf_counter()
    proxy, _ = train_proxy(task, train, desc="proxy")
    proxy_rate = train.steps / (time.perf_counter() - start)
    start = time.perf_counter()
    train_hiem(task, HIEMConfig(variant=variant, alpha_decay_episodes=40, alpha_delay_episodes=5), train, proxy,
               desc=variant)
    return train.steps / (time.perf_counter() - start), f"{train.num_envs} envs, 1 update per vector step", {
        "proxy pre-training env-steps/s": proxy_rate}


def gaple_training() -> tuple[float, str, dict]:
    """Chapter 4: GAPLE (method c) on setting 1's house, 30,000 steps of 16 envs, an A2C update every
    10 steps; the segmentation + depth network's training and inference images/s in the extras."""
    from .agents.gaple import ApproachConfig, ApproachTables, HouseViews, train_approach
    from .experiments.approach import S1_HOUSE, house_context, setting_tasks
    from .utils import TorchThreads
    from .vision import segdepth

    ctx = house_context(S1_HOUSE)
    cfg = ApproachConfig(total_steps=30_000, seed=0)
    tables = ApproachTables(cfg, [HouseViews(ctx, setting_tasks("s1", "trained", "paper")[0][1])])  # not timed
    start = time.perf_counter()
    train_approach(cfg, tables, quiet=True, desc="GAPLE")
    rate = cfg.total_steps / (time.perf_counter() - start)
    data = segdepth.build_segdepth_data([ctx], per_house=256)
    with TorchThreads(2):
        start = time.perf_counter()
        net, _ = segdepth.train_segdepth(data, segdepth.SegDepthConfig(epochs=1), quiet=True)
        train_rate = len(data) / (time.perf_counter() - start)
        start = time.perf_counter()
        segdepth.predict(net, data.rgb)
        infer_rate = len(data) / (time.perf_counter() - start)
    return rate, f"{cfg.num_envs} envs, an update every {cfg.n_steps} steps", {
        "seg+depth training images/s (2 threads)": train_rate, "seg+depth inference images/s (2 threads)": infer_rate}


def _warm_up() -> None:
    """A short untimed training (as before_engine.json's run): right after the imports, the
    first optimizer imports torch._dynamo and the yardsticks read about a third low."""
    from .agents.nets import QNetwork
    from .agents.hrl_grg import HRLConfig, train_hierarchical

    train_hierarchical(HRLConfig(episodes=16, learning_starts=8, curriculum_episodes=8), QNetwork(2, 4), desc="warm-up")


TRAININGS = {"A2C": a2c_training, "DQN": dqn_training, "H-DQN": lambda: hierarchical_training("h-dqn"),
             "HRL-GRG": lambda: hierarchical_training("hrl-grg"), "HIEM": hiem_training, "GAPLE": gaple_training}


def run(steps: int = 50_000, house_seed: int = 0, training: bool = True) -> list[dict]:
    """Measure everything; returns rows (name, value, unit, ratio to CartPole, and for the
    trainings the ratio before the engine and the speed-up)."""
    from .envs.context import _CACHE, WorldContext
    from .utils import TorchThreads
    from .world.camera import CameraConfig
    from .world.generate import generate_house
    from .world.physics import MotionConfig

    house = generate_house(house_seed)
    rows = []
    cartpole = yardstick()
    rows.append({"name": "CartPole-v1 (gymnasium.make), yardstick: best of 5 x 10,000 steps", "value": cartpole,
                 "unit": "steps/s"})

    _CACHE.clear()
    start = time.perf_counter()
    WorldContext.get(house, "nav6", MotionConfig(), CameraConfig())
    rows.append({"name": "house precompute (lattice + pose table, 4 rooms)", "value": time.perf_counter() - start, "unit": "s"})

    small = ("semantic10", "depth10")
    tab = gym.make("vgpl/ObjectSearch-v0", house=house, backend="tabulated", observation=small)
    rows.append({"name": "ObjectSearch tabulated, semantic10 + depth10", "value": steps_per_second(tab, steps), "unit": "steps/s"})
    full = ("rgb", "semantic", "depth")
    live = gym.make("vgpl/ObjectSearch-v0", house=house, backend="live", observation=full)
    live.unwrapped.ctx.frame_cache.clear()
    rows.append({"name": f"ObjectSearch live, 64-col rgb + semantic + depth, {steps} steps from a cold frame cache",
                 "value": steps_per_second(live, steps), "unit": "steps/s"})
    rows.append({"name": "ObjectSearch live, same, warm frame cache", "value": steps_per_second(live, steps), "unit": "steps/s"})
    nocache = gym.make("vgpl/ObjectSearch-v0", house=house, backend="live", observation=full, cache_frames=False)
    rows.append({"name": "ObjectSearch live, same, no frame cache (a render every step)",
                 "value": steps_per_second(nocache, max(steps // 25, 200)), "unit": "steps/s"})
    grid = gym.make("vgpl/GoalGrid-v0", maps="train")
    rows.append({"name": "GoalGrid (chapter 5), 18 x 7 x 7 window", "value": steps_per_second(grid, steps), "unit": "steps/s"})
    for n in VECTOR_SIZES:
        venv = gym.make_vec("vgpl/ObjectSearch-v0", num_envs=n, house=house, backend="tabulated", observation=small)
        rows.append({"name": f"vector ObjectSearch, N = {n}, semantic10 + depth10", "unit": "env-steps/s",
                     "value": vector_steps_per_second(venv, 4 * steps)})
    for n in VECTOR_SIZES:
        venv = gym.make_vec("vgpl/GoalGrid-v0", num_envs=n, maps="train")
        rows.append({"name": f"vector GoalGrid, N = {n}, 18 x 7 x 7 window", "unit": "env-steps/s",
                     "value": vector_steps_per_second(venv, 4 * steps)})
    rows.append({"name": "camera, one pose per call (64 rays)", "value": rays_per_second(house, 1, 500), "unit": "rays/s"})
    rows.append({"name": "camera, 256 poses per call", "value": rays_per_second(house, 256, 5), "unit": "rays/s"})
    for r in rows:
        r["x CartPole"] = r["value"] / cartpole if r["unit"].endswith("steps/s") else None
    if training:
        before = json.loads(BEFORE.read_text())["x_conv"] if BEFORE.exists() else {}
        with TorchThreads(1):
            _warm_up()
            for name, measure in TRAININGS.items():
                conv = conv_yardstick()  # measured beside each training, as in before_engine.json
                value, how, extra = measure()
                row = {"name": f"training {name} ({how})", "value": value, "unit": "env-steps/s",
                       "x CartPole": value / cartpole, "conv yardstick calls/s": conv, "x conv": value / conv, **extra}
                if name in before:
                    row["x conv before"] = before[name]
                    row["speed-up"] = row["x conv"] / before[name]
                    if "env-steps/s of the updates alone" in extra:  # what a free env loop would reach
                        row["speed-up bound"] = extra["env-steps/s of the updates alone"] / conv / before[name]
                rows.append(row)
    return rows


def format_rows(rows: list[dict]) -> str:
    width = max(len(r["name"]) for r in rows)
    lines = [f"{'measure':<{width}}  {'value':>12}  {'unit':<11}  x CartPole  x conv  before  speed-up",
             "-" * (width + 72)]
    for r in rows:
        ratio = f"{r['x CartPole']:.3g}" if r["x CartPole"] is not None else ""
        conv = f"{r['x conv']:.3g}" if "x conv" in r else ""
        before = f"{r['x conv before']:.3g}" if "x conv before" in r else ""
        speedup = f"{r['speed-up']:.1f}x" if "speed-up" in r else ""
        value = f"{r['value']:,.0f}" if r["value"] >= 100 else f"{r['value']:.2f}"
        lines.append(f"{r['name']:<{width}}  {value:>12}  {r['unit']:<11}  {ratio:>10}  {conv:>6}  {before:>6}  {speedup:>8}")
    for r in rows:
        if "share of time in updates" in r:
            bound = f"; a free env loop would give at most {r['speed-up bound']:.1f}x" if "speed-up bound" in r else ""
            lines.append(f"{r['name']}: {r['updates per 1000 env steps']:.1f} high-level updates per 1000 env steps, "
                         f"{100 * r['share of time in updates']:.0f}% of the time in them{bound}")
    return "\n".join(lines)
