"""Goals Relational Graph (GRG), Section 5.3.2.

A complete weighted digraph over the goals. The weight w_ij measures how likely and how soon
goal j appears while the low level pursues goal i. X_ij takes N + 1 events (N = the low
level's step budget, N^l_max in the dissertation):

    event k, 1 <= k <= N : j first appears after k low-level steps, valued x_k = gamma^(k-1)
    event N + 1          : j does not appear,                        valued x_{N+1} = 0

X_ij ~ Cat(theta_ij), theta_ij ~ Dir(alpha); the posterior after counts c_ij is
Dir(alpha + c_ij), so (Eq. 5.1)

    P(X_ij = x_k | D) = (alpha_k + c_ijk) / sum_k (alpha_k + c_ijk),
    w_ij = E[X_ij | D] = sum_k x_k P(X_ij = x_k | D),     w_ii = 1.

The relation of i to j is the value of the best plan, C(tau*_ij) = max over paths tau from i
to j of prod_m w_{tau_m tau_m+1}. The high level multiplies a candidate sub-goal's input by
C(tau*(sg, g)); the low level stops early when a goal on tau*(sg, g) after sg appears.

Node ids are 0..num_goals-1; a caller may reserve the last one for the "random/explore"
sub-goal (the authors' code uses node 16 of 17).
"""
from __future__ import annotations

import heapq
from collections.abc import Mapping, Sequence

import numpy as np


