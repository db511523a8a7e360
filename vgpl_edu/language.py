"""Section 6.1's instruction side: tokens, the vocabulary, and the grammar that writes the instructions.

R2R's instructions were written by people looking at the route ("Walk past the sofa and turn
left into the kitchen. Stop by the fridge."). Ours are written by a small grammar from what the
route passes, so that every word the model may ground is true of the route:

1. the route is cut into straight segments at its turns; each turn is named from the move's
   heading relative to the agent's ("turn left", "bear right", "turn around");
2. per segment, the landmark is the largest object in the forward views along it ("walk past
   the sofa", or "head towards the fridge" when it is still ahead at the segment's end), and
   the rooms it enters ("go into the kitchen");
3. the stop: the object largest in the goal's panorama, or the goal's room ("stop by the bed",
   "wait in the bathroom").

Every clause has several phrasings, objects and rooms some synonyms, and a clause or a filler
word is sometimes dropped (seeded), so three instructions of one route differ as R2R's do.
Only objects seen in some panorama view of a route viewpoint and rooms the route passes are
named (`describe_route` holds the facts, `realise` the words).

The grammar reads a route and its navigation graph as plain data: the route's viewpoints and start
heading (`RouteLike`), the graph's viewpoint rooms, move headings and panorama areas (`NavGraphLike`).
It names no world type, so the world side (section 6.1's navigation graph and routes, which have
these members) imports it and never the other way round.
"""
from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .world.catalog import CATEGORY_NAMES

PAD, UNK, EOS = "<pad>", "<unk>", "<eos>"  # ids 0, 1, 2
SPECIALS = (PAD, UNK, EOS)
_TOKEN = re.compile(r"[a-z0-9]+(?:'[a-z]+)?|[^\sa-z0-9]")


def tokenize(text: str) -> list[str]:
    """Lower-cased words and punctuation marks: "Turn left, then stop." -> turn left , then stop ."""
    return _TOKEN.findall(text.lower())


# ---------------------------------------------------------------------------- the vocabulary
class Vocabulary:
    """Tokens <-> ids: <pad> = 0, <unk> = 1, <eos> = 2, then the words by count (ties alphabetical)."""

    def __init__(self, tokens: Sequence[str]) -> None:
        if tuple(tokens[:3]) != SPECIALS:
            raise ValueError(f"a vocabulary starts with {SPECIALS}; got {tuple(tokens[:3])}")
        if len(set(tokens)) != len(tokens):
            raise ValueError("a vocabulary's tokens must be distinct")
        self.tokens = tuple(tokens)
        self.index = {t: i for i, t in enumerate(self.tokens)}

    pad_id, unk_id, eos_id = 0, 1, 2

    @classmethod
    def build(cls, texts: Iterable[str], min_count: int = 1) -> "Vocabulary":
        """The words of `texts` seen at least `min_count` times (build it from training texts only)."""
        counts = Counter(t for text in texts for t in tokenize(text))
        words = sorted((w for w, c in counts.items() if c >= min_count and w not in SPECIALS),
                       key=lambda w: (-counts[w], w))
        return cls([*SPECIALS, *words])

    def __len__(self) -> int:
        return len(self.tokens)

    def __contains__(self, word: str) -> bool:
        return word in self.index

    def encode(self, text: str, max_len: int) -> np.ndarray:
        """(max_len,) int64: the tokens' ids (unknown words <unk>), then <eos>, then <pad>; a longer
        text is cut so that <eos> stays last."""
        if max_len < 1:
            raise ValueError(f"max_len must be positive; got {max_len}")
        ids = [self.index.get(t, self.unk_id) for t in tokenize(text)][: max_len - 1] + [self.eos_id]
        out = np.zeros(max_len, dtype=np.int64)
        out[: len(ids)] = ids
        return out

    def decode(self, ids: Iterable[int]) -> str:
        """The words of `ids` up to <eos> (padding skipped), joined by spaces."""
        words = []
        for i in ids:
            if int(i) == self.eos_id:
                break
            if int(i) != self.pad_id:
                words.append(self.tokens[int(i)])
        return " ".join(words)

    def to_dict(self) -> dict:
        return {"tokens": list(self.tokens)}

    @classmethod
    def from_dict(cls, d: dict) -> "Vocabulary":
        try:
            return cls(list(d["tokens"]))
        except (KeyError, TypeError) as err:
            raise ValueError(f"malformed vocabulary: {err}") from None


