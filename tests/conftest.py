"""The suite's default budget and shared fixtures: the two small houses the world, lattice and env tests use.

Building an env's world context costs a second or two per (house, action set) and is cached
in-process, so every test here uses these same two houses (and few action sets) to keep the
suite fast.
"""
from __future__ import annotations

import os

import pytest

# The suite runs at the `smoke` budget unless VGPL_BUDGET says otherwise (`VGPL_BUDGET=lesson
# python -m pytest` runs the notebooks at the lesson budget). pytest loads this file before it
# collects anything, so the notebooks' kernels, started later, inherit the variable too.
if not os.environ.get("VGPL_BUDGET", "").strip():  # unset or empty: smoke
    os.environ["VGPL_BUDGET"] = "smoke"

from vgpl_edu.world import Box, House, RobotStart, Room, Wall, generate_house


@pytest.fixture(scope="session")
def single_house():
    """One room, seed 0 (a bathroom: toilet, bathroom sink, trash can)."""
    return generate_house(0, preset="single_room")


@pytest.fixture(scope="session")
def multi_house():
    """The default four-room house of seed 0."""
    return generate_house(0)


def make_open_room(objects=(), extra_walls=(), start=(2.1, 2.1, 0)) -> House:
    """A 4 m x 4 m living room with 0.06 m walls (inner faces at 0.06 and 3.94)."""
    t = 0.06
    walls = [
        Wall(Box(0.0, 0.0, 4.0, t), "living_room"),
        Wall(Box(0.0, 4.0 - t, 4.0, 4.0), "living_room"),
        Wall(Box(0.0, t, t, 4.0 - t), "living_room"),
        Wall(Box(4.0 - t, t, 4.0, 4.0 - t), "living_room"),
        *extra_walls,
    ]
    return House(4.0, 4.0, [Room("room", "living_room", Box(0.0, 0.0, 4.0, 4.0))], walls, list(objects),
                 RobotStart(*start), name="open-room").validate()


@pytest.fixture
def open_room():
    """Factory of a hand-made open room: `open_room(objects=(), extra_walls=(), start=(x, y, h))`."""
    return make_open_room


def model_sandbox(tmp_path, monkeypatch, *modules):
    """Point the model cache and the shipped models into tmp_path: a test trains and ships without
    touching the repository's models. Each experiment module's `CHAPTER` (`experiments.base.Chapter`)
    follows `utils.checkpoint`'s roots; a module still holding its own `CHECKPOINTS` / `SHIPPED`
    folders has them pointed there too. Returns tmp_path."""
    from vgpl_edu.utils import checkpoint

    for module in modules:
        chapter = getattr(module, "CHAPTER", None)
        if chapter is not None:
            monkeypatch.setattr(chapter, "checkpoints", None)
            monkeypatch.setattr(chapter, "shipped", None)
        if hasattr(module, "CHECKPOINTS"):
            monkeypatch.setattr(module, "CHECKPOINTS", tmp_path / "checkpoints" / module.CHECKPOINTS.name)
            monkeypatch.setattr(module, "SHIPPED", tmp_path / "models" / module.SHIPPED.name)
    monkeypatch.setattr(checkpoint, "CHECKPOINTS_DIR", tmp_path / "checkpoints")
    monkeypatch.setattr(checkpoint, "SHIPPED_DIR", tmp_path / "models")
    return tmp_path
