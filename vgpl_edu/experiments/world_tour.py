"""The Oracle and Random rows of Table 3.1 in our house world (chapter 1's tour).

Object search in one house (seed 0) from random starts, a random searchable target per
episode, 500-step cap, gamma = 0.99, as in section 3.4.2. The dissertation measured these two
rows in a House3D house with 78 targets; ours is a generated four-room house, so the numbers
are close in kind (Oracle SPL 1, Random SPL near 0), not identical.
"""
from __future__ import annotations

import gymnasium as gym

from ..agents.baselines import OraclePolicy, RandomPolicy
from ..budget import pick
from ..evaluation import evaluate

NAME = "table3.1-baselines"
DESCRIPTION = "Oracle and Random object search in house 0 (Table 3.1 rows), SR / AS / MS / SPL / AR"
DISSERTATION = [
    {"method": "Oracle", "SR": 1.00, "AS": 25.63, "MS": 25.63, "SPL": 1.00, "AR": 0.79},
    {"method": "Random", "SR": 0.19, "AS": 188.11, "MS": 7.05, "SPL": 0.03, "AR": 0.08},
]
HOUSE_SEED = 0
EVAL_SEED = 1


def run(budget: str, options=None) -> tuple[list[dict], list[int]]:
    """Evaluate Oracle and Random on the same episodes (episode i: the env seeded EVAL_SEED + i),
    100 at a time in one vector env; returns (rows, seeds). Nothing trains (`options` unused)."""
    episodes = pick(smoke=10, lesson=100, paper=1000, budget=budget)
    env = gym.make_vec("vgpl/ObjectSearch-v0", num_envs=min(episodes, 100), house=HOUSE_SEED, backend="tabulated",
                       observation=("semantic10", "depth10"), max_steps=500)
    rows = []
    for method, policy in (("Oracle", OraclePolicy(env, seed=EVAL_SEED)), ("Random", RandomPolicy.for_env(env, seed=EVAL_SEED))):
        result = evaluate(policy, env, episodes=episodes, seed=EVAL_SEED, method=method, progress=False)
        s = result.summary()
        rows.append({"method": method, **{k: (round(float(s[k]), 4) if s[k] == s[k] else None) for k in ("SR", "AS", "MS", "SPL", "AR")},
                     "episodes": episodes})
    env.close()
    return rows, [HOUSE_SEED, EVAL_SEED]


WATCH_SEED = 3  # the start that notebook 00's panel, its animation and the tour's GIF share


def watch_random_and_oracle(env, seed: int = WATCH_SEED, max_steps: int | None = None) -> dict[str, list]:
    """Random and Oracle from the same start (`env` reset with `seed`), one `playback.StepRecord`
    per step, for `plotting.animate_episode`: {"Random": records, "Oracle": records}. max_steps
    caps each episode (default: the env's own cap)."""
    from ..playback import run_records

    policies = {"Random": RandomPolicy.for_env(env, seed=0), "Oracle": OraclePolicy(env, seed=0)}
    return {name: run_records(env, policy, seed=seed, max_steps=max_steps) for name, policy in policies.items()}