# ---------------------------------------------------------------------------- names
OBJECT_SYNONYMS: dict[str, tuple[str, ...]] = {
    "sofa": ("couch",), "tv": ("television",), "fridge": ("refrigerator",), "houseplant": ("plant", "potted plant"),
    "bookshelf": ("bookcase",), "wardrobe": ("closet",), "trash_can": ("bin", "trash bin"), "floor_lamp": ("lamp",),
    "bathtub": ("tub", "bath"), "dresser": ("chest of drawers",),
}
OBJECT_NAMES: dict[str, tuple[str, ...]] = {c: (c.replace("_", " "), *OBJECT_SYNONYMS.get(c, ())) for c in CATEGORY_NAMES}
ROOM_NAMES: dict[str, tuple[str, ...]] = {"living_room": ("living room", "lounge"), "kitchen": ("kitchen",),
                                          "bedroom": ("bedroom",), "bathroom": ("bathroom",), "study": ("study",)}
SYNONYM_PROB = 0.3  # an object or room is called by a synonym this often


def object_phrase(category: str) -> str:
    """The plain name of a category: "coffee_table" -> "coffee table" (the object routes' instruction)."""
    return OBJECT_NAMES[category][0]


def _name(table: dict[str, tuple[str, ...]], key: str, rng: np.random.Generator) -> str:
    names = table[key]
    if len(names) > 1 and rng.random() < SYNONYM_PROB:
        return names[1 + int(rng.integers(len(names) - 1))]
    return names[0]


# ---------------------------------------------------------------------------- the facts of a route
MIN_LANDMARK_AREA = 100  # pixels (of 64 x 48): smaller objects are not worth naming
TURN_SPLIT_DEG = 45.0  # a move more than this off the agent's or the segment's heading starts a segment


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def turn_kind(delta: float) -> str:
    """Name of a heading change (radians, + = counter-clockwise = left)."""
    a = math.degrees(_wrap(delta))
    side = "left" if a > 0 else "right"
    if abs(a) <= 30.0:
        return "straight"
    if abs(a) <= 67.5:
        return f"slight {side}"
    return side if abs(a) <= 157.5 else "around"


@dataclass(frozen=True)
class Segment:
    """One straight stretch of a route."""

    turn: str  # turn_kind of its first move relative to the agent's heading
    landmark: str | None  # category named along it
    towards: bool  # the landmark is still ahead at the segment's end ("head towards")
    rooms: tuple[str, ...]  # rooms entered along it, in order
    through: tuple[bool, ...]  # per room entered: the route leaves it at the next viewpoint ("go through")
    rooms_before_landmark: int  # how many of `rooms` the route enters before it passes the landmark


@dataclass(frozen=True)
class RouteDescription:
    """What a route passes: the facts an instruction may state."""

    segments: tuple[Segment, ...]
    start_room: str
    goal_room: str
    stop_object: str | None  # largest object in the goal's panorama
    seen: frozenset[str]  # categories visible in some view at some viewpoint of the route (all it may name)
    rooms: frozenset[str]  # rooms of the route's viewpoints (all it may name)


class RouteLike(Protocol):
    """What the grammar reads of a route: its viewpoints, start to goal, and the agent's start heading."""

    @property
    def path(self) -> Sequence[int]: ...

    @property
    def start_theta(self) -> float:
        """radians, world frame (counter-clockwise from east)"""


class NavGraphLike(Protocol):
    """What the grammar reads of a navigation graph."""

    @property
    def view_areas(self) -> np.ndarray:
        """(V, 36, NUM_CLASSES) pixel area of every class in every panorama view of every viewpoint"""

    @property
    def room(self) -> np.ndarray:
        """(V,) room type of each viewpoint ("kitchen", ...)"""

    def heading(self, a: int, b: int) -> float:
        """Direction of the move a -> b, radians in the world frame."""

    def views_towards(self, theta: float, spread: int = 1) -> np.ndarray:
        """Indices of the panorama views (every pitch) within `spread` headings of direction theta."""


