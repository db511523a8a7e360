"""SCENE PRIORS (Yang et al. 2018), chapter 5.4.2's baseline: object relations from an external
corpus, brought into an actor-critic through a graph convolution (Kipf and Welling 2016).

The external corpus is the point of the baseline: Yang et al. read their relations from Visual
Genome, not from the AI2-THOR rooms they test in. Ours therefore never looks at an experiment's
houses. It is counted in `CorpusConfig.rooms` single rooms of the four kinds, drawn by the
generator with its own parameters:
- seeds from `CORPUS_SEED0` on, far from any experiment's house seeds;
- a weaker relation strength (`relation_prob` 0.5 against the experiments' 0.8);
- annotation noise: a share of each room's near pairs dropped, as many random pairs added.

- `CorpusConfig`, `corpus_rooms`, `cooccurrence`, `corpus_graph`: the relation graph. Two categories
  co-occur in a room when they stand within `near` metres of each other. An edge i - j is drawn
  where P(j near | i) or P(i near | j) is at least `threshold`.
- `category_embeddings`: fixed node features, not learned from the task. They are either the SVD
  of the corpus's log co-occurrence (the stand-in for GloVe word vectors) or fixed random vectors.
- `normalized_adjacency` (Kipf and Welling's D^-1/2 (A + I) D^-1/2) and `GCNLayer` (H' = A_hat H W).
- `train_scene_priors`, `scene_priors_policy`: the net trained by chapter 3's A2C on a search task and
  tested on any other (`OnTables` lays a task's channels out over the graph's categories).
- `ScenePriorsNet`: the observation and target through chapter 3's `SearchTrunk`. Alongside it, a
  3-layer GCN over the graph. Each node's input is its category's embedding and that category's
  share of the current view, as Yang et al. feed each node its word vector and the frame's
  classification score. The GCN gives one number per node; a layer reads them; the two branches
  are joined and end in a policy and a value (the actor-critic).
"""
from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from ..utils import seed_everything
from ..world.catalog import CATEGORY_NAMES, ROOM_TYPES
from ..world.generate import generate_house
from ..world.layout import House
from ..utils.checks import check_shape, check_values_in
from .common import NUM_ACTIONS
from .nets import SearchTrunk
from .search import HIDDEN, HISTORY, SIZE, FlatPolicy, train_actor_critic

CORPUS_SEED0 = 900_000  # the corpus rooms' seeds start here: no experiment draws a house this far out
ROOM_KINDS = ROOM_TYPES[:4]  # kitchen, living room, bedroom, bathroom: AI2-THOR's four kinds


@dataclass(frozen=True)
class CorpusConfig:
    """The external corpus: how many rooms, drawn how, and when two categories count as related."""

    rooms: int = 500
    """single rooms, the four kinds in turn"""
    relation_prob: float = 0.5
    """the corpus generator's relation strength (the experiments' houses: `generate_house`'s 0.8)"""
    noise: float = 0.1
    """annotation noise: this share of each room's near pairs dropped, and as many random pairs added"""
    near: float = 1.5
    """metres: two objects closer than this (centre to centre) co-occur"""
    threshold: float = 0.3
    """an edge i - j where P(j near | i) or P(i near | j) is at least this"""
    seed: int = 0
    """draws the corpus (its rooms' seeds and its noise)"""

    def __post_init__(self) -> None:
        if self.rooms < 1:
            raise ValueError(f"rooms must be positive; got {self.rooms}")
        for name in ("relation_prob", "noise", "threshold"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1]; got {getattr(self, name)}")
        if self.near <= 0:
            raise ValueError(f"near must be positive (metres); got {self.near}")

    def seeds(self) -> range:
        """The corpus rooms' house seeds (disjoint from every experiment's)."""
        start = CORPUS_SEED0 + self.seed * 100_000
        return range(start, start + self.rooms)


def corpus_rooms(cfg: CorpusConfig) -> Iterator[House]:
    """The corpus's rooms: `generate_house(seed, "single_room", (kind,), relation_prob)` over its seeds."""
    for i, seed in enumerate(cfg.seeds()):
        yield generate_house(seed, preset="single_room", room_types=(ROOM_KINDS[i % len(ROOM_KINDS)],),
                             relation_prob=cfg.relation_prob)


