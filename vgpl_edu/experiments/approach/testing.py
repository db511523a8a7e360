"""What chapter 4's tables measure: a method's model of a training seed on a condition's fixed
test list (success within 1x, 3x and 5x the minimal steps, the average and minimal steps; kept on
disk so that the tables share one run), and Figure 4.8's feature distances."""
from __future__ import annotations

import numpy as np

from ...agents import gaple
from ...agents.baselines import RandomPolicy
from ...agents.gaple import ApproachPolicy
from ...evaluation import (EpisodeRecord, average_minimal_steps, average_steps, evaluate, success_rate,
                           success_within)
from ...utils import TorchThreads
from ...utils.validity import source_hash
from .models import model_id, segdepth_entry
from .policies import approach_config, cache_key, model_entry, trained_net
from .tasks import (CHAPTER, DOMAINS, KS, MOTION, TEST_SEED, ApproachScale, domain_of, setting_tasks, test_tasks,
                    textured)
from .views import house_views, tables_for

TEST_MODULES = ("vgpl_edu.evaluation", "vgpl_edu.agents.gaple")
"""what scores a model on its test list (with the model's identity, the test cache's key)"""


def metrics(records) -> dict:
    out = {f"within_{k}x": success_within(records, k) for k in KS}
    return out | {"SR": success_rate(records), "AS": average_steps(records), "MS": average_minimal_steps(records)}


def _test_key(method: str, setting: str, condition: str, domain: str, budget: str, seed: int) -> dict:
    """What a test's metrics depend on: the model (its config and identity, `model_id`), the
    network whose predictions it sees, the test list and the source that scores it (and, in
    another domain, the source that shifts its views)."""
    model = None if method == "a" else {"config": cache_key(method, setting, budget, seed)[1],
                                        **model_id(model_entry(method, setting, budget, seed))}
    needs = method != "a" and approach_config(method, setting, budget, seed).needs_prediction
    return {"model": model, "segdepth": model_id(segdepth_entry(budget)) if needs else None,
            "tasks": [[h, list(t)] for h, t in setting_tasks(setting, condition, budget)], "domain": domain,
            "tests": ApproachScale.at(budget).tests, "cap": ApproachScale.at(budget).test_cap, "seed": seed, "method": method,
            "test_code": source_hash(TEST_MODULES if domain == "rendered"
                                     else (*TEST_MODULES, "vgpl_edu.world.sensor", textured.__module__))}


@TorchThreads(1)
def test_method(method: str, setting: str, condition: str, budget: str, seed: int, domain: str = "rendered") -> dict:
    """A method's model of a training seed on a condition's fixed test list; the metrics are kept
    beside the models (keyed by the model, the tasks and the test code) so the tables share one run."""
    return CHAPTER.cached_json(f"{budget}/tests", f"{setting}-{condition}-{method}-{domain}-seed{seed}",
                               _test_key(method, setting, condition, domain, budget, seed),
                               lambda: metrics(run_tests(method, setting, condition, budget, seed, domain)[1]))


@TorchThreads(1)
def run_tests(method: str, setting: str, condition: str, budget: str, seed: int, domain: str = "rendered",
              houses: int | None = None, per_target: int | None = None) -> tuple[list[dict], list[EpisodeRecord]]:
    """A method's model of a training seed on a condition's fixed test list, not cached: the tests
    (`test_tasks`: house index, target, start pose) and `evaluate`'s records, one per test, their
    pose ids (`EpisodeRecord.path`) included. `test_method` scores the whole list; `houses` keeps
    the condition's first houses and `per_target` the first starts of each (house, target) of that
    list (e.g. to watch a few episodes: `playback.episode_steps`)."""
    tasks = setting_tasks(setting, condition, budget)[:houses]
    tests = test_tasks(tasks, ApproachScale.at(budget).tests, domain_of(domain)[1])
    if per_target is not None:
        if per_target < 1:
            raise ValueError(f"per_target must be a positive int; got {per_target!r}")
        n = ApproachScale.at(budget).tests  # test_tasks lists n starts per (house, target), in blocks
        tests = [t for i, t in enumerate(tests) if i % n < per_target]
    cfg = approach_config(method if method != "a" else "c", setting, budget, seed)
    tables = tables_for(cfg, tasks, budget, domain)
    env = tables.env(len(tests), max_steps=ApproachScale.at(budget).test_cap, motion=MOTION[DOMAINS[domain][1]])
    policy = RandomPolicy(gaple.NUM_ACTIONS, seed=seed) if method == "a" else ApproachPolicy(
        tables, trained_net(method, setting, budget, seed), seed=seed)
    result = evaluate(policy, env, episodes=len(tests), seed=seed, tasks=tests, method=method, progress=False)
    env.close()
    return tests, result.records


# ---------------------------------------------------------------- Figure 4.8
def feature_distances(seed: int, budget: str, pairs: int, max_steps: int = 20) -> dict:
    """Mean L1 distance between normalised features of same-heading pose pairs, by their Manhattan
    distance in steps (1..max_steps): "depth" (the 10 x 10 depth / 10 m) and "pixel" (the trunk's
    features, each dimension scaled to [0, 1] over the house's poses), both divided by their length."""
    ctx, _, features = house_views(seed, budget, (False, True))
    lat = ctx.lattice
    level = np.flatnonzero(lat.pitch == lat.motion.level_pitch)
    depth = ctx.image_table("depth10")[level].reshape(len(level), -1) / ctx.camera.max_depth
    pixel = features[level]
    pixel = (pixel - pixel.min(0)) / np.maximum(pixel.max(0) - pixel.min(0), 1e-6)
    cells = np.rint(lat.xy[level] / lat.motion.step).astype(np.int64)
    heading = lat.heading[level]
    rng = np.random.default_rng([TEST_SEED, seed])
    out = {"distance_steps": list(range(1, max_steps + 1)), "depth": [], "pixel": [], "pairs": []}
    for d in out["distance_steps"]:
        a = rng.integers(len(level), size=pairs * 20)
        b = rng.integers(len(level), size=pairs * 20)
        ok = (heading[a] == heading[b]) & (np.abs(cells[a] - cells[b]).sum(1) == d)
        a, b = a[ok][:pairs], b[ok][:pairs]
        out["pairs"].append(int(a.size))
        for name, f in (("depth", depth), ("pixel", pixel)):
            out[name].append(round(float(np.abs(f[a] - f[b]).mean()), 5) if a.size else None)
    return out


def growth(curve: list, near: int = 1, far: int = 9) -> float:
    """Relative growth of a distance curve from `near` to `far` steps: (f(far) - f(near)) / f(near)."""
    return (curve[far - 1] - curve[near - 1]) / curve[near - 1]
