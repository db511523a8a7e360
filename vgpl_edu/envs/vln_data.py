"""Section 6.1's instructions' data: the splits of routes at explicit sizes, and their JSON files.

The splits: train, val seen (new routes in the training houses) and val unseen (other houses).
Their sizes are a `VLNSizes` (the experiment's `experiments.vln.VLNScale` gives them per budget);
a dataset is saved under a name, the budget whose sizes made it, as JSON under
data/vln/<name>/ (`python -m vgpl_edu vln-data --budget <name>`), one file per split, objects.json
(the extra object routes) and vocab.json (the training text's vocabulary).
"""
from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..language import Vocabulary
from .. import paths
from ..utils.io import atomic_write_json
from .vln import nav_graph
from .vln_routes import Route, object_routes, sample_routes

SPLITS = ("train", "val_seen", "val_unseen")
VLN_SEED_BASE = 9000  # training houses 9000, 9001, ...; no other experiment draws these
UNSEEN_OFFSET = 500  # unseen houses 9500, 9501, ...: disjoint from the training ones at every size
FORMAT = "vgpl_edu.vln/1"
COMMAND = "python -m vgpl_edu vln-data --budget {budget}"


def dataset_folder(name: str) -> Path:
    """Where the dataset `name` (a budget) lies: data/vln/<name>/ (`vgpl_edu.paths.data_file`:
    installed, the package's, else one regenerated into the user cache)."""
    return paths.data_file(Path("vln") / name)


@dataclass(frozen=True)
class VLNSizes:
    """The VLN dataset's sizes (R2R: 61 training houses, 11 unseen; 3 instructions a route)."""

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


def _check_split(split: str) -> None:
    if split not in SPLITS:
        raise ValueError(f"split must be one of {', '.join(map(repr, SPLITS))}; got {split!r}")


def split_houses(split: str, sizes: VLNSizes) -> tuple[int, ...]:
    """House seeds of a split: train and val_seen share the training houses; val_unseen's are others."""
    _check_split(split)
    if split == "val_unseen":
        return tuple(VLN_SEED_BASE + UNSEEN_OFFSET + i for i in range(sizes.unseen_houses))
    return tuple(VLN_SEED_BASE + i for i in range(sizes.train_houses))


def _rng(house_seed: int, stream: str) -> np.random.Generator:
    """The generator of one house's routes of one split ("objects": the object routes), independent
    of the sizes and of the other houses: a smaller dataset's train, val unseen and object routes
    are the first ones of a larger one's in the same house (val seen's differ: they avoid the
    larger dataset's training pairs)."""
    streams = (*SPLITS, "objects")
    return np.random.default_rng([VLN_SEED_BASE, house_seed, streams.index(stream)])


def build_dataset(sizes: VLNSizes) -> dict[str, list[Route]]:
    """The routes of every split at `sizes`, the same for the same sizes."""
    data: dict[str, list[Route]] = {s: [] for s in SPLITS}
    for house in split_houses("train", sizes):
        g = nav_graph(house)
        train = sample_routes(g, house, sizes.train_routes, _rng(house, "train"), instructions=sizes.instructions)
        used = {(r.start, r.goal) for r in train}
        data["train"] += train
        data["val_seen"] += sample_routes(g, house, sizes.val_seen_routes, _rng(house, "val_seen"), exclude=used,
                                          instructions=sizes.instructions)
    for house in split_houses("val_unseen", sizes):
        data["val_unseen"] += sample_routes(nav_graph(house), house, sizes.val_unseen_routes,
                                            _rng(house, "val_unseen"), instructions=sizes.instructions)
    return data


def build_object_routes(sizes: VLNSizes) -> list[Route]:
    """The extra "approach the <object>" routes of the training houses at `sizes`."""
    return [r for h in split_houses("train", sizes)
            for r in object_routes(nav_graph(h), h, sizes.object_routes, _rng(h, "objects"))]


def build_vocab(data: dict[str, list[Route]], objects: Sequence[Route] = ()) -> Vocabulary:
    """The vocabulary of the training instructions (and the object routes' names: training houses too)."""
    return Vocabulary.build([t for r in [*data["train"], *objects] for t in r.instructions])


def _routes_json(routes: Sequence[Route], name: str, split: str) -> dict:
    return {"format": FORMAT, "budget": name, "split": split, "command": COMMAND.format(budget=name),
            "routes": [r.to_dict() for r in routes]}


def save_dataset(sizes: VLNSizes, name: str, folder: str | Path | None = None) -> dict[str, Path]:
    """Build the dataset at `sizes` and write it (atomically) as JSON under `folder` (by default
    data/vln/<name>/, `name` the budget whose sizes these are; installed: the user cache's, `vgpl_edu.paths`):
    one file per split, objects.json (the extra routes) and vocab.json (train only). Returns the files written."""
    folder = Path(folder) if folder is not None else paths.OUTPUT_DIR / "vln" / name
    data, objects = build_dataset(sizes), build_object_routes(sizes)
    files = {s: atomic_write_json(folder / f"{s}.json", _routes_json(data[s], name, s), indent=1) for s in SPLITS}
    files["objects"] = atomic_write_json(folder / "objects.json", _routes_json(objects, name, "objects"), indent=1)
    vocab = {"format": FORMAT, "budget": name, "command": COMMAND.format(budget=name),
             **build_vocab(data, objects).to_dict()}
    files["vocab"] = atomic_write_json(folder / "vocab.json", vocab, indent=1)
    return files


def _read(path: Path, name: str) -> dict:
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing; regenerate it with `{COMMAND.format(budget=name)}`")
    d = json.loads(path.read_text())
    if d.get("format") != FORMAT:
        raise ValueError(f"{path}: format {d.get('format')!r}, expected {FORMAT!r}")
    return d


def _folder(name: str, folder) -> Path:
    return Path(folder) if folder is not None else dataset_folder(name)


def load_dataset(name: str, folder: str | Path | None = None) -> dict[str, list[Route]]:
    """The saved routes of every split of the dataset `name` (data/vln/<name>/ unless `folder`)."""
    path = _folder(name, folder)
    return {s: [Route.from_dict(r) for r in _read(path / f"{s}.json", name)["routes"]] for s in SPLITS}


def load_object_routes(name: str, folder: str | Path | None = None) -> list[Route]:
    """The saved object routes of the dataset `name` (data/vln/<name>/objects.json unless `folder`)."""
    return [Route.from_dict(r) for r in _read(_folder(name, folder) / "objects.json", name)["routes"]]


def load_vocab(name: str, folder: str | Path | None = None) -> Vocabulary:
    """The saved vocabulary of the dataset `name` (data/vln/<name>/vocab.json unless `folder`)."""
    return Vocabulary.from_dict(_read(_folder(name, folder) / "vocab.json", name))
