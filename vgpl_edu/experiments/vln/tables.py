"""Table 6.1 (`TABLE_6_1`): the fixed test list, the two rows that learn nothing (the shortest path and a
random walk), a test job per model and per baseline (`test_method`), the rows over the training seeds and
the claims (`VLNTable`)."""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from ...agents.vln import evaluate_routes, summarize
from ...envs import vln_data
from ...envs.vln_batch import VLNBatch
from ...utils import TorchThreads
from ...utils.stats import NOT_SEPARATED, against_learned, against_reference, compare, defined, interval_text, seed_fields
from ...utils.training import training_fields
from ..base import Table, claim
from .models import (CHAPTER, LEARNED, METHODS, METRICS, RATES, SPLITS, TEST_SEED, VLNScale, VLNTrainScale,
                     episode_batch, episodes, method_id, model_entry, model_name, train_missing, trained_agent)


def test_batch(split: str, budget: str) -> VLNBatch:
    """Every (route, instruction) of a split as one batch: the same episodes for every method."""
    return episode_batch(episodes(vln_data.load_dataset(budget)[split]), vln_data.load_vocab(budget))


def random_walk_hops(budget: str) -> int:
    """The random walk's length: the training routes' mean number of hops, rounded."""
    return int(round(np.mean([len(r.path) - 1 for r in vln_data.load_dataset(budget)["train"]])))


def run_baseline(method: str, batch: VLNBatch, hops: int, seed: int = TEST_SEED) -> list[dict]:
    """The shortest path (the expert's actions) or a random walk: `hops` uniformly random moves
    among the real candidates, then STOP."""
    if method not in ("shortest path", "random walk"):
        raise ValueError(f"method must be 'shortest path' or 'random walk'; got {method!r}")
    rng = np.random.default_rng(seed)
    obs, done, t = batch.reset(), np.zeros(len(batch), bool), 0
    while not done.all():
        if method == "shortest path":
            actions = batch.teacher_actions()
        else:
            real = obs["candidate_mask"][:, 1:].sum(1)
            actions = np.where(t < hops, 1 + (rng.random(len(batch)) * real).astype(np.int64), 0)
        obs, done = batch.step(actions)
        t += 1
    return batch.metrics()


@TorchThreads(1)
def test_method(method: str, budget: str, seed: int | None) -> dict[str, dict]:
    """One job of the test: a method (a trained seed's, or a baseline with seed None) on both
    splits. Returns {row split: summarize(metrics) | {"episodes": n}}."""
    out = {}
    for row_split, split in SPLITS.items():
        batch = test_batch(split, budget)
        if method in LEARNED:
            metrics = evaluate_routes(trained_agent(method, budget, seed), batch)
        else:
            metrics = run_baseline(method, batch, random_walk_hops(budget), TEST_SEED + len(out))
        out[row_split] = summarize(metrics) | {"episodes": len(metrics)}
    return out


