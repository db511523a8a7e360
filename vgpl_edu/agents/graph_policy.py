"""Acting on the demonstration precedence graph (section 6.2), and the replay baseline.

High level: at each decision the robot perceives every object's state (the object-state module
on a crop of its current camera frame) and picks a *ready* node of the precedence graph: a node
whose precondition (o, s) is the perceived state of o and whose graph predecessors are done
(with an object in hand, only that object's nodes). Low level: the primitive's controller
(vgpl_edu.demos.primitives.perform), which works for any object, aimed where the robot's camera
frame puts the object (`locate_objects`: colour masks -> blob centre -> table point) and where
the node's consequence puts it ("in bowl" -> the bowl). A node is done while its object is seen
in the node's consequence or a later state of that object. The ablation
`GraphPolicyConfig(positions="true")` aims at the simulator's positions instead.

Baseline: replay one demonstration's action sequence and positions step by step, the points
taken relative to the arm, as a robot copying the demonstrator's motions would. On the
demonstrated table with the demonstrator's hand it does the task; move the objects or mount
the arm on the other side and it acts on empty table.
"""
from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..demos.demonstrator import Video
from ..demos.perception import Perception, crop, locate_objects
from ..demos.primitives import CARRY, ROBOT, approach, contact_point, destination, perform
from ..demos.tabletop import Tabletop, support_of

TIE_BREAKS = ("demo order", "random")
POSITIONS = ("perceived", "true")
PARK = np.array([0.0, 0.1])  # where the arm waits while the robot looks: off the table, out of view
VOTES = 3  # camera frames the state module reads at each decision


@dataclass
class GraphPolicyConfig:
    """Settings of the graph-driven two-level policy."""

    tie_break: str = "demo order"  # among ready nodes: the earliest on average in the demos, or "random"
    max_primitives: int = 30  # primitives tried before giving up
    max_tries: int = 3  # attempts at one node before the high level stops choosing it
    noise: float = 4.0  # pixel noise of the robot's camera frames
    positions: str = "perceived"  # controllers aim where the camera frame puts objects, or "true" ones (ablation)


@dataclass
class EpisodeResult:
    """One attempt at a task: success (goal reached in the true order), goal, violations, what was
    done, and how far each aim was off: (object, distance in metres from the position a controller
    aimed at to the object's true one) for every object aimed at (0 with true positions)."""

    success: bool
    goal: bool
    violations: int
    primitives: int
    done: list[str]
    frames: list[np.ndarray] = field(default_factory=list)
    aims: list[tuple[str, float]] = field(default_factory=list)


def perceived_states(world: Tabletop, perception: Perception | None, frames: list[np.ndarray],
                     positions: dict[str, np.ndarray]) -> dict[str, str]:
    """The state of every object the robot has a position for, as it sees it (ground truth
    without a perception module).

    The state module scores a crop around each object's position in each camera frame; the
    scores are summed over frames, and the gripper's own sense of what it holds rules "in hand"
    in for the held object and out for every other one.
    """
    objects = [o for o in world.task.objects if o in positions]
    if perception is None:
        return {o: world.state[o] for o in objects}
    if not objects:
        return {}
    crops = np.stack([crop(f, positions[o]) for f in frames for o in objects])
    scores = perception.state_scores(crops).reshape(len(frames), len(objects), -1).sum(0)
    if "in hand" in perception.states:
        k = perception.states.index("in hand")
        for i, o in enumerate(objects):
            scores[i, k] = np.inf if o == world.held else -np.inf
    return {o: perception.states[int(i)] for o, i in zip(objects, scores.argmax(-1))}


