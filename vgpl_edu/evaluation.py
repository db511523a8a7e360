"""Evaluation of a navigation policy: the metrics and the loop of section 3.4.3.

Over N test episodes, with S_i = 1 if episode i reached its target, p_i its number of
actions and l_i the shortest path length from its start pose:

- SR, success rate: 1/N sum S_i.
- AS, average steps, and MS, average minimal steps: means of p_i and l_i over the successful
  episodes (AS close to MS means short paths).
- SPL, success weighted by path length (Anderson et al. 2018): 1/N sum S_i l_i / max(l_i, p_i).
- AR, average discounted extrinsic reward (Eq. 3.7): 1/N sum S_i gamma^p_i.
- success within k x minimal steps (chapter 4): the fraction with S_i = 1 and p_i <= k l_i.

Each metric takes a non-empty list of `EpisodeRecord`s (a bool success, ints steps and min_steps
>= 0) and names the record and field that is not one (gamma in (0, 1], k > 0).

`evaluate` is the one test loop of the package: it runs a policy on a single env or on a
vector env (`gymnasium.make_vec`, N episodes at once, the policy called on the batch), with
episode i reset with seed `seed + i` either way, so both give the same test episodes.
"""

from __future__ import annotations

import html
import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from vgpl_edu import budget as _budget

from .utils.checks import check_int, check_range
from .envs.records import EpisodeRecord  # one episode's record (in envs, so that agents' own test loops fill it too)

if TYPE_CHECKING:
    import gymnasium as gym


class Policy(Protocol):
    """Maps an observation and the env's info dict to an action; may have ``reset(obs, info)``."""

    def __call__(self, obs: Any, info: dict[str, Any]) -> int: ...




# ---------------------------------------------------------------------------- metrics


def _check(records: Sequence[EpisodeRecord]) -> None:
    """records: a non-empty sequence of EpisodeRecords, each with a bool success (S_i) and ints
    steps (p_i) and min_steps (l_i) >= 0."""
    if isinstance(records, (str, bytes)) or not isinstance(records, Sequence):
        raise TypeError(f"records must be a list of EpisodeRecords, got {type(records).__name__}")
    if len(records) == 0:
        raise ValueError("records must hold at least one EpisodeRecord; got none")
    for i, r in enumerate(records):
        if not isinstance(r, EpisodeRecord):
            raise TypeError(f"records[{i}] must be an EpisodeRecord, got {type(r).__name__}")
        if not isinstance(r.success, (bool, np.bool_)):
            raise TypeError(f"records[{i}].success must be a bool (S_i), got {type(r.success).__name__} {r.success!r}")
        check_int(f"records[{i}].steps", r.steps, 0, what=" (p_i, the actions taken)")
        check_int(f"records[{i}].min_steps", r.min_steps, 0, what=" (l_i, the shortest path length)")


def _check_gamma(gamma: float) -> None:
    check_range("gamma", gamma, 0.0, 1.0, low_open=True, what=" (the discount of AR)")


def _mean(values: list[float]) -> float:
    return sum(values) / len(values) if values else math.nan


def success_rate(records: Sequence[EpisodeRecord]) -> float:
    """SR = 1/N sum S_i."""
    _check(records)
    return _mean([float(r.success) for r in records])


def average_steps(records: Sequence[EpisodeRecord]) -> float:
    """AS: mean number of actions over the successful episodes (nan if none succeeded)."""
    _check(records)
    return _mean([r.steps for r in records if r.success])


def average_minimal_steps(records: Sequence[EpisodeRecord]) -> float:
    """MS: mean shortest path length over the successful episodes (nan if none succeeded)."""
    _check(records)
    return _mean([r.min_steps for r in records if r.success])


def spl(records: Sequence[EpisodeRecord]) -> float:
    """SPL = 1/N sum S_i l_i / max(l_i, p_i) (Anderson et al. 2018); a 0/0 term counts S_i."""
    _check(records)
    terms = []
    for r in records:
        longest = max(r.min_steps, r.steps)
        terms.append(float(r.success) * (r.min_steps / longest if longest > 0 else 1.0))
    return _mean(terms)


def average_discounted_reward(records: Sequence[EpisodeRecord], gamma: float = 0.99) -> float:
    """AR = 1/N sum 1(success_i) gamma^steps_i (Eq. 3.7)."""
    _check(records)
    _check_gamma(gamma)
    return _mean([gamma**r.steps if r.success else 0.0 for r in records])