def _largest(areas: np.ndarray, exclude: Iterable[str] = ()) -> str | None:
    """The category with the largest area in a (NUM_CLASSES,) row, if large enough to name."""
    obj = areas[3:].astype(np.int64)
    for name in exclude:
        if name:
            obj[CATEGORY_NAMES.index(name)] = -1
    c = int(np.argmax(obj))
    return CATEGORY_NAMES[c] if obj[c] >= MIN_LANDMARK_AREA else None


def describe_route(route: RouteLike, graph: NavGraphLike) -> RouteDescription:
    """The segments, landmarks, rooms and stop of a route (deterministic)."""
    path, areas, room = list(route.path), graph.view_areas, graph.room
    moves = [graph.heading(a, b) for a, b in zip(path, path[1:])]
    stop_object = _largest(areas[path[-1]].max(axis=0))
    # cut into segments [first move, last move, the turn into it]: a new one starts where a move
    # turns more than TURN_SPLIT_DEG off the agent's heading (its last move) or off the segment's
    # first move (a zigzag of 45-degree moves stays one segment; two 45s the same way do not).
    cuts, agent = [], route.start_theta
    for i, m in enumerate(moves):
        turn = _wrap(m - agent)
        drift = _wrap(m - moves[cuts[-1][0]]) if cuts else turn
        if i == 0 or max(abs(turn), abs(drift)) > math.radians(TURN_SPLIT_DEG) + 1e-6:
            cuts.append([i, i, turn_kind(turn if i == 0 or abs(turn) > abs(drift) else drift)])
        else:
            cuts[-1][1] = i
        agent = m
    segments, previous = [], None
    for k, (i0, i1, turn) in enumerate(cuts):
        spots = [(path[i], moves[i]) for i in range(i0, i1 + 1)] + [(path[i1 + 1], moves[i1])]
        ahead = np.stack([areas[v, graph.views_towards(th)].max(axis=0) for v, th in spots])  # (spots, classes)
        last = k == len(cuts) - 1
        landmark = _largest(ahead.max(axis=0), exclude=(previous, stop_object if last else None))
        entered = [(j - i0 + 1, room[path[j + 1]]) for j in range(i0, i1 + 1) if room[path[j + 1]] != room[path[j]]]
        through = tuple(j + 2 < len(path) and room[path[j + 2]] != room[path[j + 1]]
                        for j in range(i0, i1 + 1) if room[path[j + 1]] != room[path[j]])
        towards, before = False, 0
        if landmark is not None:
            where = int(np.argmax(ahead[:, CATEGORY_NAMES.index(landmark) + 3]))
            towards = where == len(spots) - 1
            before = sum(at <= where for at, _ in entered)
        segments.append(Segment(turn, landmark, towards, tuple(str(r) for _, r in entered), through, before))
        previous = landmark
    seen = frozenset(c for c, s in zip(CATEGORY_NAMES, areas[path].max(axis=(0, 1))[3:] > 0) if s)
    return RouteDescription(tuple(segments), str(room[path[0]]), str(room[path[-1]]), stop_object, seen,
                            frozenset(str(room[v]) for v in path))


# ---------------------------------------------------------------------------- the words
_TURNS = {
    "straight": ("go straight", "walk forward", "continue straight", "head straight ahead", "walk straight"),
    "left": ("turn left", "make a left", "take a left", "go left", "hang a left"),
    "slight left": ("bear left", "veer left", "turn slightly left", "go slightly left"),
    "around": ("turn around", "turn back", "make a u-turn", "face the other way"),
}
TURN_PHRASES = {**_TURNS, **{k.replace("left", "right"): tuple(p.replace("left", "right") for p in v)
                             for k, v in _TURNS.items() if "left" in k}}
PAST = ("walk past the {}", "go past the {}", "pass the {}", "walk by the {}", "continue past the {}")
TOWARDS = ("head towards the {}", "walk toward the {}", "go towards the {}", "walk up to the {}", "approach the {}")
ENTER = ("go into the {}", "enter the {}", "walk into the {}", "head into the {}", "step into the {}")
THROUGH = ("go through the {}", "walk through the {}", "pass through the {}", "cut through the {}")
LEAVE = ("leave the {}", "exit the {}", "walk out of the {}", "go out of the {}")
FORWARD = ("walk forward", "go ahead", "keep going", "continue forward", "move ahead a little")
STOP_AT = ("stop by the {}", "wait next to the {}", "stop next to the {}", "stop near the {}", "wait by the {}",
           "stop beside the {}", "stop in front of the {}")
