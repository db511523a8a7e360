"""Section 6.1's world: vision-and-language navigation (VLN) in our houses, the R2R stand-in.

R2R (Anderson et al., 2018) gives an agent a natural language instruction and a graph of
viewpoints in a real house; at each viewpoint it sees a 36-view panorama and picks a navigable
neighbour or STOP. Here the same task is built on the generated houses:

* the navigation graph (`NavGraph`): viewpoints every `VIEWPOINT_STRIDE` lattice steps (0.8 m)
  on the robot's reachable positions, edges between 8-neighbour viewpoints that a free path of
  about the straight length joins, geodesic distances along the edges;
* panoramas (Eq. 6.1): 12 headings x 3 pitches rendered with the raycast camera at every
  viewpoint; each view is a feature vector (`view_features`, our stand-in for the ResNet feature:
  the semantic class shares and a depth histogram) joined with its orientation (`orientation`);
* routes (`Route`): shortest paths between viewpoints 4-7 hops apart, with three instructions
  each from the grammar of `vgpl_edu.language` (R2R has three per route), and the extra
  low-level data of the section's last paragraph (`object_routes`: "approach the sofa");
* the splits (train, val seen = new routes in the training houses, val unseen = other houses),
  per budget (`VLNScale`), saved as JSON under data/vln/<budget>/ (`python -m vgpl_edu vln-data`);
* `VLNBatch`: B episodes stepped together, the observations the models of
  `vgpl_edu.agents.vln` read, the teacher's actions and R2R's metrics (SR, OSR, NE, SPL).
"""
from __future__ import annotations

import functools
import json
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import networkx as nx
import numpy as np

from ..budget import Scale, get_budget
from ..language import Vocabulary, instruction_for, object_phrase
from ..utils.io import atomic_write_json
from ..world.camera import CameraConfig, Scene, category_areas, render
from ..world.catalog import CATEGORY_NAMES, NUM_CLASSES
from ..world.generate import generate_house
from ..world.lattice import Lattice
from ..world.layout import House

VIEWPOINT_STRIDE = 4  # lattice steps between viewpoints (4 x 0.2 m = 0.8 m)
STRAIGHT_SLACK = 2  # a straight edge may take a path this many lattice steps longer (a side step)
PANO_HEADINGS = 12  # 30 degrees apart, heading index k looks at k * 30 degrees (counter-clockwise from east)
PANO_PITCHES_DEG = (-30, 0, 30)
NUM_VIEWS = PANO_HEADINGS * len(PANO_PITCHES_DEG)  # 36; view index = pitch_index * 12 + heading_index
LEVEL = PANO_PITCHES_DEG.index(0)
DEPTH_BIN_EDGES = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0)  # metres: 8 bins, the last from 6 m to max_depth
FEATURE_DIM = NUM_CLASSES + len(DEPTH_BIN_EDGES) + 1  # F: class shares + depth histogram
ANGLE_DIM = 4  # (cos theta, sin theta, cos phi, sin phi)
MAX_CANDIDATES = 9  # K: STOP + up to 8 neighbours
SUCCESS_RADIUS = 1.2  # metres, geodesic: one hop, a diagonal (1.13 m) included
MIN_HOPS, MAX_HOPS = 4, 7  # route lengths in hops
MAX_STEPS = 3 * MAX_HOPS + 5  # 26 moves, then an episode ends (R2R agents get about 3x the path)
INSTRUCTION_LEN = 80  # tokens kept per instruction, <eos> included (EnvDrop's 80; ours have at most 63 at paper)
SPLITS = ("train", "val_seen", "val_unseen")
VLN_SEED_BASE = 9000  # training houses 9000, 9001, ...; no other experiment draws these
UNSEEN_OFFSET = 500  # unseen houses 9500, 9501, ...: disjoint from the training ones at every budget
DATA_DIR = Path(__file__).resolve().parents[2] / "data" / "vln"
FORMAT = "vgpl_edu.vln/1"
COMMAND = "python -m vgpl_edu vln-data --budget {budget}"

