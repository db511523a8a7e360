"""Section 6.1's recorded episodes, step by step, for notebook 05: the words an attention weighs most
(`attended_words`), how it moves from step to step (`attention_shifts`), an episode as playback records
(`playback_records`) and which route to watch two agents on (`contrast_route`)."""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...agents.vln import VLNAgent, evaluate_routes
from ...envs.vln_batch import VLNBatch
from ...envs.vln_routes import Route
from ...playback import StepRecord, route_records


def attended_words(tokens: Sequence[int], beta: Sequence[float], vocab, top: int = 3) -> list[tuple[str, float]]:
    """The `top` words of an instruction (its token ids, padding included) that an attention beta (one weight per
    token, Eq. 6.3's or 6.5's) weighs most, strongest first, as (word, weight); padding never counts, <eos> does
    (the model may attend to it)."""
    tokens, beta = np.asarray(tokens), np.asarray(beta, dtype=float)
    if tokens.shape != beta.shape or tokens.ndim != 1:
        raise ValueError(f"tokens and beta must be 1-D of the same length; got {tokens.shape} and {beta.shape}")
    if top < 1:
        raise ValueError(f"top must be at least 1; got {top}")
    real = np.flatnonzero(tokens != vocab.pad_id)
    order = real[np.argsort(-beta[real], kind="stable")][:top]
    return [(vocab.tokens[int(tokens[j])], float(beta[j])) for j in order]


ATTENTION_MARGIN = 0.05
"""how far a new most attended word must be ahead of the old one for `attention_shifts` to count a change"""


def attention_shifts(tokens: Sequence[int], betas: np.ndarray, vocab, margin: float = ATTENTION_MARGIN) -> dict:
    """How an episode's word attention beta_t (one row per step, Eq. 6.3's or 6.5's; over the tokens of
    its instruction, padding included) moves from step to step:

    - "top": the most attended word per step (padding never counts) and "top_weight" its weight;
    - "flips": the steps t >= 1 whose most attended word differs from step t - 1's;
    - "changes": those of the flips where the new word's weight exceeds the old word's weight at that
      step by at least `margin` (two near-tied words trading places is not a change of sub-goal);
    - "moved": per step t >= 1, how much beta moved, its total variation 0.5 * sum_j |beta_t,j - beta_t-1,j|
      (0: the same weights, 1: weight on other words entirely).
    """
    tokens, betas = np.asarray(tokens), np.asarray(betas, dtype=float)
    if betas.ndim != 2 or tokens.shape != betas.shape[1:]:
        raise ValueError(f"betas must be (steps, {tokens.shape[0] if tokens.ndim == 1 else '?'}) for tokens "
                         f"{tokens.shape}; got {betas.shape}")
    if margin < 0:
        raise ValueError(f"margin must be >= 0; got {margin}")
    real = tokens != vocab.pad_id
    top = [int(j) for j in np.argmax(np.where(real, betas, -np.inf), axis=1)]
    flips = [t for t in range(1, len(top)) if top[t] != top[t - 1]]
    return {"top": [vocab.tokens[int(tokens[j])] for j in top],
            "top_weight": [float(betas[t, j]) for t, j in enumerate(top)],
            "flips": flips,
            "changes": [t for t in flips if betas[t, top[t]] - betas[t, top[t - 1]] >= margin],
            "moved": [float(v) for v in 0.5 * np.abs(np.diff(betas, axis=0)).sum(1)],
            "margin": margin}


def playback_records(batch: VLNBatch, trace: list[dict], b: int = 0, top_words: int | None = 3
                     ) -> list[StepRecord]:
    """Episode b of a rolled-out batch (`agents.vln.rollout(..., record=True)`: `trace` is its "trace") as playback
    records (`playback.route_records`): the viewpoints visited, start first, and its last viewpoint once more where
    the agent chose STOP, so that the playback shows the stop. With `top_words`, each step's sub-goal is the
    `top_words` instruction words its word attention beta_t weighs most, with their weights
    (`attended_words`: for the hierarchical model, the high level's attentive instruction of Eq. 6.5): at t >= 1
    that of the decision that led into step t, at t = 0 that of the first decision (made at the start), as the
    other chapters' playbacks show their first option."""
    if not 0 <= b < len(batch):
        raise ValueError(f"b must be in [0, {len(batch)}); got {b}")
    steps = [t for t in trace if t["alive"][b]]
    traj = batch.trajectory(b)
    moves = sum(int(t["action"][b]) > 0 for t in steps)
    if moves != len(traj) - 1:
        raise ValueError(f"the trace has {moves} moves of episode {b} and its trajectory {len(traj) - 1}: give the "
                         "trace of the rollout that ran this batch last")
    stopped = bool(steps) and int(steps[-1]["action"][b]) == 0
    if stopped:
        traj = traj + [traj[-1]]
    subgoals = None
    if top_words is not None:
        tokens = batch.instruction[b]
        subgoals = [", ".join(f"'{w}' {p:.2f}" for w, p in attended_words(tokens, t["words"][b], batch.vocab,
                                                                          top_words)) for t in steps]
        subgoals = subgoals[:1] + subgoals if subgoals else [None]  # the start shows the first decision's
    return route_records(batch.graphs[b], batch.routes[b], traj, subgoals=subgoals)


def contrast_route(agents: dict[str, VLNAgent], routes: Sequence[Route], vocab) -> tuple[int, dict[str, list[bool]]]:
    """Which route to watch two agents on (instruction 0 of each, greedy, as `evaluate_routes` tests): the first of
    `routes` where the first agent succeeds and the second does not; else the first where the second succeeds and
    the first does not; else the first both succeed on; else route 0. Returns (that index, {agent name: success per
    route}), so that a notebook can print how typical the pick is."""
    if len(agents) != 2:
        raise ValueError(f"agents: give two named agents, e.g. {{'hierarchical': a, 'follower': b}}; got {len(agents)}")
    if not routes:
        raise ValueError("routes: no route to choose from")
    success = {name: [bool(m["success"]) for m in evaluate_routes(agent, VLNBatch(list(routes), vocab))]
               for name, agent in agents.items()}
    a, b = success.values()
    for rule in (lambda i: a[i] and not b[i], lambda i: b[i] and not a[i], lambda i: a[i] and b[i]):
        found = next((i for i in range(len(routes)) if rule(i)), None)
        if found is not None:
            return found, success
    return 0, success