class GraphPolicy:
    """The two-level policy: precedence graph + perceived states above, primitive controllers below."""

    def __init__(self, graph: nx.DiGraph, perception: Perception | None = None,
                 config: GraphPolicyConfig | None = None) -> None:
        self.graph, self.perception = graph, perception
        self.config = config or GraphPolicyConfig()
        if self.config.tie_break not in TIE_BREAKS:
            raise ValueError(f"tie_break must be one of {TIE_BREAKS}; got {self.config.tie_break!r}")
        if self.config.positions not in POSITIONS:
            raise ValueError(f"positions must be one of {POSITIONS}; got {self.config.positions!r}")
        missing = [v for v in graph if "quad" not in graph.nodes[v]]
        if missing:
            raise ValueError(f"graph nodes without a quad (build it with build_precedence_graph): {missing}")
        self.beyond = {}  # node -> the states of its object that show it done
        for v in graph:
            obj = graph.nodes[v]["quad"][0]
            later = [w for w in {v} | nx.descendants(graph, v) if graph.nodes[w]["quad"][0] == obj]
            self.beyond[v] = {graph.nodes[w]["quad"][3] for w in later}

    def ready(self, states: dict[str, str], done: set[str], held: str | None) -> list[str]:
        """Nodes whose precondition holds in the perceived states and whose predecessors are done.
        states: {object: perceived state}; done: the set (or another collection) of nodes done; held: the
        object in hand, or None."""
        if not isinstance(states, Mapping):
            raise TypeError(f"states must be a dict {{object: perceived state}}, got {type(states).__name__}")
        if isinstance(done, (str, bytes)) or not isinstance(done, Collection):
            raise TypeError(f"done must be a set of node names, got {type(done).__name__} {done!r}")
        if held is not None and not isinstance(held, str):
            raise TypeError(f"held must be an object's name or None, got {type(held).__name__} {held!r}")
        out = []
        for v in self.graph:
            obj, before, _, _ = self.graph.nodes[v]["quad"]
            if v in done or states.get(obj) != before or (held is not None and obj != held):
                continue
            if all(u in done for u in self.graph.predecessors(v)):
                out.append(v)
        return out

    def choose(self, ready: list[str], rng: np.random.Generator) -> str:
        if self.config.tie_break == "random":
            ready = sorted(ready)
            return ready[int(rng.integers(len(ready)))]
        return min(ready, key=lambda v: (self.graph.nodes[v]["mean_rank"], v))

    def look(self, world: Tabletop, rng: np.random.Generator, seen: dict[str, np.ndarray]
             ) -> tuple[list[np.ndarray], dict[str, np.ndarray]]:
        """The camera frames of one decision (VOTES of them with a state module) and where the
        objects and fixtures are: localised in the first frame, or the simulator's positions
        ("true"). An object not visible in it (under the arm or another object) keeps the last
        position perceived, in `seen`; one never seen has no position yet."""
        frames = [world.render(self.config.noise, rng) for _ in range(VOTES if self.perception is not None else 0)]
        names = world.task.objects + world.task.fixtures
        if self.config.positions == "true":
            return frames, {o: world.position(o) for o in names}
        frame = frames[0] if frames else world.render(self.config.noise, rng)
        seen.update({o: xy for o, xy in locate_objects(frame, names, near=seen).items() if xy is not None})
        return frames, dict(seen)

    def run(self, world: Tabletop, rng: np.random.Generator, record: bool = False) -> EpisodeResult:
        """Do the task in `world` until no node is ready or the primitive budget is spent.

        Before each decision the arm parks out of the camera's view (unless it holds something)
        and the robot looks. What is done is read from what it sees, not remembered: a node is
        done while its object is seen in the node's consequence or a state that later nodes on
        that object lead to (`beyond`), so one wrong sighting is corrected by the next. Where an
        object is, is remembered (`look`): the last place seen, or the support the robot put it
        on; a node is ready only when the robot has a position for what it aims at.
        """
        tries: dict[str, int] = {}
        seen: dict[str, np.ndarray] = {}  # where the robot last saw (or put) each object
        frames, aims, n = [], [], 0

        def act(steps) -> None:
            for _ in steps:
                if record:
                    frames.append(world.render(self.config.noise, rng))

        for n in range(self.config.max_primitives + 1):
            if world.held is None:
                act(approach(world, world.base + PARK, ROBOT, rng))
            looked, positions = self.look(world, rng, seen)
            states = perceived_states(world, self.perception, looked, positions)
            done = {v for v in self.graph if states.get(self.graph.nodes[v]["quad"][0]) in self.beyond[v]}
            ready = [v for v in self.ready(states, done, world.held) if tries.get(v, 0) < self.config.max_tries
                     and all(o in positions for o in aimed_at(self.graph.nodes[v]["quad"]))]
            if not ready or n == self.config.max_primitives:
                break
            node = self.choose(ready, rng)
            tries[node] = tries.get(node, 0) + 1
            obj, _, action, after = quad = self.graph.nodes[node]["quad"]
            contact = world.hand if world.held == obj else contact_point(world, positions[obj])
            dest = destination(world, after, positions) if action in CARRY else None
            # scored against the simulator's positions, never acted on
            aims += [(o, float(np.linalg.norm(positions[o] - world.position(o))))
                     for o in aimed_at(quad) if o != world.held]
            act(perform(world, action, contact, dest, ROBOT, rng))
            if action in CARRY:
                seen[obj] = positions[support_of(after)]  # it went where the robot put it
        return _result(world, n, frames, aims)


class ReplayPolicy:
    """The baseline: replay a demonstration's actions at its points, relative to the arm's base."""

    def __init__(self, video: Video) -> None:
        self.video = video

    def run(self, world: Tabletop, rng: np.random.Generator, record: bool = False) -> EpisodeResult:
        frames = []
        for action, contact, dest in self.video.script:
            target = world.base + contact
            goal = None if dest is None else world.base + dest
            for _ in perform(world, action, target, goal, ROBOT, rng):
                if record:
                    frames.append(world.render(4.0, rng))
        return _result(world, len(self.video.script), frames)


def aimed_at(quad: tuple[str, str, str, str]) -> tuple[str, ...]:
    """What a node's controller aims at: its object and, for a carry, the support it goes onto or into."""
    obj, _, action, after = quad
    support = support_of(after) if action in CARRY else None
    return (obj,) if support is None else (obj, support)


def _result(world: Tabletop, primitives: int, frames: list[np.ndarray],
            aims: list[tuple[str, float]] | None = None) -> EpisodeResult:
    goal = world.is_goal()
    return EpisodeResult(goal and world.violations == 0, goal, world.violations, primitives, list(world.done),
                         frames, list(aims or []))
