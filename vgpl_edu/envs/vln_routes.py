"""Section 6.1's routes: shortest paths between viewpoints of a navigation graph, with instructions.

A route (`Route`) is a shortest path 4-7 hops long (`sample_routes`) with three instructions from
the grammar of `vgpl_edu.language` (R2R has three per route); the extra low-level data of the
section's last paragraph are "approach the <object>" routes (`object_routes`), whose instruction
is one object's name.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..language import instruction_for, object_phrase
from ..world.catalog import CATEGORY_NAMES
from .vln import MAX_HOPS, MIN_HOPS, PANO_HEADINGS, NavGraph


@dataclass(frozen=True)
class Route:
    """One navigation task: a shortest path between viewpoints of a house, with its instructions."""

    house: int  # house seed (`nav_graph(house)`)
    path: tuple[int, ...]  # viewpoint ids, start to goal
    start_heading: int  # 0..11: the agent starts looking at start_heading * 30 degrees
    instructions: tuple[str, ...]
    route_id: str

    @property
    def start(self) -> int:
        return self.path[0]

    @property
    def start_theta(self) -> float:
        """The start heading in radians (world frame)."""
        return self.start_heading * 2 * math.pi / PANO_HEADINGS

    @property
    def goal(self) -> int:
        return self.path[-1]

    def to_dict(self) -> dict:
        return {"route_id": self.route_id, "house": self.house, "path": list(self.path),
                "start_heading": self.start_heading, "instructions": list(self.instructions)}

    @classmethod
    def from_dict(cls, d: dict) -> "Route":
        try:
            return cls(int(d["house"]), tuple(int(v) for v in d["path"]), int(d["start_heading"]),
                       tuple(str(s) for s in d["instructions"]), str(d["route_id"]))
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"malformed route {d!r}: {err}") from None


def check_route(route: Route, graph: NavGraph) -> None:
    """A clear ValueError unless the route's path is a path of the graph and its heading is valid."""
    if not graph.is_path(route.path):
        raise ValueError(f"route {route.route_id}: path {list(route.path)} is not a path of house "
                         f"{route.house}'s navigation graph ({len(graph)} viewpoints)")
    if not 0 <= route.start_heading < PANO_HEADINGS:
        raise ValueError(f"route {route.route_id}: start_heading must lie in 0..{PANO_HEADINGS - 1}; "
                         f"got {route.start_heading}")


def _make_route(graph: NavGraph, house_seed: int, start: int, goal: int, rng: np.random.Generator,
                instructions: int, label: str | None = None) -> Route:
    route = Route(house_seed, tuple(graph.shortest_path(start, goal)), int(rng.integers(PANO_HEADINGS)), (),
                  f"{house_seed}-{start}-{goal}" + (f"-{label}" if label else ""))
    if label is not None:
        return replace(route, instructions=(object_phrase(label),))
    texts = tuple(instruction_for(route, graph, rng) for _ in range(instructions))
    return replace(route, instructions=texts)


def sample_routes(graph: NavGraph, house_seed: int, n: int, rng: np.random.Generator, min_hops: int = MIN_HOPS,
                  max_hops: int = MAX_HOPS, exclude: set[tuple[int, int]] | frozenset = frozenset(),
                  instructions: int = 3) -> list[Route]:
    """n routes with distinct (start, goal) pairs (none in `exclude`), their shortest paths
    min_hops..max_hops edges long, each with `instructions` instructions from the grammar."""
    a, b = np.nonzero((graph.hops >= min_hops) & (graph.hops <= max_hops))
    pairs = [(int(s), int(g)) for s, g in zip(a, b) if (int(s), int(g)) not in exclude]
    if n > len(pairs):
        raise ValueError(f"house {house_seed}: asked for {n} routes, but only {len(pairs)} (start, goal) pairs "
                         f"are {min_hops}-{max_hops} hops apart (after the {len(exclude)} excluded)")
    chosen = rng.permutation(len(pairs))[:n]  # a larger n draws more routes after the same ones
    return [_make_route(graph, house_seed, *pairs[i], rng, instructions) for i in chosen]


def object_routes(graph: NavGraph, house_seed: int, n: int, rng: np.random.Generator,
                  min_hops: int = 2, max_hops: int = 6) -> list[Route]:
    """Section 6.1's extra low-level data: "approach the <object>" routes. The instruction is one
    visible category's name; the goal is the viewpoint whose panorama sees it largest; the start
    one min_hops..max_hops hops away from which it is seen in some view; path = shortest path."""
    best = graph.view_areas[:, :, 3:].max(axis=1)  # (V, categories)
    pairs = []
    for c in np.flatnonzero(best.max(axis=0) > 0):
        goal = int(np.argmax(best[:, c]))
        hops = graph.hops[:, goal]
        starts = np.flatnonzero((best[:, c] > 0) & (hops >= min_hops) & (hops <= max_hops))
        pairs += [(int(s), goal, CATEGORY_NAMES[c]) for s in starts]
    if n > len(pairs):
        raise ValueError(f"house {house_seed}: asked for {n} object routes, only {len(pairs)} exist")
    chosen = rng.permutation(len(pairs))[:n]
    return [_make_route(graph, house_seed, s, g, rng, 1, label) for s, g, label in (pairs[i] for i in chosen)]
