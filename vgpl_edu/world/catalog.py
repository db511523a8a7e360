"""The object catalog: every category a house can hold, with its size and appearance.

A category has a footprint (width along its facing wall x depth, metres), a height (metres,
so that low objects can hide what stands behind them, and tall ones cannot be seen over), the
room types it belongs to, a base colour and a texture pattern. Instances vary the colour tint
and the pattern phase, so no two instances of a category look identical (chapter 2's target
image shows a *different* instance than the one in the scene).

Semantic labels: 0 = ceiling (also "nothing within range"), 1 = floor, 2 = wall, then one
label per category in catalog order.
"""
from __future__ import annotations

from dataclasses import dataclass

PATTERNS = ("solid", "stripes", "bands", "checker", "dots", "grain")
ROOM_TYPES = ("living_room", "kitchen", "bedroom", "bathroom", "study")


@dataclass(frozen=True)
class Category:
    """One object category of the catalog."""

    name: str
    rooms: tuple[str, ...]
    footprint: tuple[float, float]  # (width, depth) in metres, width along the wall it backs on
    height: float  # metres
    color: tuple[int, int, int]  # base RGB
    pattern: str  # one of PATTERNS
    against_wall: bool = True  # placed with its back to a wall (False: free-standing)


CATALOG: tuple[Category, ...] = (
    # living room
    Category("sofa", ("living_room",), (1.8, 0.8), 0.9, (150, 60, 50), "grain"),
    Category("tv", ("living_room",), (1.0, 0.3), 0.8, (30, 30, 40), "bands"),
    Category("coffee_table", ("living_room",), (0.9, 0.5), 0.45, (140, 100, 60), "grain", False),
    Category("armchair", ("living_room",), (0.8, 0.8), 0.9, (60, 110, 150), "checker"),
    Category("floor_lamp", ("living_room", "bedroom", "study"), (0.4, 0.4), 1.6, (230, 210, 120), "solid"),
    Category("houseplant", ("living_room", "study", "kitchen"), (0.4, 0.4), 1.1, (50, 150, 60), "dots"),
    # kitchen
    Category("fridge", ("kitchen",), (0.7, 0.7), 1.8, (225, 230, 235), "bands"),
    Category("stove", ("kitchen",), (0.6, 0.6), 0.9, (90, 90, 95), "checker"),
    Category("kitchen_sink", ("kitchen",), (0.8, 0.6), 0.9, (170, 180, 190), "stripes"),
    Category("toaster", ("kitchen",), (0.4, 0.3), 0.35, (200, 60, 60), "stripes"),
    Category("microwave", ("kitchen",), (0.5, 0.4), 0.4, (70, 70, 70), "dots"),
    Category("dining_table", ("kitchen",), (1.2, 0.8), 0.75, (120, 80, 40), "grain", False),
    Category("dining_chair", ("kitchen",), (0.45, 0.45), 0.9, (160, 120, 70), "stripes", False),
    # bedroom
    Category("bed", ("bedroom",), (1.6, 2.0), 0.55, (200, 190, 230), "checker"),
    Category("wardrobe", ("bedroom",), (1.2, 0.6), 2.0, (110, 70, 40), "stripes"),
    Category("nightstand", ("bedroom",), (0.45, 0.4), 0.55, (160, 110, 60), "solid"),
    Category("dresser", ("bedroom",), (1.0, 0.5), 0.9, (180, 140, 100), "bands"),
    # bathroom
    Category("toilet", ("bathroom",), (0.45, 0.7), 0.75, (245, 245, 245), "solid"),
    Category("bathtub", ("bathroom",), (1.6, 0.75), 0.6, (235, 240, 250), "bands"),
    Category("bathroom_sink", ("bathroom",), (0.6, 0.45), 0.85, (200, 220, 230), "dots"),
    Category("towel_rack", ("bathroom",), (0.6, 0.2), 1.1, (240, 130, 170), "stripes"),
    Category("laundry_basket", ("bathroom", "bedroom"), (0.45, 0.45), 0.6, (190, 170, 110), "checker"),
    # study
    Category("desk", ("study", "bedroom"), (1.2, 0.6), 0.75, (100, 70, 50), "grain"),
    Category("office_chair", ("study",), (0.5, 0.5), 1.0, (40, 40, 120), "dots", False),
    Category("bookshelf", ("study", "living_room"), (1.0, 0.35), 1.8, (130, 90, 50), "bands"),
    Category("computer", ("study",), (0.25, 0.5), 0.5, (20, 120, 120), "checker"),
    Category("filing_cabinet", ("study",), (0.5, 0.6), 1.2, (120, 130, 140), "stripes"),
    Category("trash_can", ("study", "kitchen", "bathroom"), (0.35, 0.35), 0.5, (80, 110, 80), "grain", False),
)

CATEGORY_NAMES: tuple[str, ...] = tuple(c.name for c in CATALOG)
_BY_NAME = {c.name: c for c in CATALOG}

LABEL_CEILING, LABEL_FLOOR, LABEL_WALL = 0, 1, 2
SEMANTIC_CLASSES: tuple[str, ...] = ("ceiling", "floor", "wall", *CATEGORY_NAMES)
NUM_CLASSES = len(SEMANTIC_CLASSES)


def category(name: str) -> Category:
    """The catalog entry of `name`; a clear ValueError for an unknown category."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ValueError(
            f"unknown category {name!r}; allowed categories: {', '.join(CATEGORY_NAMES)}"
        ) from None


def label_of(name: str) -> int:
    """Semantic label of a category (3 + its catalog index)."""
    category(name)
    return 3 + CATEGORY_NAMES.index(name)


# Colours used for walls (per room type), floor and ceiling.
WALL_COLORS = {
    "living_room": (205, 195, 170),
    "kitchen": (190, 205, 190),
    "bedroom": (200, 185, 205),
    "bathroom": (180, 200, 215),
    "study": (210, 200, 180),
    "outer": (170, 165, 160),
}
FLOOR_COLOR = (120, 110, 100)
CEILING_COLOR = (235, 235, 240)
