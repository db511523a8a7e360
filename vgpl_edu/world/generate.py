"""House generators: multi-room houses and a single-room preset, deterministic per seed.

Object placement follows real-world relations, with some randomness: with probability
`relation_prob` a dependent object is placed by its relation to an anchor (the sofa faces the
tv, so from the far side of the room the low tv is hidden behind the sofa; the toaster stands
beside the fridge; the towel rack beside the bathroom sink; ...), otherwise anywhere in its room.
Related objects are therefore near each other more often than not, which is what chapter 3
(approach a related object first) and chapter 5 (the Goals Relational Graph) rely on.
"""
from __future__ import annotations

import numpy as np

from .catalog import ROOM_TYPES, category
from .layout import ROBOT_RADIUS, Box, House, PlacedObject, RobotStart, Room, Wall

WALL_T = 0.06  # thickness of one room's wall; back-to-back walls of two rooms make 0.12 m
DOOR_W = 0.9  # door gap width, metres
LATTICE_STEP = 0.2

# Which categories a room of each type gets, in placement order, with the chance of each.
ROOM_PLANS: dict[str, tuple[tuple[str, float], ...]] = {
    "living_room": (("tv", 1.0), ("sofa", 1.0), ("coffee_table", 0.7), ("armchair", 0.6),
                    ("floor_lamp", 0.6), ("houseplant", 0.6), ("bookshelf", 0.5)),
    "kitchen": (("fridge", 1.0), ("toaster", 0.9), ("stove", 1.0), ("microwave", 0.7),
                ("kitchen_sink", 0.9), ("dining_table", 0.7), ("dining_chair", 0.7),
                ("trash_can", 0.5), ("houseplant", 0.3)),
    "bedroom": (("bed", 1.0), ("nightstand", 0.9), ("wardrobe", 0.8), ("dresser", 0.6),
                ("floor_lamp", 0.4), ("laundry_basket", 0.4), ("desk", 0.3)),
    "bathroom": (("bathroom_sink", 1.0), ("towel_rack", 0.9), ("toilet", 1.0), ("bathtub", 0.8),
                 ("laundry_basket", 0.5), ("trash_can", 0.4)),
    "study": (("desk", 1.0), ("office_chair", 0.9), ("computer", 0.8), ("bookshelf", 0.8),
              ("filing_cabinet", 0.6), ("trash_can", 0.5), ("houseplant", 0.4), ("floor_lamp", 0.4)),
}

# dependent -> (anchor, kind); kind "faces": in front of the anchor, looking at it;
# "beside": next to the anchor (along the same wall for wall-standing objects); "front": just
# in front of the anchor (a chair at a desk).
RELATIONS: dict[str, tuple[str, str]] = {
    "sofa": ("tv", "faces"),
    "coffee_table": ("sofa", "front"),
    "armchair": ("sofa", "beside"),
    "floor_lamp": ("sofa", "beside"),
    "toaster": ("fridge", "beside"),
    "microwave": ("stove", "beside"),
    "kitchen_sink": ("stove", "beside"),
    "dining_chair": ("dining_table", "beside"),
    "nightstand": ("bed", "beside"),
    "towel_rack": ("bathroom_sink", "beside"),
    "office_chair": ("desk", "front"),
    "computer": ("desk", "beside"),
    "trash_can": ("desk", "beside"),
    "laundry_basket": ("bathtub", "beside"),
}

_FACING_OF_SIDE = {"south": 90, "north": 270, "west": 0, "east": 180}  # the object looks into the room
_UNIT = {0: (1.0, 0.0), 90: (0.0, 1.0), 180: (-1.0, 0.0), 270: (0.0, -1.0)}