def near_pairs(house: House, near: float, categories: Sequence[str] = CATEGORY_NAMES) -> set[tuple[int, int]]:
    """The (i, j) category index pairs, i < j, of objects of `house` within `near` metres of each other."""
    index = {c: k for k, c in enumerate(categories)}
    objs = [(index[o.category], o.x, o.y) for o in house.objects if o.category in index]
    pairs = set()
    for a in range(len(objs)):
        for b in range(a + 1, len(objs)):
            (i, xa, ya), (j, xb, yb) = objs[a], objs[b]
            if i != j and np.hypot(xa - xb, ya - yb) < near:
                pairs.add((min(i, j), max(i, j)))
    return pairs


def cooccurrence(rooms, cfg: CorpusConfig, categories: Sequence[str] = CATEGORY_NAMES
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(counts (K,): rooms holding each category, pairs (K, K) symmetric: rooms where i and j stand
    near each other), with the corpus's annotation noise."""
    K = len(categories)
    index = {c: k for k, c in enumerate(categories)}
    counts, pairs = np.zeros(K, np.int64), np.zeros((K, K), np.int64)
    rng = np.random.default_rng([cfg.seed, 5])
    for house in rooms:
        present = sorted({index[o.category] for o in house.objects if o.category in index})
        counts[present] += 1
        found = sorted(near_pairs(house, cfg.near, categories))
        n_noise = int(round(cfg.noise * len(found)))
        if n_noise and len(present) > 1:
            keep = rng.permutation(len(found))[n_noise:]
            found = [found[k] for k in sorted(keep)]
            for _ in range(n_noise):  # a spurious pair among the room's categories
                i, j = rng.choice(present, size=2, replace=False)
                found.append((min(i, j), max(i, j)))
        for i, j in set(found):
            pairs[i, j] += 1
            pairs[j, i] += 1
    return counts, pairs


@dataclass(frozen=True)
class CorpusGraph:
    """The relation graph of the corpus over `categories`."""

    categories: tuple[str, ...]
    counts: np.ndarray = field(repr=False)  # (K,) rooms holding each category
    pairs: np.ndarray = field(repr=False)  # (K, K) rooms where the two stand near each other
    strength: np.ndarray = field(repr=False)  # (K, K) P(j near | i) = pairs[i, j] / counts[i]
    adjacency: np.ndarray = field(repr=False)  # (K, K) 0/1, symmetric, zero diagonal
    config: CorpusConfig

    def edges(self) -> list[tuple[str, str, float]]:
        """(i, j, strength) of each edge, i < j, the larger of the two conditional strengths."""
        K = len(self.categories)
        return [(self.categories[i], self.categories[j], round(float(max(self.strength[i, j], self.strength[j, i])), 3))
                for i in range(K) for j in range(i + 1, K) if self.adjacency[i, j]]


def corpus_graph(cfg: CorpusConfig = CorpusConfig(), categories: Sequence[str] = CATEGORY_NAMES) -> CorpusGraph:
    """Count the corpus and draw its relation graph (a second or two for 500 rooms)."""
    categories = tuple(categories)
    counts, pairs = cooccurrence(corpus_rooms(cfg), cfg, categories)
    strength = pairs / np.maximum(counts, 1)[:, None]
    adjacency = ((strength >= cfg.threshold) | (strength.T >= cfg.threshold)).astype(np.float32)
    np.fill_diagonal(adjacency, 0.0)
    return CorpusGraph(categories, counts, pairs, strength, adjacency, cfg)


def category_embeddings(graph: CorpusGraph, dim: int = 16, kind: str = "svd", seed: int = 0) -> np.ndarray:
    """(K, dim) float32 fixed node features, unit rows: "svd", the top singular vectors of the
    corpus's log(1 + co-occurrence) scaled by their singular values (related categories get similar
    vectors, as word vectors do; a category the corpus never saw keeps a random one, as an
    out-of-vocabulary word would), or "random", fixed Gaussian vectors (`seed`)."""
    K = len(graph.categories)
    if kind not in ("svd", "random"):
        raise ValueError(f"kind must be 'svd' or 'random'; got {kind!r}")
    if not 1 <= dim <= K:
        raise ValueError(f"dim must lie in [1, {K}] (the categories); got {dim}")
    vectors = np.random.default_rng(seed).standard_normal((K, dim))
    if kind == "svd":  # a category the corpus never saw keeps its random vector (out of vocabulary)
        co = np.log1p(graph.pairs + np.diag(graph.counts)).astype(np.float64)
        u, s, _ = np.linalg.svd(co)
        seen = graph.counts > 0
        vectors[seen] = (u[:, :dim] * s[:dim])[seen]
    norms = np.linalg.norm(vectors, axis=1, keepdims=True)
    return (vectors / np.where(norms > 0, norms, 1.0)).astype(np.float32)


def normalized_adjacency(adjacency) -> torch.Tensor:
    """Kipf and Welling's renormalised adjacency A_hat = D^-1/2 (A + I) D^-1/2, D the degrees of A + I.
    adjacency: a square (K, K) matrix of edge weights >= 0 (0/1 for a plain graph); returns (K, K) float32."""
    a = torch.as_tensor(np.asarray(adjacency, dtype=np.float32))
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ValueError(f"adjacency must be a square matrix; got shape {tuple(a.shape)}")
    check_values_in("adjacency", a, 0.0, float("inf"), " (edge weights: D^-1/2 needs positive degrees)")
    a = a + torch.eye(a.shape[0])
    d = a.sum(dim=1).rsqrt()
    return d[:, None] * a * d[None, :]


class GCNLayer(nn.Module):
    """One graph convolution: H' = A_hat H W (+ b), for node features H (B, K, F_in) -> (B, K, F_out)."""

    def __init__(self, a_hat: torch.Tensor, n_in: int, n_out: int) -> None:
        super().__init__()
        self.register_buffer("a_hat", a_hat)
        self.linear = nn.Linear(n_in, n_out)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        """h (B, K, F_in) -> (B, K, F_out)."""
        check_shape("h", h, (None, self.a_hat.shape[0], self.linear.in_features), numpy=False)
        return torch.einsum("ij,bjf->bif", self.a_hat, self.linear(h))


class ScenePriorsNet(nn.Module):
    """Yang et al.'s actor-critic with scene priors, at our size.

    Inputs: `semantic` (B, H, K, S, S), one channel per graph category, oldest frame first;
    `depth` (B, H, S, S); `target` (B, K), the target's one-hot over the graph's categories. The
    target enters as its fixed embedding, so an unseen goal arrives as a vector near its related
    categories', not as an untrained one-hot column. Outputs: (policy logits (B, A), value (B,)).
    """

    def __init__(self, graph: CorpusGraph, embeddings: np.ndarray, n_actions: int, history: int = HISTORY,
                 size: int = SIZE, hidden: int = HIDDEN, gcn: tuple[int, ...] = (32, 32)) -> None:
        super().__init__()
        K, E = embeddings.shape
        if K != len(graph.categories):
            raise ValueError(f"embeddings have {K} rows; the graph has {len(graph.categories)} categories")
        self.categories = tuple(graph.categories)  # the nodes, in the order of the inputs' channels
        self.register_buffer("embeddings", torch.from_numpy(np.ascontiguousarray(embeddings)))  # fixed: no grad
        a_hat = normalized_adjacency(graph.adjacency)
        dims = (E + 1, *gcn, 1)  # each node: its embedding and its share of the view -> ... -> one number
        self.gcn = nn.ModuleList(GCNLayer(a_hat, a, b) for a, b in zip(dims[:-1], dims[1:]))
        self.trunk = SearchTrunk(K, E, history, size, hidden)  # observation + the target's embedding
        self.graph_fc = nn.Sequential(nn.Linear(K, hidden), nn.ReLU())
        self.joint = nn.Sequential(nn.Linear(2 * hidden, hidden), nn.ReLU())
        self.policy = nn.Linear(hidden, n_actions)
        self.value = nn.Linear(hidden, 1)

    def node_features(self, semantic: torch.Tensor) -> torch.Tensor:
        """(B, K, E + 1): each category's embedding and its share of the current (last) view."""
        seen = semantic[:, -1].mean(dim=(-2, -1))  # (B, K)
        emb = self.embeddings.expand(len(semantic), -1, -1)
        return torch.cat([emb, seen[..., None]], dim=-1)

    def graph_scores(self, semantic: torch.Tensor) -> torch.Tensor:
        """(B, K): the GCN's one number per category."""
        h = self.node_features(semantic)
        for k, layer in enumerate(self.gcn):
            h = layer(h)
            if k < len(self.gcn) - 1:
                h = torch.relu(h)
        return h[..., 0]

    def forward(self, semantic: torch.Tensor, depth: torch.Tensor, target: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor]:
        x = self.trunk(semantic, depth, target @ self.embeddings)
        g = self.graph_fc(self.graph_scores(semantic))
        h = self.joint(torch.cat([x, g], dim=1))
        return self.policy(h), self.value(h)[:, 0]


# ---------------------------------------------------------------- training and acting on a search task
class OnTables(nn.Module):
    """A network on a search task's tables: the tables' channels (the categories of the task's houses)
    laid out over a fixed list of categories, `layout` (a `ScenePriorsNet`'s graph nodes by default;
    the catalog for chapter 3's `FlatNet`), zeros for the others, before the net sees them. The
    weights belong to the layout's categories, so the same net serves houses it never trained in."""

    def __init__(self, net: nn.Module, categories: Sequence[str], layout: Sequence[str] | None = None) -> None:
        super().__init__()
        self.layout = tuple(net.categories if layout is None else layout)
        missing = [c for c in categories if c not in self.layout]
        if missing:
            raise ValueError(f"the graph has no node for {missing}; it covers {len(self.layout)} categories")
        self.net = net
        self.register_buffer("index", torch.tensor([self.layout.index(c) for c in categories], dtype=torch.int64))

    @property
    def value(self) -> nn.Linear | None:
        return self.net.value  # None: a Q network (DQN); else an actor-critic (`search.FlatPolicy` samples it)

    def forward(self, semantic: torch.Tensor, depth: torch.Tensor, target: torch.Tensor):
        B, H, _, S, _ = semantic.shape
        full = semantic.new_zeros(B, H, len(self.layout), S, S)
        full[:, :, self.index] = semantic
        return self.net(full, depth, target)


def train_scene_priors(task, train, graph: CorpusGraph, embeddings: np.ndarray, desc: str = "SCENE PRIORS",
                       entropy_weight: float = 0.01, curriculum_episodes: int | None = None):
    """SCENE PRIORS trained by chapter 3's A2C (`search.train_actor_critic`, the loop the flat A2C
    baseline trains with: n-step returns and loss of chapter 2, the A3C stand-in) on a search task,
    with section 5.4.1's curriculum over `curriculum_episodes` episodes where given; returns
    ({"net": the ScenePriorsNet}, the training record)."""
    if tuple(graph.categories) != tuple(CATEGORY_NAMES):
        raise ValueError("the graph must cover the catalog's categories: the target arrives as the catalog one-hot")
    seed_everything(train.seed)
    net = ScenePriorsNet(graph, embeddings, NUM_ACTIONS, size=task.size)
    wrapped = OnTables(net, task.tables.categories)
    _, record = train_actor_critic(task, train, lambda num_targets: wrapped, entropy_weight=entropy_weight, desc=desc,
                                   curriculum_episodes=curriculum_episodes)
    return {"net": net}, record


def scene_priors_policy(task, net: ScenePriorsNet, seed: int = 0) -> FlatPolicy:
    """A trained SCENE PRIORS net as a test policy on any search task of the catalog (`evaluate`)."""
    return FlatPolicy(task, OnTables(net, task.tables.categories).eval(), seed=seed)