STOP_IN = ("stop in the {}", "wait in the {}", "stop once you are in the {}", "wait inside the {}")
JOINS = (" and ", ", then ", " then ", ", ", " and then ")
WORD_SYNONYMS = {"walk": ("go", "move"), "towards": ("toward",), "stop": ("wait",), "past": ("by",)}
WORD_SWAP_PROB = 0.1  # a word of WORD_SYNONYMS is swapped this often
DROPPABLE = ("the", "then")  # filler words dropped ...
WORD_DROP_PROB = 0.08  # ... this often
CLAUSE_DROP_PROB = 0.2  # a landmark or room clause is left out this often
LEAVE_PROB = 0.35  # "leave the bedroom" before the first room entered
STOP_ROOM_PROB = 0.25  # "stop in the kitchen" instead of the stop object (always if there is none)


def _pick(options: Sequence[str], rng: np.random.Generator) -> str:
    return options[int(rng.integers(len(options)))]


def _noisy(phrase: str, rng: np.random.Generator) -> str:
    """Swap some words for synonyms and drop some filler words (names are never touched: they are
    filled in afterwards)."""
    words = []
    for w in phrase.split(" "):
        if w in DROPPABLE and rng.random() < WORD_DROP_PROB:
            continue
        if w in WORD_SYNONYMS and rng.random() < WORD_SWAP_PROB:
            w = _pick(WORD_SYNONYMS[w], rng)
        words.append(w)
    return " ".join(words)


def _clause(template: Sequence[str], name: str, rng: np.random.Generator) -> str:
    return _noisy(_pick(template, rng), rng).format(name)


def realise(desc: RouteDescription, rng: np.random.Generator) -> str:
    """One instruction for a route description: sentences of clauses, phrasings drawn from rng."""
    obj = lambda c: _name(OBJECT_NAMES, c, rng)  # noqa: E731
    room = lambda r: _name(ROOM_NAMES, r, rng)  # noqa: E731
    sentences, entered = [], False
    for seg in desc.segments:
        parts = []
        if seg.turn != "straight" or rng.random() < 0.6:
            parts.append(_noisy(_pick(TURN_PHRASES[seg.turn], rng), rng))
        mark = None
        if seg.landmark and rng.random() >= CLAUSE_DROP_PROB:
            mark = _clause(TOWARDS if seg.towards else PAST, obj(seg.landmark), rng)
        steps = []  # the clauses of each room entered, the landmark's among them in route order
        for r, through in zip(seg.rooms, seg.through):
            clauses = []
            if not entered and rng.random() < LEAVE_PROB:
                clauses.append(_clause(LEAVE, room(desc.start_room), rng))
            entered = True
            if rng.random() >= CLAUSE_DROP_PROB:
                clauses.append(_clause(THROUGH if through else ENTER, room(r), rng))
            steps.append(clauses)
        steps.insert(seg.rooms_before_landmark, [mark] if mark else [])
        parts += [p for clauses in steps for p in clauses]
        if not parts:
            parts.append(_noisy(_pick(FORWARD, rng), rng))
        sentences.append(_join(parts, rng))
    if desc.stop_object is None or rng.random() < STOP_ROOM_PROB:
        stop = _clause(STOP_IN, room(desc.goal_room), rng)
    else:
        stop = _clause(STOP_AT, obj(desc.stop_object), rng)
    if rng.random() < 0.3:
        sentences[-1] = _join([sentences[-1], stop], rng)
    else:
        sentences.append(stop)
    merged = [sentences[0]]
    for s in sentences[1:]:  # some sentences run on ("..., then ...")
        if rng.random() < 0.3:
            merged[-1] = _join([merged[-1], s], rng)
        else:
            merged.append(s)
    return " ".join(s[0].upper() + s[1:] + "." for s in merged)


def _join(parts: Sequence[str], rng: np.random.Generator) -> str:
    out = parts[0]
    for p in parts[1:]:
        out += _pick(JOINS, rng) + p
    return out


def instruction_for(route: RouteLike, graph: NavGraphLike, rng: np.random.Generator) -> str:
    """An R2R-like instruction for a route: `realise(describe_route(route, graph), rng)`."""
    return realise(describe_route(route, graph), rng)