def success_within(records: Sequence[EpisodeRecord], k: float) -> float:
    """Fraction of episodes that succeed in at most k times their minimal steps (chapter 4)."""
    _check(records)
    check_range("k", k, 0.0, low_open=True, what=" (the multiple of the minimal steps)")
    return _mean([float(r.success and r.steps <= k * r.min_steps) for r in records])


# ---------------------------------------------------------------------------- tables


SHOWCASE_RULES = ("typical success", "typical failure", "best")
"""how a notebook picks the test episode it shows (`representative_episode`)"""


def representative_episode(success: Sequence[bool], spl: Sequence[float], rule: str = "typical success",
                           label: str = "test episodes") -> tuple[int, str]:
    """The index of the episode a notebook shows of a method's fixed test list, and the rule that chose
    it, printed beside the episode (so a showcase is neither the best case sold as typical nor luck):

    - "typical success": of the successful episodes, the one of median SPL (the lower median where
      their number is even; the first in test order among equals);
    - "typical failure": the first failure in test order (a failure's SPL is 0, so no median tells them apart);
    - "best": the success of highest SPL, labelled as the best case.

    success, spl: per episode of the test list, in its order. A rule with no episode to pick (no success,
    no failure) is a ValueError that says so."""
    if rule not in SHOWCASE_RULES:
        raise ValueError(f"rule must be one of {', '.join(map(repr, SHOWCASE_RULES))}; got {rule!r}")
    success = [bool(s) for s in success]
    spl = [float(v) for v in spl]
    if len(success) != len(spl) or not success:
        raise ValueError(f"success and spl must be non-empty and of one length; got {len(success)} and {len(spl)}")
    n = len(success)
    wins = [i for i in range(n) if success[i]]
    if rule == "typical failure":
        fails = [i for i in range(n) if not success[i]]
        if not fails:
            raise ValueError(f"no failure among the {n} {label}: there is no typical failure to show")
        return fails[0], f"typical failure: the first of the {len(fails)} failures among the {n} {label} (in test order)"
    if not wins:
        raise ValueError(f"no success among the {n} {label}: there is no {rule} success to show")
    ranked = sorted(wins, key=lambda i: (spl[i], i))
    if rule == "best":
        i = max(wins, key=lambda i: (spl[i], -i))
        return i, f"best case (not typical): the success of highest SPL ({spl[i]:.2f}) among the {n} {label}"
    i = ranked[(len(ranked) - 1) // 2]
    return i, (f"typical success: the success of median SPL ({spl[i]:.2f}) among the {len(wins)} successes of the "
               f"{n} {label}")


def _format(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, numbers.Real) and not isinstance(value, numbers.Integral):
        return f"{value:.2f}"
    return str(value)


@dataclass(repr=False)
class SummaryTable:
    """Rows of metrics, one per method, shown as text (``print``) or HTML (Jupyter)."""

    rows: list[dict[str, Any]]
    """One dict per method: ``{"method": ..., "SR": ..., ...}``."""
    columns: list[str] | None = None
    """Column order; by default every key of the rows, in order of first appearance."""

    def __post_init__(self) -> None:
        if self.columns is None:
            keys = dict.fromkeys(k for row in self.rows for k in row)
            self.columns = list(keys)

    @classmethod
    def from_results(cls, results: Mapping[str, EvaluationResult]) -> SummaryTable:
        """One row per ``{method name: result}``."""
        rows = [{"method": name, **result.summary()} for name, result in results.items()]
        return cls(rows, columns=["method", "SR", "AS", "MS", "SPL", "AR", "episodes"])

    def with_column(self, name: str, values: Mapping[str, Any]) -> SummaryTable:
        """A copy with column ``name`` filled from ``{method: value}`` (e.g. the dissertation's)."""
        rows = [{**row, name: values.get(row.get("method"))} for row in self.rows]
        return SummaryTable(rows, columns=[*self.columns, name])

    def to_rows(self) -> list[dict[str, Any]]:
        """The rows as plain dicts, in column order."""
        return [{c: row.get(c) for c in self.columns} for row in self.rows]

    def _cells(self) -> list[list[str]]:
        return [[_format(row.get(c)) for c in self.columns] for row in self.rows]

    def __str__(self) -> str:
        cells = [list(self.columns), *self._cells()]
        widths = [max(len(line[j]) for line in cells) for j in range(len(self.columns))]

        def line(values: list[str]) -> str:
            # the first column (method names) left-aligned, numbers right-aligned
            parts = [
                v.ljust(w) if j == 0 else v.rjust(w)
                for j, (v, w) in enumerate(zip(values, widths, strict=True))
            ]
            return "  ".join(parts).rstrip()

        rule = "  ".join("-" * w for w in widths)
        return "\n".join([line(cells[0]), rule, *(line(c) for c in cells[1:])])

    __repr__ = __str__

    def _repr_html_(self) -> str:
        head = "".join(f"<th>{html.escape(c)}</th>" for c in self.columns)
        body = "".join(
            "<tr>" + "".join(f"<td>{html.escape(v)}</td>" for v in cells) + "</tr>"
            for cells in self._cells()
        )
        return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


# ---------------------------------------------------------------------------- evaluation


@dataclass
class EvaluationResult:
    """The records of one evaluation and their summary metrics."""

    records: list[EpisodeRecord]
    """One record per test episode."""
    method: str = ""
    """Name shown in tables."""
    gamma: float = 0.99
    """Discount of the AR metric (Eq. 3.7)."""

    def summary(self) -> dict[str, float | int]:
        """SR, AS, MS, SPL, AR and the number of episodes."""
        return {
            "SR": success_rate(self.records),
            "AS": average_steps(self.records),
            "MS": average_minimal_steps(self.records),
            "SPL": spl(self.records),
            "AR": average_discounted_reward(self.records, self.gamma),
            "episodes": len(self.records),
        }

    def table(self) -> SummaryTable:
        """The summary as a one-row table."""
        return SummaryTable.from_results({self.method: self})


def run_episode(
    policy: Policy, env: gym.Env, episode: int, seed: int, gamma: float, target: str | None,
    options: dict | None = None,
) -> EpisodeRecord:
    """Reset ``env`` with ``seed`` (and ``options``, e.g. a fixed task) and run ``policy`` until
    the episode terminates or truncates."""
    options = dict(options or {})
    if target:
        options["target"] = target
    obs, info = env.reset(seed=seed, options=options or None)
    if callable(getattr(policy, "reset", None)):
        policy.reset(obs, info)  # type: ignore[attr-defined]
    start_info = info
    path = [int(info["pose_id"])]
    steps, total_reward = 0, 0.0
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(policy(obs, info))
        steps += 1
        total_reward += float(reward)
        path.append(int(info["pose_id"]))
    success = bool(terminated and info.get("is_success", False))
    return EpisodeRecord(
        episode=episode,
        seed=seed,
        target=str(start_info.get("target", target or "")),
        success=success,
        steps=steps,
        min_steps=int(start_info["min_steps"]),
        total_reward=total_reward,
        discounted_reward=gamma**steps if success else 0.0,  # Eq. 3.7
        path=path,
    )


def evaluate(
    policy: Policy,
    env: gym.Env,
    episodes: int,
    seed: int,
    gamma: float = 0.99,
    target: str | None = None,
    progress: bool | None = None,
    method: str = "",
    tasks: Sequence[dict] | None = None,
) -> EvaluationResult:
    """Run ``episodes`` test episodes; episode i resets with seed ``seed + i`` (section 3.4.3).

    ``target`` fixes the target category (else the env picks one per episode); ``tasks``, a
    list of reset options (e.g. map, goal and start of chapter 5's fixed test tasks), gives
    episode i the options ``tasks[i % len(tasks)]``; ``progress`` shows a progress bar
    (default: shown unless the budget is smoke).

    ``env`` may be a vector env (``gymnasium.vector.VectorEnv``, e.g. from
    ``gymnasium.make_vec``): then ``policy(obs, info)`` gets the batch and returns one action
    per env, the episodes run ``num_envs`` at a time, and an env whose episode has ended keeps
    stepping (its next episodes are not counted) until every episode of the batch has ended;
    ``info["running"]`` (N,) tells the policy which envs' counted episodes go on, so that it may
    spend nothing on the others (their actions are not counted).
    """
    if not isinstance(episodes, numbers.Integral) or isinstance(episodes, bool) or episodes < 1:
        raise ValueError(f"episodes must be a positive int; got {episodes!r}")
    _check_gamma(gamma)
    disable = _budget.is_quiet() if progress is None else not progress
    if tasks is not None and len(tasks) == 0:
        raise ValueError("tasks must hold at least one set of reset options")
    import gymnasium as gym

    if isinstance(env, gym.vector.VectorEnv):
        records = _evaluate_vector(policy, env, int(episodes), int(seed), gamma, target, tasks, method, disable)
        return EvaluationResult(records, method=method, gamma=gamma)
    episode_ids = range(int(episodes))
    bar = _budget.progress(episode_ids, desc=method or "evaluate", unit="ep", disable=disable)
    records = [run_episode(policy, env, i, int(seed) + i, gamma, target, tasks[i % len(tasks)] if tasks else None)
               for i in bar]
    return EvaluationResult(records, method=method, gamma=gamma)


def _batch_options(options: list[dict]) -> dict[str, list]:
    """Per-episode reset options as a vector env's options: {key: one value per env}."""
    keys = {k for o in options for k in o}
    for k in keys:
        if not all(k in o for o in options):
            raise ValueError(f"tasks: every task of a vector-env evaluation must give the same keys; {k!r} is missing "
                             "from some")
    return {k: [o[k] for o in options] for k in sorted(keys)}


def _evaluate_vector(policy: Policy, env: Any, episodes: int, seed: int, gamma: float, target: str | None,
                     tasks: Sequence[dict] | None, method: str, disable: bool) -> list[EpisodeRecord]:
    """`evaluate` on a vector env: batches of num_envs episodes, each env's first episode counted."""
    import numpy as np

    N = env.num_envs
    records: list[EpisodeRecord] = []
    bar = _budget.progress(None, total=episodes, desc=method or "evaluate", unit="ep", disable=disable)
    for first in range(0, episodes, N):
        ids = list(range(first, first + N))  # envs past `episodes` run too; their episodes are dropped
        options = [dict(tasks[i % len(tasks)]) if tasks else {} for i in ids]
        if target:
            for o in options:
                o["target"] = target
        obs, info = env.reset(seed=[seed + i for i in ids], options=_batch_options(options) or None)
        if callable(getattr(policy, "reset", None)):
            policy.reset(obs, info)  # type: ignore[attr-defined]
        start_target, start_min, house = info["target"].copy(), info["min_steps"].copy(), info.get("house")
        pose_ids = [np.asarray(info["pose_id"]).copy()]
        running = np.ones(N, bool)
        steps, total = np.zeros(N, np.int64), np.zeros(N)
        success = np.zeros(N, bool)
        while running[: episodes - first].any():
            # info["running"]: the envs whose counted episode goes on (a policy may skip the others)
            obs, reward, terminated, truncated, info = env.step(policy(obs, {**info, "running": running.copy()}))
            total += np.where(running, reward, 0.0)
            steps += running
            ended = running & (terminated | truncated)
            last = info.get("final_info", info)  # same-step autoreset: the ended episodes' last info
            pose = np.where(ended, last["pose_id"], info["pose_id"]) if "final_info" in info else info["pose_id"]
            pose_ids.append(np.asarray(pose).copy())
            success |= ended & terminated & np.asarray(last["is_success"], bool)
            running &= ~ended
            bar.update(int(ended[: max(0, episodes - first)].sum()))
        poses = np.stack(pose_ids)  # (T + 1, N)
        for j in range(min(N, episodes - first)):
            records.append(EpisodeRecord(
                episode=first + j, seed=seed + first + j, target=str(start_target[j]), success=bool(success[j]),
                steps=int(steps[j]), min_steps=int(start_min[j]), total_reward=float(total[j]),
                discounted_reward=gamma ** int(steps[j]) if success[j] else 0.0,  # Eq. 3.7
                path=poses[: steps[j] + 1, j].tolist(), house=int(house[j]) if house is not None else 0))
    bar.close()
    return records


def compare(
    policies: Mapping[str, Policy], env: gym.Env, episodes: int, seed: int, **kwargs: Any
) -> SummaryTable:
    """Evaluate each ``{name: policy}`` on the same seeds; one table row per policy."""
    results = {
        name: evaluate(policy, env, episodes, seed, method=name, **kwargs)
        for name, policy in policies.items()
    }
    return SummaryTable.from_results(results)