@dataclass(frozen=True)
class VLNTable(Table):
    """Table 6.1: one model per (learned method, training seed); a test job per model and one per
    baseline (seed None), each on both splits (`test_method`)."""

    CHAPTER = CHAPTER

    def default_seeds(self, budget: str) -> Sequence[int]:
        return VLNTrainScale.at(budget).train_seeds

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        return train_missing(budget, seeds, options)

    def model_entries(self, budget: str, seeds: Sequence[int]) -> Iterable:
        """Every (method, seed) model, looked up in this process: the trainings ran in worker
        processes, and `reproduce --ship` ships the models this process has used."""
        return (model_entry(m, budget, s) for m in LEARNED for s in seeds)

    def test_jobs(self, budget: str, seeds: Sequence[int]) -> list[tuple]:
        baselines = [(m, budget, None) for m in METHODS if m not in LEARNED]
        return baselines + [(m, budget, s) for m in LEARNED for s in seeds]

    test_job = staticmethod(test_method)

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        """Table 6.1's rows (a method x split each, metrics over the training seeds), and the JSON's
        claims (as judged now: `claims` judges any result's rows again), the random walk's length,
        the data's and the training's sizes."""
        rows = []
        for m in METHODS:
            for split in SPLITS:
                if m not in LEARNED:
                    r = results[m, budget, None][split]
                    rows.append({"method": m, "split": split, **{k: round(r[k], 4) for k in METRICS},
                                 "episodes": r["episodes"]})
                    continue
                per = [results[m, budget, s][split] for s in seeds]
                row = {"method": m, "split": split}
                for k in METRICS:  # a success rate's interval floored at its episodes' binomial spread
                    row |= seed_fields(k, [p[k] for p in per], trials=per[0]["episodes"] if k in RATES else None)
                train_seconds = [CHAPTER.model_cache(budget).train_seconds(model_name(m, s)) for s in seeds]
                rows.append(row | {"episodes": per[0]["episodes"], "n_seeds": len(seeds),
                                   "train_seconds": round(float(np.mean(train_seconds)), 1)}
                            | training_fields([model_entry(m, budget, s).extra for s in seeds]))  # did it learn
        data = VLNScale.at(budget)
        return rows, {"claims": self.claims({"rows": rows}), "random_walk_hops": random_walk_hops(budget),
                      "data": asdict(data) | {"folder": f"data/vln/{budget}"},
                      "train": asdict(VLNTrainScale.at(budget))}

    def claims(self, result: Mapping) -> list[dict]:
        """The section's expectation and the checks around it, from the rows' per-seed SR (`compare`, with
        the split's episodes as `trials`), each with its effect and the effect's 95% interval:

        - a method's drop from seen to unseen houses: the same models measured twice, paired by seed;
        - the hierarchical model against the follower (their drops) and against its ablation: different
          trainings, unpaired (Welch; the drops are differences of rates, so no `trials`), each per-seed
          drop itself a paired difference of one model's two splits; the baseline (the
          follower, the ablation) must beat the random walk first (`against_learned`), in the split the
          claim rests on (the follower: val seen, where its drop starts; the ablation: val unseen);
        - a method above the random walk: the random walk is one run without seeds, so the method's
          interval against its value (`stats.against_reference`)."""
        at = {(r["method"], r["split"]): r for r in result["rows"]}
        sr = lambda m, s: at[m, s]["SR_seeds"]  # noqa: E731
        trials = {s: at["random walk", s]["episodes"] for s in SPLITS}
        both = min(trials.values())  # a drop's two rates: the fewer episodes (the wider binomial spread)
        drop = {m: [None if a is None or b is None else a - b for a, b in zip(sr(m, "val seen"), sr(m, "val unseen"))]
                for m in LEARNED}
        floor = {s: at["random walk", s]["SR"] for s in SPLITS}
        learned = {(m, s): against_reference(sr(m, s), floor[s], trials=trials[s]) for m in LEARNED for s in SPLITS}
        t = self.NAME
        less = against_learned(compare(defined(drop["hierarchical"]), defined(drop["follower"]),
                                       higher_is_better=False),
                               learned["follower", "val seen"])
        extra = against_learned(compare(defined(sr("hierarchical", "val unseen")),
                                        defined(sr("hierarchical, no extra data", "val unseen")),
                                        trials=trials["val unseen"]),
                                learned["hierarchical, no extra data", "val unseen"])
        out = [claim(f"{t}/drops_less/hierarchical/follower", t,
                     "the hierarchical model's SR drops less from seen to unseen houses than the follower's",
                     **less.as_dict()),
               claim(f"{t}/extra_data_raises_unseen_sr/hierarchical", t,
                     "the extra low-level data raises the hierarchical model's SR in unseen houses",
                     **extra.as_dict())]
        for m in LEARNED:
            out.append(claim(f"{t}/above_random_walk/{method_id(m)}", t,
                             f"{m}: SR in unseen houses above the random walk's ({floor['val unseen']:.2f})",
                             **learned[m, "val unseen"].as_dict(), random_walk_sr=floor["val unseen"]))
            pairs = [(a, b) for a, b in zip(sr(m, "val seen"), sr(m, "val unseen")) if a is not None and b is not None]
            drops = (compare([a for a, _ in pairs], [b for _, b in pairs], paired=True, trials=both).as_dict()
                     if pairs else {"verdict": NOT_SEPARATED, "effect": None, "effect_ci": None})
            out.append(claim(f"{t}/drops_to_unseen/{method_id(m)}", t, f"{m}: SR drops from seen to unseen houses",
                             **drops))
        return out

    def format(self, result: dict, claims: bool = True) -> str:
        """Table 6.1 as printed: every method's metrics per split with their 95% t intervals over the seeds
        (two seeds: their range), then (with `claims`) the claims judged on its rows."""
        lines = [f"{'method':<28} {'split':<11} " + " ".join(f"{k:>18}" for k in METRICS)]
        for r in result["rows"]:
            cells = [interval_text(r[k], r.get(f"{k}_ci"), seeds=r.get(f"{k}_seeds")) if f"{k}_ci" in r
                     else f"{r[k]:.2f}" for k in METRICS]
            lines.append(f"{r['method']:<28} {r['split']:<11} " + " ".join(f"{c:>18}" for c in cells))
        lines.append("(the dissertation reports no numbers for section 6.1)")
        # each verdict with its effect (the difference of SR) and the effect's interval
        for c in self.claims(result) if claims else ():
            effect = ("" if c.get("effect") is None else
                      f" (effect {interval_text(c['effect'], c['effect_ci'], '{:+.3f}')})")
            lines.append(f"- {c['claim']}: {c['verdict']}{effect}")
        return "\n".join(lines)


TABLE_6_1 = VLNTable(NAME="table6.1", DISSERTATION=(),  # section 6.1 gives no table: its claims are tested
                     DESCRIPTION=("Section 6.1: instruction following in seen and unseen houses: SR, SPL, "
                                  "navigation error and oracle SR of the follower and the hierarchical model, "
                                  "over training seeds"))