def generate_house(
    seed: int,
    preset: str = "multi_room",
    room_types: tuple[str, ...] | None = None,
    relation_prob: float = 0.8,
    name: str | None = None,
    exclude: tuple[str, ...] = (),
) -> House:
    """Generate a validated house, the same one for the same arguments.

    preset: "multi_room" (2x2 rooms by default, 2x3 for 5-6 room types, doors on a spanning
    tree of the room grid plus one extra door) or "single_room" (one room, 5-6 m a side).
    room_types: the rooms' types (default: living room, kitchen, bedroom, bathroom for a
    multi-room house; one random type for a single room).
    exclude: categories never placed (e.g. objects held out as unseen, chapter 4).
    """
    if preset not in ("multi_room", "single_room"):
        raise ValueError(f"preset must be one of 'multi_room', 'single_room'; got {preset!r}")
    if not 0.0 <= relation_prob <= 1.0:
        raise ValueError(f"relation_prob must lie in [0, 1]; got {relation_prob}")
    for name_ in exclude:
        category(name_)  # unknown category -> ValueError
    rng = np.random.default_rng(seed)
    if room_types is None:
        room_types = ("living_room", "kitchen", "bedroom", "bathroom") if preset == "multi_room" else (
            str(rng.choice(ROOM_TYPES[:4])),)
    for t in room_types:
        if t not in ROOM_TYPES:
            raise ValueError(f"room_types: unknown room type {t!r}; allowed: {', '.join(ROOM_TYPES)}")
    if preset == "single_room" and len(room_types) != 1:
        raise ValueError(f"a single_room preset takes exactly one room type; got {len(room_types)}")
    if not 1 <= len(room_types) <= 6:
        raise ValueError(f"room_types: between 1 and 6 rooms; got {len(room_types)}")

    for attempt in range(50):  # a rare unlucky draw (no room for the start) is simply redrawn
        house = _try_generate(rng, preset, tuple(room_types), relation_prob, frozenset(exclude))
        if house is not None:
            house.name = name or f"{preset}-{seed}"
            return house.validate()
    raise RuntimeError(f"could not generate a house for seed {seed}")  # pragma: no cover


def _try_generate(rng: np.random.Generator, preset: str, room_types: tuple[str, ...],
                  relation_prob: float, exclude: frozenset[str]) -> House | None:
    order = list(room_types)
    rng.shuffle(order)
    n = len(order)
    cols = 1 if n == 1 else (2 if n <= 4 else 3)
    rows = int(np.ceil(n / cols))
    lo, hi = (5.0, 6.0) if preset == "single_room" else (3.4, 4.6)
    col_w = _snap(rng.uniform(lo, hi, size=cols))
    row_h = _snap(rng.uniform(lo, hi, size=rows))
    xs, ys = np.concatenate([[0], np.cumsum(col_w)]), np.concatenate([[0], np.cumsum(row_h)])
    rooms, cells = [], {}
    for k, rtype in enumerate(order):
        r, c = divmod(k, cols)
        box = Box(float(xs[c]), float(ys[r]), float(xs[c + 1]), float(ys[r + 1]))
        rooms.append(Room(f"{rtype}", rtype, box))
        cells[(r, c)] = k

    doors = _doors(rng, rooms, cells)
    walls = [w for room in rooms for w in _room_walls(room, doors)]
    objects: list[PlacedObject] = []
    instance = 0
    for room in rooms:
        inner = Box(room.box.x0 + WALL_T, room.box.y0 + WALL_T, room.box.x1 - WALL_T, room.box.y1 - WALL_T)
        keep_clear = [d for d in doors if d.overlaps(Box(room.box.x0 - 0.2, room.box.y0 - 0.2, room.box.x1 + 0.2, room.box.y1 + 0.2))]
        keep_clear = [Box(d.x0 - 0.6, d.y0 - 0.6, d.x1 + 0.6, d.y1 + 0.6) for d in keep_clear]
        placed_here: dict[str, PlacedObject] = {}
        for name, chance in ROOM_PLANS[room.type]:
            if rng.random() >= chance or name in exclude:
                continue
            rel = RELATIONS.get(name)
            use_relation = rel is not None and rel[0] in placed_here and rng.random() < relation_prob
            for attempt in range(80):
                if use_relation and attempt < 50:  # then fall back to anywhere in the room
                    obj = _place_related(rng, name, placed_here[rel[0]], rel[1], instance)
                else:
                    obj = _place_free(rng, name, inner, instance)
                box = obj.box
                if (box.inside(inner) and not any(box.overlaps(o.box, margin=0.05) for o in objects)
                        and not any(box.overlaps(z) for z in keep_clear)):
                    objects.append(obj)
                    placed_here[name] = obj
                    instance += 1
                    break

    width, height = float(xs[-1]), float(ys[-1])
    start = _random_start(rng, width, height, walls, objects)
    if start is None:
        return None
    return House(width, height, rooms, walls, objects, start, doors)


