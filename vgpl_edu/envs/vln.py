"""Section 6.1's world: vision-and-language navigation (VLN) in our houses, the R2R stand-in.

R2R (Anderson et al., 2018) gives an agent a natural language instruction and a graph of
viewpoints in a real house; at each viewpoint it sees a 36-view panorama and picks a navigable
neighbour or STOP. Here the same task is built on the generated houses, in four modules:

* this one, the navigation graph (`NavGraph`): viewpoints every `VIEWPOINT_STRIDE` lattice steps
  (0.8 m) on the robot's reachable positions, edges between 8-neighbour viewpoints that a free
  path of about the straight length joins, geodesic distances along the edges; and panoramas
  (Eq. 6.1): 12 headings x 3 pitches rendered with the raycast camera at every viewpoint; each
  view is a feature vector (`view_features`, our stand-in for the ResNet feature: the semantic
  class shares and a depth histogram) joined with its orientation (`orientation`);
* `vln_routes`: routes (`Route`), shortest paths between viewpoints 4-7 hops apart, with three
  instructions each from the grammar of `vgpl_edu.language` (R2R has three per route), and the
  extra low-level data of the section's last paragraph (`object_routes`: "approach the sofa");
* `vln_data`: the splits (train, val seen = new routes in the training houses, val unseen =
  other houses) at explicit sizes (`VLNSizes`; the experiment's `VLNScale` gives them per
  budget), saved as JSON under data/vln/<budget>/ (`python -m vgpl_edu vln-data`);
* `vln_batch`: `VLNBatch`, B episodes stepped together, the observations the models of
  `vgpl_edu.agents.vln` read, the teacher's actions and R2R's metrics (SR, OSR, NE, SPL).
"""
from __future__ import annotations

import functools
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np

from ..world.camera import CameraConfig, Scene, category_areas, render
from ..world.catalog import CATEGORY_NAMES, NUM_CLASSES
from ..world.generate import generate_house
from ..world.lattice import Lattice
from ..world.layout import House
from .observations import check_int, is_int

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
        """Indices of the panorama views (every pitch) within `spread` headings of direction theta
        (`spread` an int in [0, 5]: 6 would count the opposite heading twice)."""
        if not is_int(spread) or not 0 <= spread < PANO_HEADINGS // 2:
            raise ValueError(f"spread must be an int in [0, {PANO_HEADINGS // 2 - 1}] (headings each side); "
                             f"got {spread!r}")
        k = int(nearest_heading(theta))
        heads = [(k + d) % PANO_HEADINGS for d in range(-spread, spread + 1)]
        return np.array([p * PANO_HEADINGS + h for p in range(len(PANO_PITCHES_DEG)) for h in heads])

    @property
    def view_areas(self) -> np.ndarray:
        """(V, 36, NUM_CLASSES) int32 pixel area of every class in every panorama view."""
        return _panorama(self)[1]

    def _check(self, v: int, name: str) -> None:
        if not is_int(v):
            raise ValueError(f"{name} must be a viewpoint id, an int; got {v!r}")
        if not 0 <= v < len(self):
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
    if not isinstance(house, House):
        raise ValueError(f"house must be a House (nav_graph takes a seed); got {type(house).__name__}")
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


def nav_graph(house_seed: int) -> NavGraph:
    """The navigation graph of the generated multi-room house of `house_seed`, an int >= 0 (cached)."""
    return _nav_graph(check_int("house_seed", house_seed, 0))


@functools.lru_cache(maxsize=64)
def _nav_graph(house_seed: int) -> NavGraph:
    return build_nav_graph(generate_house(house_seed))


# ---------------------------------------------------------------------------- panoramas (Eq. 6.1)
def orientation(theta, phi) -> np.ndarray:
    """Eq. 6.1's orientation feature (..., 4) float32: (cos theta, sin theta, cos phi, sin phi).
    theta (heading) and phi (pitch), radians, broadcast against each other by numpy's rules: one
    pitch for every view (a scalar, or (1, V) against (B, V) headings) is meant.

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