VIEW_THETA = np.tile(np.arange(PANO_HEADINGS) * (2 * np.pi / PANO_HEADINGS), len(PANO_PITCHES_DEG))  # (36,)
VIEW_PHI = np.repeat(np.radians(PANO_PITCHES_DEG), PANO_HEADINGS)  # (36,)
_NEIGHBOUR_OFFSETS = tuple((di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if (di, dj) != (0, 0))


def nearest_heading(theta) -> np.ndarray:
    """Index 0..11 of the panorama heading nearest direction(s) theta (radians; a tie, e.g. 45
    degrees, goes counter-clockwise: to 60)."""
    return np.floor(np.asarray(theta) / (2 * np.pi / PANO_HEADINGS) + 0.5).astype(np.int64) % PANO_HEADINGS


# ---------------------------------------------------------------------------- the navigation graph
@dataclass(frozen=True, eq=False)  # eq=False: hashed by identity, so caches can key on a graph
class NavGraph:
    """The viewpoints of a house, their navigable edges and geodesic distances."""

    house: House
    xy: np.ndarray  # (V, 2) viewpoint positions, metres
    neighbors: tuple[np.ndarray, ...]  # per viewpoint, its neighbours' ids (ascending)
    distances: np.ndarray  # (V, V) geodesic metres along the edges (np.inf where unreachable)
    next_hop: np.ndarray  # (V, V) the first viewpoint after a on a shortest path a -> b (a at a == b)
    hops: np.ndarray  # (V, V) edges on that shortest path
    room: np.ndarray  # (V,) room type of each viewpoint ("kitchen", ...)

    def __len__(self) -> int:
        return len(self.xy)

    def shortest_path(self, a: int, b: int) -> list[int]:
        """The viewpoints of a shortest path from a to b, both included."""
        self._check(a, "a")
        self._check(b, "b")
        if not np.isfinite(self.distances[a, b]):
            raise ValueError(f"viewpoint {b} is not reachable from {a}")
        path = [int(a)]
        while path[-1] != b:
            path.append(int(self.next_hop[path[-1], b]))
        return path

    def heading(self, a: int, b: int) -> float:
        """Direction of the move a -> b, radians in the world frame (counter-clockwise from east)."""
        d = self.xy[b] - self.xy[a]
        return float(math.atan2(d[1], d[0]))

    def is_path(self, path: Sequence[int]) -> bool:
        """True if consecutive viewpoints of `path` are joined by edges."""
        if len(path) == 0 or any(not 0 <= int(v) < len(self) for v in path):
            return False
        return all(int(b) in self.neighbors[int(a)] for a, b in zip(path, path[1:]))

    def views_towards(self, theta: float, spread: int = 1) -> np.ndarray:
        """Indices of the panorama views (every pitch) within `spread` headings of direction theta."""
        k = int(nearest_heading(theta))
        heads = [(k + d) % PANO_HEADINGS for d in range(-spread, spread + 1)]
        return np.array([p * PANO_HEADINGS + h for p in range(len(PANO_PITCHES_DEG)) for h in heads])

    @property
    def view_areas(self) -> np.ndarray:
        """(V, 36, NUM_CLASSES) int32 pixel area of every class in every panorama view."""
        return _panorama(self)[1]

    def _check(self, v: int, name: str) -> None:
        if not 0 <= int(v) < len(self):
            raise ValueError(f"{name}: viewpoint {v} out of range; the graph has {len(self)} viewpoints")


def _position_graph(lattice: Lattice) -> tuple[np.ndarray, list[list[int]]]:
    """The lattice's distinct positions as grid cells (P, 2) and their move adjacency."""
    step = lattice.motion.step
    cells_of_pose = np.rint(lattice.xy / step - 0.5).astype(np.int64)
    cells, inverse = np.unique(cells_of_pose, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    moves = [i for i, a in enumerate(lattice.actions) if a.startswith("move_")]
    src = np.repeat(inverse, len(moves))
    dst = inverse[lattice.next_pose[:, moves].ravel()]
    adj: list[set[int]] = [set() for _ in range(len(cells))]
    for s, t in zip(src.tolist(), dst.tolist()):
        if s != t:
            adj[s].add(t)
            adj[t].add(s)
    return cells, [sorted(a) for a in adj]


def _bfs_depths(adj: list[list[int]], source: int, limit: int) -> dict[int, int]:
    """Lattice steps from `source` to every position within `limit` steps."""
    depth = {source: 0}
    queue = deque([source])
    while queue:
        u = queue.popleft()
        if depth[u] == limit:
            continue
        for w in adj[u]:
            if w not in depth:
                depth[w] = depth[u] + 1
                queue.append(w)
    return depth


def _viewpoint_edges(cells: np.ndarray, adj: list[list[int]],
                     offset: tuple[int, int]) -> tuple[list[int], list[set[int]]]:
    """Viewpoints on the sub-grid at `offset` (position ids) and their edges (indices into them)."""
    s = VIEWPOINT_STRIDE
    on_grid = np.flatnonzero(((cells[:, 0] - offset[0]) % s == 0) & ((cells[:, 1] - offset[1]) % s == 0))
    vp_of_cell = {(int(cells[p, 0]), int(cells[p, 1])): i for i, p in enumerate(on_grid)}
    edges: list[set[int]] = [set() for _ in on_grid]
    for i, p in enumerate(on_grid):
        depth = _bfs_depths(adj, int(p), 2 * s)
        ci, cj = int(cells[p, 0]), int(cells[p, 1])
        for di, dj in _NEIGHBOUR_OFFSETS:
            j = vp_of_cell.get((ci + s * di, cj + s * dj))
            limit = 2 * s if di and dj else s + STRAIGHT_SLACK  # a diagonal: no longer than the two legs
            if j is not None and depth.get(int(on_grid[j]), limit + 1) <= limit:
                edges[i].add(j)
                edges[j].add(i)
    return on_grid.tolist(), edges


def _largest_component(edges: list[set[int]]) -> list[int]:
    """The viewpoints of the largest connected component (ties: the one with the lowest id)."""
    g = nx.Graph()
    g.add_nodes_from(range(len(edges)))
    g.add_edges_from((i, j) for i, e in enumerate(edges) for j in e)
    return sorted(max(nx.connected_components(g), key=len))


def _all_pairs(xy: np.ndarray, neighbors: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Floyd-Warshall over the edges (Euclidean lengths): distances, next hops and hop counts."""
    V = len(xy)
    dist = np.full((V, V), np.inf)
    nxt = np.full((V, V), -1, dtype=np.int64)
    np.fill_diagonal(dist, 0.0)
    nxt[np.arange(V), np.arange(V)] = np.arange(V)
    for a, nbrs in enumerate(neighbors):
        dist[a, nbrs] = np.linalg.norm(xy[nbrs] - xy[a], axis=1)
        nxt[a, nbrs] = nbrs
    for k in range(V):
        alt = dist[:, k, None] + dist[None, k, :]
        better = alt < dist - 1e-9
        dist = np.where(better, alt, dist)
        nxt = np.where(better, nxt[:, k, None], nxt)
    hops = np.zeros((V, V), dtype=np.int64)
    cur = np.broadcast_to(np.arange(V)[:, None], (V, V)).copy()
    target = np.broadcast_to(np.arange(V)[None, :], (V, V))
    active = (cur != target) & (nxt >= 0)
    while active.any():  # walk every pair's path one hop at a time
        cur = np.where(active, nxt[cur, target], cur)
        hops += active
        active &= cur != target
    return dist, nxt, hops


def build_nav_graph(house: House) -> NavGraph:
    """The navigation graph of a house: of the 16 sub-grid offsets, the one whose largest
    connected component has the most viewpoints (ties: the first), that component only."""
    lattice = Lattice(house, "nav6")
    cells, adj = _position_graph(lattice)
    best: tuple[list[int], list[int], list[set[int]]] | None = None
    for offset in [(i, j) for i in range(VIEWPOINT_STRIDE) for j in range(VIEWPOINT_STRIDE)]:
        positions, edges = _viewpoint_edges(cells, adj, offset)
        keep = _largest_component(edges)
        if best is None or len(keep) > len(best[0]):
            best = (keep, positions, edges)
    keep, positions, edges = best
    new_id = {old: new for new, old in enumerate(keep)}
    step = lattice.motion.step
    xy = (cells[[positions[i] for i in keep]] + 0.5) * step
    neighbors = tuple(np.array(sorted(new_id[j] for j in edges[i]), dtype=np.int64) for i in keep)
    dist, nxt, hops = _all_pairs(xy, neighbors)
    room = np.array([(r.type if (r := house.room_at(x, y)) else "") for x, y in xy])
    for a in (xy, dist, nxt, hops, room, *neighbors):
        a.flags.writeable = False
    return NavGraph(house, xy, neighbors, dist, nxt, hops, room)


@functools.lru_cache(maxsize=64)
def nav_graph(house_seed: int) -> NavGraph:
    """The navigation graph of the generated multi-room house of `house_seed` (cached)."""
    return build_nav_graph(generate_house(int(house_seed)))


# ---------------------------------------------------------------------------- panoramas (Eq. 6.1)
def orientation(theta, phi) -> np.ndarray:
    """Eq. 6.1's orientation feature (..., 4) float32: (cos theta, sin theta, cos phi, sin phi).

    The dissertation prints cos phi twice; we read the 4th entry as sin phi, as EnvDrop's code
    does (its angle feature is sin / cos of heading and elevation)."""
    theta, phi = np.broadcast_arrays(np.asarray(theta, dtype=np.float64), np.asarray(phi, dtype=np.float64))
    return np.stack([np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi)], axis=-1).astype(np.float32)


def view_features(semantic: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """Our stand-in for ResNet(v): per view, the share of the pixels of every semantic class
    (NUM_CLASSES bins) and an 8-bin depth histogram (shares). (N, H, W) x2 -> (N, FEATURE_DIM)."""
    semantic, depth = np.asarray(semantic), np.asarray(depth)
    pixels = semantic.shape[-1] * semantic.shape[-2]
    shares = category_areas(semantic).reshape(-1, NUM_CLASSES) / pixels
    bins = np.digitize(depth.reshape(len(shares), -1), DEPTH_BIN_EDGES)  # (N, H*W) in 0..7
    hist = np.stack([np.bincount(row, minlength=len(DEPTH_BIN_EDGES) + 1) for row in bins]) / pixels
    return np.concatenate([shares, hist], axis=1).astype(np.float32)


@functools.lru_cache(maxsize=64)
def _panorama(graph: NavGraph, camera: CameraConfig = CameraConfig(),
              chunk: int = 96) -> tuple[np.ndarray, np.ndarray]:
    """Render every viewpoint's 36 views: features (V, 36, F) and class areas (V, 36, NUM_CLASSES)."""
    V = len(graph)
    scene = Scene.from_house(graph.house)
    x = np.repeat(graph.xy[:, 0], NUM_VIEWS)
    y = np.repeat(graph.xy[:, 1], NUM_VIEWS)
    theta, phi = np.tile(VIEW_THETA, V), np.tile(VIEW_PHI, V)
    feats = np.zeros((V * NUM_VIEWS, FEATURE_DIM), dtype=np.float32)
    areas = np.zeros((V * NUM_VIEWS, NUM_CLASSES), dtype=np.int32)
    for lo in range(0, V * NUM_VIEWS, chunk):
        sl = slice(lo, min(lo + chunk, V * NUM_VIEWS))
        out = render(scene, camera, x[sl], y[sl], theta[sl], phi[sl], rgb=False)
        feats[sl] = view_features(out["semantic"], out["depth"])
        areas[sl] = category_areas(out["semantic"])
    feats, areas = feats.reshape(V, NUM_VIEWS, FEATURE_DIM), areas.reshape(V, NUM_VIEWS, NUM_CLASSES)
    feats.flags.writeable = areas.flags.writeable = False
    return feats, areas


def panorama(graph: NavGraph) -> np.ndarray:
    """(V, 36, F) float32 view features in the world frame (view = pitch_index * 12 + heading_index);
    rendered on first use, then cached in memory (about a second per house)."""
    return _panorama(graph)[0]


def visible_objects(graph: NavGraph) -> list[dict[str, int]]:
    """Per viewpoint, the categories seen in its panorama with their largest area (pixels) over the 36 views."""
    best = graph.view_areas[:, :, 3:].max(axis=1)  # (V, categories)
    return [{CATEGORY_NAMES[c]: int(row[c]) for c in np.flatnonzero(row)} for row in best]


# ---------------------------------------------------------------------------- routes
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


# ---------------------------------------------------------------------------- splits and the dataset
@dataclass(frozen=True)
class VLNScale(Scale):
    """The VLN dataset's sizes at a budget (R2R: 61 training houses, 11 unseen; 3 instructions a route)."""

    train_houses: int
    """training houses (their routes also make val seen)"""
    unseen_houses: int
    """houses of val unseen, never trained in"""
    train_routes: int
    """training routes per training house"""
    val_seen_routes: int
    """val seen routes per training house: new (start, goal) pairs, none a training route's"""
    val_unseen_routes: int
    """val unseen routes per unseen house"""
    object_routes: int
    """extra "approach the <object>" routes per training house, for the low-level policy"""
    instructions: int = 3
    """instructions per route"""

    BUDGETS = {
        "smoke": {"train_houses": 2, "unseen_houses": 1, "train_routes": 6, "val_seen_routes": 2,
                  "val_unseen_routes": 4, "object_routes": 6},
        "lesson": {"train_houses": 6, "unseen_houses": 2, "train_routes": 40, "val_seen_routes": 8,
                   "val_unseen_routes": 20, "object_routes": 40},
        "paper": {"train_houses": 12, "unseen_houses": 4, "train_routes": 60, "val_seen_routes": 10,
                  "val_unseen_routes": 30, "object_routes": 60},
        "full": {"train_houses": 40, "unseen_houses": 10, "train_routes": 100, "val_seen_routes": 20,
                 "val_unseen_routes": 50, "object_routes": 100},
    }


def _check_split(split: str) -> None:
    if split not in SPLITS:
        raise ValueError(f"split must be one of {', '.join(map(repr, SPLITS))}; got {split!r}")


def split_houses(split: str, budget: str | None = None) -> tuple[int, ...]:
    """House seeds of a split: train and val_seen share the training houses; val_unseen's are others."""
    _check_split(split)
    scale = VLNScale.at(budget)
    if split == "val_unseen":
        return tuple(VLN_SEED_BASE + UNSEEN_OFFSET + i for i in range(scale.unseen_houses))
    return tuple(VLN_SEED_BASE + i for i in range(scale.train_houses))


def _rng(house_seed: int, stream: str) -> np.random.Generator:
    """The generator of one house's routes of one split ("objects": the object routes), independent
    of the budget and of the other houses: a smaller budget's train, val unseen and object routes
    are the first ones of a larger budget's in the same house (val seen's differ: they avoid the
    larger budget's training pairs)."""
    streams = (*SPLITS, "objects")
    return np.random.default_rng([VLN_SEED_BASE, house_seed, streams.index(stream)])


def build_dataset(budget: str | None = None) -> dict[str, list[Route]]:
    """The routes of every split at a budget, the same for the same budget."""
    scale = VLNScale.at(budget)
    data: dict[str, list[Route]] = {s: [] for s in SPLITS}
    for house in split_houses("train", budget):
        g = nav_graph(house)
        train = sample_routes(g, house, scale.train_routes, _rng(house, "train"), instructions=scale.instructions)
        used = {(r.start, r.goal) for r in train}
        data["train"] += train
        data["val_seen"] += sample_routes(g, house, scale.val_seen_routes, _rng(house, "val_seen"), exclude=used,
                                          instructions=scale.instructions)
    for house in split_houses("val_unseen", budget):
        data["val_unseen"] += sample_routes(nav_graph(house), house, scale.val_unseen_routes,
                                            _rng(house, "val_unseen"), instructions=scale.instructions)
    return data


def build_object_routes(budget: str | None = None) -> list[Route]:
    """The extra "approach the <object>" routes of the training houses at a budget."""
    scale = VLNScale.at(budget)
    return [r for h in split_houses("train", budget)
            for r in object_routes(nav_graph(h), h, scale.object_routes, _rng(h, "objects"))]


def build_vocab(data: dict[str, list[Route]], objects: Sequence[Route] = ()) -> Vocabulary:
    """The vocabulary of the training instructions (and the object routes' names: training houses too)."""
    return Vocabulary.build([t for r in [*data["train"], *objects] for t in r.instructions])


def _routes_json(routes: Sequence[Route], budget: str, split: str) -> dict:
    return {"format": FORMAT, "budget": budget, "split": split, "command": COMMAND.format(budget=budget),
            "routes": [r.to_dict() for r in routes]}


def save_dataset(budget: str | None = None, folder: str | Path | None = None) -> dict[str, Path]:
    """Build the dataset at a budget and write it (atomically) as JSON: one file per split,
    objects.json (the extra routes) and vocab.json (train only). Returns the files written."""
    budget = get_budget(budget)
    folder = Path(folder) if folder is not None else DATA_DIR / budget
    data, objects = build_dataset(budget), build_object_routes(budget)
    files = {s: atomic_write_json(folder / f"{s}.json", _routes_json(data[s], budget, s), indent=1) for s in SPLITS}
    files["objects"] = atomic_write_json(folder / "objects.json", _routes_json(objects, budget, "objects"), indent=1)
    vocab = {"format": FORMAT, "budget": budget, "command": COMMAND.format(budget=budget),
             **build_vocab(data, objects).to_dict()}
    files["vocab"] = atomic_write_json(folder / "vocab.json", vocab, indent=1)
    return files


def _read(path: Path, budget: str) -> dict:
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing; regenerate it with `{COMMAND.format(budget=budget)}`")
    d = json.loads(path.read_text())
    if d.get("format") != FORMAT:
        raise ValueError(f"{path}: format {d.get('format')!r}, expected {FORMAT!r}")
    return d


def _folder(budget: str | None, folder) -> tuple[str, Path]:
    budget = get_budget(budget)
    return budget, Path(folder) if folder is not None else DATA_DIR / budget


def load_dataset(budget: str | None = None, folder: str | Path | None = None) -> dict[str, list[Route]]:
    """The saved routes of every split (data/vln/<budget>/ unless `folder`)."""
    budget, folder = _folder(budget, folder)
    return {s: [Route.from_dict(r) for r in _read(folder / f"{s}.json", budget)["routes"]] for s in SPLITS}


def load_object_routes(budget: str | None = None, folder: str | Path | None = None) -> list[Route]:
    budget, folder = _folder(budget, folder)
    return [Route.from_dict(r) for r in _read(folder / "objects.json", budget)["routes"]]


def load_vocab(budget: str | None = None, folder: str | Path | None = None) -> Vocabulary:
    budget, folder = _folder(budget, folder)
    return Vocabulary.from_dict(_read(folder / "vocab.json", budget))


# ---------------------------------------------------------------------------- the batched episodes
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
        if max_steps < 1:
            raise ValueError(f"max_steps must be positive; got {max_steps}")
        index = ([instruction_index] * len(routes) if isinstance(instruction_index, (int, np.integer))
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
