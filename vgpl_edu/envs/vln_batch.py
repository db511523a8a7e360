"""Section 6.1's episodes: `VLNBatch`, B VLN episodes on the navigation graphs stepped together.

It gives the observations the models of `vgpl_edu.agents.vln` read (Eq. 6.1's views and
candidates), the teacher's actions and R2R's metrics (SR, OSR, NE, SPL).
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..language import Vocabulary
from .vln import (INSTRUCTION_LEN, LEVEL, MAX_CANDIDATES, MAX_STEPS, PANO_HEADINGS, SUCCESS_RADIUS, VIEW_PHI,
                  VIEW_THETA, NavGraph, nav_graph, nearest_heading, orientation, panorama)
from .observations import check_int, is_int
from .vln_routes import Route, check_route


class VLNBatch:
    """B VLN episodes stepped together (R2R's discrete setting: jump to a neighbouring viewpoint).

    Actions: (B,) int64; 0 = STOP, k >= 1 = move to candidate k (the (k-1)-th neighbour of the
    current viewpoint, `candidate_mask` tells which are real). An episode ends at STOP or after
    `max_steps` moves; a finished episode ignores further actions.

    Observations (dict of numpy arrays):

    * "instruction" (B, L) int64: the chosen instruction's tokens, `<eos>` then `<pad>` = 0;
    * "views" (B, 36, F + 4) float32: every panorama view's feature joined with its orientation
      relative to the agent's heading (Eq. 6.1's f_{t,i});
    * "candidates" (B, K, F + 4) float32, K = 9: index 0 STOP (zeros), then the neighbours, each
      the feature of the level view nearest its direction joined with its relative orientation
      (Eq. 6.1's a_{t,k}), zero padded; "candidate_mask" (B, K) bool, index 0 always True.

    The agent's heading is start_heading * 30 degrees at the start, then the last move's direction.
    Routes of several houses mix freely: their viewpoints are stacked into one table (`_node`), so
    an observation is a few array lookups for the whole batch.
    """

    def __init__(self, routes: Sequence[Route], vocab: Vocabulary, max_len: int = INSTRUCTION_LEN,
                 instruction_index: int | Sequence[int] = 0, max_steps: int = MAX_STEPS) -> None:
        if len(routes) == 0:
            raise ValueError("routes: at least one route is needed")
        max_steps, max_len = check_int("max_steps", max_steps), check_int("max_len", max_len)
        index = ([instruction_index] * len(routes) if is_int(instruction_index)
                 else list(instruction_index))
        if len(index) != len(routes):
            raise ValueError(f"instruction_index: {len(index)} indices for {len(routes)} routes")
        self.routes, self.vocab, self.max_len, self.max_steps = list(routes), vocab, max_len, max_steps
        self.graphs = [nav_graph(r.house) for r in self.routes]
        for r, g, i in zip(self.routes, self.graphs, index):
            check_route(r, g)
            if not 0 <= i < len(r.instructions):
                raise ValueError(f"route {r.route_id}: instruction_index {i} out of range 0..{len(r.instructions) - 1}")
        self.instruction = np.stack([vocab.encode(r.instructions[i], max_len) for r, i in zip(self.routes, index)])
        # every house's viewpoints in one table: node = offset of the house + viewpoint id
        houses = list(dict.fromkeys(r.house for r in self.routes))
        sizes = [len(nav_graph(h)) for h in houses]
        offsets = dict(zip(houses, np.cumsum([0, *sizes[:-1]]).tolist()))
        self._offset = np.array([offsets[r.house] for r in self.routes], dtype=np.int64)
        self._pano = np.concatenate([panorama(nav_graph(h)) for h in houses])  # (nodes, 36, F)
        self._xy = np.concatenate([nav_graph(h).xy for h in houses])  # (nodes, 2)
        tables = [_candidate_table(nav_graph(h)) for h in houses]
        self._count = np.concatenate([c for c, _, _ in tables])  # (nodes,) neighbours per viewpoint
        self._next = np.concatenate([n + offsets[h] for h, (_, n, _) in zip(houses, tables)])  # (nodes, K-1)
        self._direction = np.concatenate([d for _, _, d in tables])  # (nodes, K-1) radians, world frame
        self.reset()

    def __len__(self) -> int:
        return len(self.routes)

    @property
    def viewpoint(self) -> np.ndarray:
        """(B,) each episode's current viewpoint (ids of its house's graph)."""
        return self._node - self._offset

    def reset(self) -> dict[str, np.ndarray]:
        B = len(self)
        self._node = self._offset + np.array([r.start for r in self.routes], dtype=np.int64)
        self.heading = np.array([r.start_theta for r in self.routes])  # (B,) radians, world frame
        self.done = np.zeros(B, dtype=bool)
        self.steps = np.zeros(B, dtype=np.int64)
        self.path_length = np.zeros(B)
        self._trajectories = [[r.start] for r in self.routes]
        return self.observe()

    def observe(self) -> dict[str, np.ndarray]:
        """The observations at the current viewpoints and headings (see the class docstring)."""
        node, heading = self._node, self.heading[:, None]
        feats = self._pano[node]  # (B, 36, F)
        views = np.concatenate([feats, orientation(VIEW_THETA[None] - heading, VIEW_PHI[None])], axis=-1)
        direction = self._direction[node]  # (B, K-1)
        real = np.arange(MAX_CANDIDATES - 1)[None] < self._count[node][:, None]  # (B, K-1)
        nearest = LEVEL * PANO_HEADINGS + nearest_heading(direction)  # the level view facing each neighbour
        moves = np.concatenate([np.take_along_axis(feats, nearest[..., None], axis=1),
                                orientation(direction - heading, 0.0)], axis=-1) * real[..., None]
        stop = np.zeros((len(self), 1, moves.shape[-1]), dtype=np.float32)
        mask = np.concatenate([np.ones((len(self), 1), dtype=bool), real], axis=1)
        return {"instruction": self.instruction.copy(), "views": views,
                "candidates": np.concatenate([stop, moves], axis=1), "candidate_mask": mask}

    def step(self, actions) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Apply (B,) actions (0 = STOP, k = candidate k); returns (observations, done (B,))."""
        actions = np.asarray(actions)
        if actions.shape != (len(self),) or not np.issubdtype(actions.dtype, np.integer):
            raise ValueError(f"actions must be an integer array of shape ({len(self)},); "
                             f"got {actions.dtype} {actions.shape}")
        active = ~self.done
        count = self._count[self._node]
        bad = np.flatnonzero(active & ((actions < 0) | (actions > count)))
        if bad.size:  # checked before any episode moves
            b = int(bad[0])
            raise ValueError(f"episode {b}: action {actions[b]} is not a candidate; allowed 0 (STOP) .. {count[b]}")
        self.done |= active & (actions == 0)
        move = np.flatnonzero(active & (actions > 0))
        k = actions[move] - 1
        self.heading[move] = self._direction[self._node[move], k]
        nxt = self._next[self._node[move], k]
        self.path_length[move] += np.linalg.norm(self._xy[nxt] - self._xy[self._node[move]], axis=1)  # an edge's length
        self._node[move] = nxt
        self.steps[move] += 1
        for b in move:
            self._trajectories[b].append(int(self._node[b] - self._offset[b]))
        self.done |= self.steps >= self.max_steps
        return self.observe(), self.done.copy()

    def teacher_actions(self) -> np.ndarray:
        """(B,) int64: the candidate of the next hop on a shortest path to the goal (0 = STOP at the
        goal, and for finished episodes)."""
        out = np.zeros(len(self), dtype=np.int64)
        for b in np.flatnonzero(~self.done):
            g, v, goal = self.graphs[b], int(self.viewpoint[b]), self.routes[b].goal
            if v != goal:
                out[b] = 1 + int(np.flatnonzero(g.neighbors[v] == g.next_hop[v, goal])[0])
        return out

    def distance_to_goal(self) -> np.ndarray:
        """(B,) geodesic metres from the current viewpoint to the goal (for RL rewards)."""
        return np.array([g.distances[v, r.goal] for g, v, r in zip(self.graphs, self.viewpoint, self.routes)])

    def trajectory(self, b: int) -> list[int]:
        """The viewpoints episode b has visited, its start first."""
        return list(self._trajectories[b])

    def metrics(self) -> list[dict]:
        """R2R's metrics per episode: success (final viewpoint within SUCCESS_RADIUS of the goal,
        geodesic), oracle_success (some visited one was), nav_error (metres), path_length (metres
        walked), shortest (metres), spl (success * shortest / max(path_length, shortest))."""
        rows = []
        for b, (g, r) in enumerate(zip(self.graphs, self.routes)):
            to_goal = g.distances[self._trajectories[b], r.goal]
            shortest = float(g.distances[r.start, r.goal])
            success = float(to_goal[-1] <= SUCCESS_RADIUS)
            walked = float(self.path_length[b])
            rows.append({"route_id": r.route_id, "success": success,
                         "oracle_success": float((to_goal <= SUCCESS_RADIUS).any()),
                         "nav_error": float(to_goal[-1]), "path_length": walked, "shortest": shortest,
                         "spl": success * shortest / max(walked, shortest, 1e-9), "steps": int(self.steps[b])})
        return rows


def _candidate_table(graph: NavGraph) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per viewpoint: its number of neighbours (V,), the neighbours (V, K-1) and their directions
    (V, K-1) radians, zero padded."""
    V, K = len(graph), MAX_CANDIDATES - 1
    count = np.array([len(n) for n in graph.neighbors], dtype=np.int64)
    nbrs = np.zeros((V, K), dtype=np.int64)
    direction = np.zeros((V, K))
    for v, ns in enumerate(graph.neighbors):
        nbrs[v, :len(ns)] = ns
        direction[v, :len(ns)] = [graph.heading(v, int(n)) for n in ns]
    return count, nbrs, direction