def _int_id(value, name: str, upper: int, lower: int = 0) -> int:
    """`value` as an int in lower..upper-1, or a ValueError naming `name`."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if not lower <= int(value) < upper:
        raise ValueError(f"{name} must be in {lower}..{upper - 1}, got {value}")
    return int(value)


class GoalsRelationalGraph:
    """The GRG of Section 5.3.2: Dirichlet-categorical edge weights (Eq. 5.1) and max-product plans.

    num_goals: number of nodes (goals, including a "random" node if the caller uses one).
    max_low_steps: N, the low level's step budget; X_ij has N + 1 events.
    gamma: discount in (0, 1]; event k is valued gamma^(k-1).
    prior: Dirichlet concentration alpha, length N + 1; default (0, ..., 0, 1), one pseudo-count
        of "not seen", so every w_ij (i != j) is 0 before anything is recorded.
    """

    def __init__(self, num_goals: int, max_low_steps: int, gamma: float = 0.99,
                 prior: Sequence[float] | None = None):
        if isinstance(num_goals, bool) or not isinstance(num_goals, (int, np.integer)) or num_goals < 1:
            raise ValueError(f"num_goals must be an integer >= 1, got {num_goals!r}")
        if isinstance(max_low_steps, bool) or not isinstance(max_low_steps, (int, np.integer)) or max_low_steps < 1:
            raise ValueError(f"max_low_steps must be an integer >= 1, got {max_low_steps!r}")
        if isinstance(gamma, (bool, np.bool_)) or not isinstance(gamma, (int, float, np.floating, np.integer)) \
                or not 0.0 < float(gamma) <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {gamma!r}")
        self.num_goals, self.max_low_steps, self.gamma = int(num_goals), int(max_low_steps), float(gamma)
        n = self.max_low_steps
        self.prior = self._check_prior(np.r_[np.zeros(n), 1.0] if prior is None else prior)
        # x_k = gamma^(k-1) for k = 1..N, and 0 for "not seen" (index N).
        self.values = np.r_[self.gamma ** np.arange(n), 0.0]
        self._counts = np.zeros((self.num_goals, self.num_goals, n + 1), dtype=np.int64)
        self._invalidate()

    def _check_prior(self, prior) -> np.ndarray:
        alpha = np.asarray(prior, dtype=float)
        if alpha.shape != (self.max_low_steps + 1,):
            raise ValueError(f"prior must have length max_low_steps + 1 = {self.max_low_steps + 1}, "
                             f"got shape {alpha.shape}")
        if not np.all(np.isfinite(alpha)) or np.any(alpha < 0) or alpha.sum() <= 0:
            raise ValueError(f"prior must be finite and non-negative with a positive sum, got {alpha.tolist()}")
        return alpha

    def _invalidate(self) -> None:
        self._weights: np.ndarray | None = None
        self._relations: np.ndarray | None = None

    # ---- update ---------------------------------------------------------------------------
    def record(self, subgoal: int, first_seen: Mapping[int, int]) -> None:
        """Count one low-level run towards `subgoal` (the GRG update of Section 5.3.2).

        first_seen: {goal j: k}, the first low-level step k (1..N) at which j appeared. Every
        other goal j != subgoal counts as event N + 1 (not seen). Nothing is counted for
        j == subgoal (w_ii = 1 by definition), so an entry for the sub-goal itself is ignored.
        """
        i = _int_id(subgoal, "subgoal", self.num_goals)
        seen = np.zeros(self.num_goals, np.int64)  # 0: not seen
        for j, k in first_seen.items():
            j = _int_id(j, "goal id in first_seen", self.num_goals)
            seen[j] = _int_id(k, f"first_seen[{j}] (low-level step)", self.max_low_steps + 1, lower=1)
        self.record_many(np.array([i]), seen[None])

    def record_many(self, subgoals: np.ndarray, first_seen: np.ndarray) -> None:
        """`record` for k runs at once (the options that ended in one step of N envs).

        subgoals: (k,) ints; first_seen: (k, num_goals) ints, the first low-level step (1..N) at
        which each goal appeared in that run, 0 where it did not (event N + 1).
        """
        subgoals, first_seen = np.asarray(subgoals), np.asarray(first_seen)
        k = len(subgoals)
        if first_seen.shape != (k, self.num_goals) or not (
                np.issubdtype(subgoals.dtype, np.integer) and np.issubdtype(first_seen.dtype, np.integer)):
            raise ValueError(f"record_many wants (k,) int subgoals and (k, {self.num_goals}) int first_seen; "
                             f"got {subgoals.shape} {subgoals.dtype} and {first_seen.shape} {first_seen.dtype}")
        if k == 0:
            return
        if subgoals.min() < 0 or subgoals.max() >= self.num_goals or first_seen.min() < 0 \
                or first_seen.max() > self.max_low_steps:
            raise ValueError(f"subgoals must be in 0..{self.num_goals - 1} and first_seen in 0..{self.max_low_steps}")
        events = np.where(first_seen > 0, first_seen - 1, self.max_low_steps)  # 0-based; N = not seen
        rows = np.repeat(subgoals, self.num_goals)
        cols = np.tile(np.arange(self.num_goals), k)
        keep = rows != cols  # nothing is counted for j == subgoal (w_ii = 1)
        np.add.at(self._counts, (rows[keep], cols[keep], events.ravel()[keep]), 1)
        self._invalidate()

    @property
    def counts(self) -> np.ndarray:
        """c_ij, shape (num_goals, num_goals, N + 1); a read-only view."""
        view = self._counts.view()
        view.flags.writeable = False
        return view

    @property
    def runs(self) -> np.ndarray:
        """Number of runs recorded per sub-goal, shape (num_goals,)."""
        per_edge = self._counts.sum(axis=-1)
        np.fill_diagonal(per_edge, 0)
        return per_edge.max(axis=1)

    # ---- weights (Eq. 5.1) ----------------------------------------------------------------
    def posterior(self, i: int, j: int) -> np.ndarray:
        """P(X_ij = x_k | D), k = 1..N+1 (Eq. 5.1). For i == j: all mass on event 1 (w_ii = 1)."""
        i, j = _int_id(i, "i", self.num_goals), _int_id(j, "j", self.num_goals)
        if i == j:
            return np.eye(1, self.max_low_steps + 1).ravel()
        a = self.prior + self._counts[i, j]
        return a / a.sum()

    def weight(self, i: int, j: int) -> float:
        """w_ij = E[X_ij | D] = sum_k x_k P(X_ij = x_k | D); w_ii = 1."""
        return float(self.posterior(i, j) @ self.values)

    def weights(self) -> np.ndarray:
        """All w_ij at once, shape (num_goals, num_goals), diagonal 1."""
        if self._weights is None:
            a = self.prior + self._counts                       # (G, G, N+1)
            w = (a / a.sum(axis=-1, keepdims=True)) @ self.values  # (G, G)
            np.fill_diagonal(w, 1.0)
            self._weights = w
        return self._weights.copy()

    # ---- planning -------------------------------------------------------------------------
    def plan(self, i: int, j: int) -> tuple[list[int], float]:
        """tau*_ij = argmax over paths of prod w, and C(tau*_ij) (GRG planning, Section 5.3.2).

        Dijkstra on edge costs -log w_uv (w in [0, 1], so costs >= 0; w = 0 is no edge). Ties in
        the computed cost go to fewer hops, then to the lexicographically smaller id sequence.
        i == j gives ([i], 1.0). When every path has product 0, the result is ([i, j], 0.0):
        every path is then an argmax, and the direct edge is the one the tie rule picks.
        The value returned is the product of the weights along the returned path.
        """
        i, j = _int_id(i, "i", self.num_goals), _int_id(j, "j", self.num_goals)
        if i == j:
            return [i], 1.0
        w = self.weights()
        with np.errstate(divide="ignore"):
            cost = -np.log(w)                       # inf where w = 0
        best: dict[int, tuple[float, int, tuple[int, ...]]] = {}
        heap = [(0.0, 0, (i,))]                      # (cost, hops, path); path[-1] is the node
        while heap:
            c, hops, path = heapq.heappop(heap)
            u = path[-1]
            if u in best:
                continue
            best[u] = (c, hops, path)
            if u == j:
                break
            for v in np.flatnonzero(np.isfinite(cost[u])):
                v = int(v)
                if v not in best:
                    heapq.heappush(heap, (c + cost[u, v], hops + 1, path + (v,)))
        if j not in best:
            return [i, j], 0.0
        path = list(best[j][2])
        return path, float(np.prod(w[path[:-1], path[1:]]))

    def relations(self) -> np.ndarray:
        """All C(tau*_ij), shape (num_goals, num_goals): the max-product closure of the weights.

        Floyd-Warshall in the (max, x) semiring: after step k, R_ij is the best product over
        paths whose inner nodes are in 0..k. Cached until the next record().
        """
        if self._relations is None:
            r = self.weights()
            for k in range(self.num_goals):
                r = np.maximum(r, r[:, k:k + 1] * r[k:k + 1, :])
            self._relations = r
        return self._relations.copy()

    def strongest_edges(self) -> dict[int, int]:
        """{i: the j != i with the largest w_ij} for every i with a positive outgoing weight
        (lowest j on ties)."""
        w = self.weights()
        np.fill_diagonal(w, -1.0)
        return {i: int(np.argmax(w[i])) for i in range(self.num_goals) if w[i].max() > 0}

    # ---- export, checkpoints ----------------------------------------------------------------
    def to_networkx(self, threshold: float = 0.0):
        """nx.DiGraph on all nodes, with an edge (i, j, weight=w_ij) for each i != j, w_ij > threshold."""
        import networkx as nx

        w = self.weights()
        g = nx.DiGraph()
        g.add_nodes_from(range(self.num_goals))
        g.add_weighted_edges_from((int(a), int(b), float(w[a, b]))
                                  for a, b in zip(*np.nonzero(w > threshold)) if a != b)
        return g

    def state_dict(self) -> dict:
        """Counts, prior, gamma, N as plain Python values (safe for json and for
        torch.load(..., weights_only=True), which refuses numpy arrays)."""
        return {"num_goals": self.num_goals, "max_low_steps": self.max_low_steps, "gamma": self.gamma,
                "prior": self.prior.tolist(), "counts": self._counts.tolist()}

    def load_state_dict(self, state: Mapping) -> None:
        """Restore a state_dict(); num_goals and max_low_steps must match this graph."""
        missing = {"num_goals", "max_low_steps", "gamma", "prior", "counts"} - set(state)
        if missing:
            raise ValueError(f"GRG state_dict is missing {sorted(missing)}")
        for key in ("num_goals", "max_low_steps"):
            if int(state[key]) != getattr(self, key):
                raise ValueError(f"state_dict has {key}={state[key]}, this graph has {getattr(self, key)}")
        gamma = float(state["gamma"])
        if not 0.0 < gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {gamma}")
        prior = self._check_prior(state["prior"])
        counts = np.asarray(state["counts"])
        shape = (self.num_goals, self.num_goals, self.max_low_steps + 1)
        if counts.shape != shape:
            raise ValueError(f"counts must have shape {shape}, got {counts.shape}")
        if counts.size and (np.any(counts < 0) or np.any(counts != np.round(counts))):
            raise ValueError("counts must be non-negative integers")
        self.gamma, self.prior = gamma, prior
        self.values = np.r_[gamma ** np.arange(self.max_low_steps), 0.0]
        self._counts = counts.astype(np.int64)
        self._invalidate()

    @classmethod
    def from_state_dict(cls, state: Mapping) -> "GoalsRelationalGraph":
        """A new graph built from a state_dict()."""
        grg = cls(int(state["num_goals"]), int(state["max_low_steps"]), float(state["gamma"]), state["prior"])
        grg.load_state_dict(state)
        return grg

    def __repr__(self) -> str:
        return (f"GoalsRelationalGraph(num_goals={self.num_goals}, max_low_steps={self.max_low_steps}, "
                f"gamma={self.gamma:g}, runs={int(self.runs.sum())})")
