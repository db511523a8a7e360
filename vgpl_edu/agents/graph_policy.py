"""Acting on the demonstration precedence graph (section 6.2), and the replay baseline.

High level: at each decision the robot perceives every object's state (the object-state module
on a crop of its current camera frame) and picks a *ready* node of the precedence graph: a node
whose precondition (o, s) is the perceived state of o and whose graph predecessors are done
(with an object in hand, only that object's nodes). Low level: the primitive's controller
(vgpl_edu.demos.primitives.perform), which works for any object, aimed from where the robot
sees the object and where the node's consequence puts it ("in bowl" -> the bowl). A node is
done once its consequence is perceived.

Baseline: replay one demonstration's action sequence and positions step by step, the points
taken relative to the arm, as a robot copying the demonstrator's motions would. On the
demonstrated table with the demonstrator's hand it does the task; move the objects or mount
the arm on the other side and it acts on empty table.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..demos.demonstrator import Video
from ..demos.perception import Perception, crop
from ..demos.primitives import CARRY, ROBOT, destination, perform
from ..demos.tabletop import Tabletop

TIE_BREAKS = ("demo order", "random")


@dataclass
class GraphPolicyConfig:
    """Settings of the graph-driven two-level policy."""

    tie_break: str = "demo order"  # among ready nodes: the earliest on average in the demos, or "random"
    max_primitives: int = 30  # primitives tried before giving up
    noise: float = 4.0  # pixel noise of the robot's camera frames


@dataclass
class EpisodeResult:
    """One attempt at a task: success (goal reached in the true order), goal, violations, what was done."""

    success: bool
    goal: bool
    violations: int
    primitives: int
    done: list[str]
    frames: list[np.ndarray] = field(default_factory=list)


def perceived_states(world: Tabletop, perception: Perception | None, noise: float,
                     rng: np.random.Generator) -> dict[str, str]:
    """Every object's state as the robot sees it (ground truth without a perception module)."""
    if perception is None:
        return dict(world.state)
    frame = world.render(noise, rng)
    objects = list(world.task.objects)
    crops = np.stack([crop(frame, world.position(o)) for o in objects])
    return dict(zip(objects, perception.perceive_state(crops)))


class GraphPolicy:
    """The two-level policy: precedence graph + perceived states above, primitive controllers below."""

    def __init__(self, graph: nx.DiGraph, perception: Perception | None = None,
                 config: GraphPolicyConfig | None = None) -> None:
        self.graph, self.perception = graph, perception
        self.config = config or GraphPolicyConfig()
        if self.config.tie_break not in TIE_BREAKS:
            raise ValueError(f"tie_break must be one of {TIE_BREAKS}; got {self.config.tie_break!r}")
        missing = [v for v in graph if "quad" not in graph.nodes[v]]
        if missing:
            raise ValueError(f"graph nodes without a quad (build it with build_precedence_graph): {missing}")

    def ready(self, states: dict[str, str], done: set[str], held: str | None) -> list[str]:
        """Nodes whose precondition holds in the perceived states and whose predecessors are done."""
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
            return ready[int(rng.integers(len(ready)))]
        return min(ready, key=lambda v: (self.graph.nodes[v]["mean_rank"], v))

    def run(self, world: Tabletop, rng: np.random.Generator, record: bool = False) -> EpisodeResult:
        """Do the task in `world` until no node is ready or the primitive budget is spent."""
        done: set[str] = set()
        frames, n = [], 0
        for n in range(1, self.config.max_primitives + 1):
            states = perceived_states(world, self.perception, self.config.noise, rng)
            ready = self.ready(states, done, world.held)
            if not ready:
                n -= 1
                break
            node = self.choose(ready, rng)
            obj, _, action, after = self.graph.nodes[node]["quad"]
            contact = world.hand if world.held == obj else world.contact_point(obj)
            dest = destination(world, after) if action in CARRY else None
            for _ in perform(world, action, contact, dest, ROBOT, rng):
                if record:
                    frames.append(world.render(self.config.noise, rng))
            if perceived_states(world, self.perception, self.config.noise, rng).get(obj) == after:
                done.add(node)
        return _result(world, n, frames)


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


def _result(world: Tabletop, primitives: int, frames: list[np.ndarray]) -> EpisodeResult:
    goal = world.is_goal()
    return EpisodeResult(goal and world.violations == 0, goal, world.violations, primitives, list(world.done), frames)