def _snap(values: np.ndarray) -> np.ndarray:
    """Room sizes on a 0.2 m grid, so walls fall between lattice cell centres."""
    return np.round(np.round(values / LATTICE_STEP) * LATTICE_STEP, 6)


def _doors(rng: np.random.Generator, rooms: list[Room], cells: dict) -> list[Box]:
    """Door gaps on a random spanning tree of the room grid, plus one extra door if possible."""
    edges = [(a, b) for (r, c), a in cells.items() for (dr, dc) in ((0, 1), (1, 0))
             if (b := cells.get((r + dr, c + dc))) is not None]
    rng.shuffle(edges)
    parent = list(range(len(rooms)))

    def find(i: int) -> int:
        while parent[i] != i:
            i = parent[i]
        return i

    chosen, spare = [], []
    for a, b in edges:
        if find(a) != find(b):
            parent[find(a)] = find(b)
            chosen.append((a, b))
        else:
            spare.append((a, b))
    chosen += spare[:1]
    doors = []
    for a, b in chosen:
        ba, bb = rooms[a].box, rooms[b].box
        if abs(ba.x1 - bb.x0) < 1e-6 or abs(bb.x1 - ba.x0) < 1e-6:  # shared vertical edge
            x = ba.x1 if abs(ba.x1 - bb.x0) < 1e-6 else ba.x0
            lo, hi = max(ba.y0, bb.y0) + 0.4, min(ba.y1, bb.y1) - 0.4 - DOOR_W
            y0 = round(rng.uniform(lo, hi) / LATTICE_STEP) * LATTICE_STEP
            doors.append(Box(x - WALL_T, y0, x + WALL_T, y0 + DOOR_W))
        else:  # shared horizontal edge
            y = ba.y1 if abs(ba.y1 - bb.y0) < 1e-6 else ba.y0
            lo, hi = max(ba.x0, bb.x0) + 0.4, min(ba.x1, bb.x1) - 0.4 - DOOR_W
            x0 = round(rng.uniform(lo, hi) / LATTICE_STEP) * LATTICE_STEP
            doors.append(Box(x0, y - WALL_T, x0 + DOOR_W, y + WALL_T))
    return doors


def _room_walls(room: Room, doors: list[Box]) -> list[Wall]:
    """The four inner walls of a room, split around door gaps."""
    b, t = room.box, WALL_T
    sides = [  # (fixed box builder along an axis, start, end, horizontal?)
        (lambda a0, a1: Box(a0, b.y0, a1, b.y0 + t), b.x0, b.x1, True),  # south
        (lambda a0, a1: Box(a0, b.y1 - t, a1, b.y1), b.x0, b.x1, True),  # north
        (lambda a0, a1: Box(b.x0, a0, b.x0 + t, a1), b.y0 + t, b.y1 - t, False),  # west
        (lambda a0, a1: Box(b.x1 - t, a0, b.x1, a1), b.y0 + t, b.y1 - t, False),  # east
    ]
    walls = []
    for make, start, end, horizontal in sides:
        full = make(start, end)
        gaps = sorted((d.x0, d.x1) if horizontal else (d.y0, d.y1) for d in doors if d.overlaps(full))
        cursor = start
        for g0, g1 in gaps + [(end, end)]:
            if g0 - cursor > 1e-6:
                walls.append(Wall(make(cursor, g0), room.type))
            cursor = max(cursor, g1)
    return walls


def _against_wall(rng: np.random.Generator, name: str, inner: Box, instance: int,
                  side: str | None = None) -> PlacedObject:
    w, d = category(name).footprint
    side = side or str(rng.choice(list(_FACING_OF_SIDE)))
    facing = _FACING_OF_SIDE[side]
    if side in ("south", "north"):
        x = rng.uniform(inner.x0 + w / 2, inner.x1 - w / 2)
        y = inner.y0 + d / 2 + 0.01 if side == "south" else inner.y1 - d / 2 - 0.01
    else:
        y = rng.uniform(inner.y0 + w / 2, inner.y1 - w / 2)
        x = inner.x0 + d / 2 + 0.01 if side == "west" else inner.x1 - d / 2 - 0.01
    return PlacedObject(name, round(float(x), 3), round(float(y), 3), facing, instance)


def _place_free(rng: np.random.Generator, name: str, inner: Box, instance: int) -> PlacedObject:
    if category(name).against_wall:
        return _against_wall(rng, name, inner, instance)
    x = rng.uniform(inner.x0 + 0.5, inner.x1 - 0.5)
    y = rng.uniform(inner.y0 + 0.5, inner.y1 - 0.5)
    return PlacedObject(name, round(float(x), 3), round(float(y), 3), int(rng.choice([0, 90, 180, 270])), instance)


def _place_related(rng: np.random.Generator, name: str, anchor: PlacedObject, kind: str,
                   instance: int) -> PlacedObject:
    fx, fy = _UNIT[anchor.facing]  # the anchor's front direction
    px, py = -fy, fx  # along the anchor's wall
    ab = anchor.box
    a_w, a_d = category(anchor.category).footprint
    w, d = category(name).footprint
    if kind == "faces":  # in front, looking back at the anchor
        gap = rng.uniform(1.4, 2.4)
        dist = a_d / 2 + gap + d / 2
        side = rng.uniform(-0.3, 0.3)
        x, y = anchor.x + fx * dist + px * side, anchor.y + fy * dist + py * side
        facing = (anchor.facing + 180) % 360
    elif kind == "front":  # just in front (a chair at a desk, a table before a sofa)
        dist = a_d / 2 + rng.uniform(0.1, 0.5) + d / 2
        side = rng.uniform(-0.2, 0.2)
        x, y = anchor.x + fx * dist + px * side, anchor.y + fy * dist + py * side
        facing = (anchor.facing + 180) % 360
    else:  # "beside": along the anchor's wall, left or right, or around a free-standing anchor
        sign = 1.0 if rng.random() < 0.5 else -1.0
        if category(anchor.category).against_wall and category(name).against_wall:
            along = a_w / 2 + rng.uniform(0.06, 0.4) + w / 2
            back = (d - a_d) / 2  # keep both backs against the same wall
            x = anchor.x + px * along * sign - fx * back
            y = anchor.y + py * along * sign - fy * back
            facing = anchor.facing
        else:
            angle = rng.uniform(0, 2 * np.pi)
            reach = 0.5 * max(ab.x1 - ab.x0, ab.y1 - ab.y0) + rng.uniform(0.35, 0.7)
            x, y = anchor.x + reach * np.cos(angle), anchor.y + reach * np.sin(angle)
            facing = int(rng.choice([0, 90, 180, 270]))
    return PlacedObject(name, round(float(x), 3), round(float(y), 3), int(facing), instance)


def _random_start(rng: np.random.Generator, width: float, height: float, walls: list[Wall],
                  objects: list[PlacedObject]) -> RobotStart | None:
    boxes = [w.box for w in walls] + [o.box for o in objects]
    nx, ny = int(round(width / LATTICE_STEP)), int(round(height / LATTICE_STEP))
    for _ in range(500):
        i, j = int(rng.integers(nx)), int(rng.integers(ny))
        x, y = (i + 0.5) * LATTICE_STEP, (j + 0.5) * LATTICE_STEP
        if all(b.distance_to_point(x, y) >= ROBOT_RADIUS + 0.01 for b in boxes):
            return RobotStart(round(x, 6), round(y, 6), int(rng.integers(4)))
    return None
