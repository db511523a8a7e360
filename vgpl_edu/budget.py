"""The compute budget every experiment and notebook runs at.

Three budgets, from the environment variable ``VGPL_BUDGET`` or an explicit argument:

- ``smoke``: seconds; checks that the code runs (tests, CI); progress bars are silent.
- ``lesson``: minutes on a laptop; the default, enough to see the effect a chapter teaches.
- ``paper``: hours; the dissertation's settings, for reproducing its tables.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from typing import Any, TypeVar

from tqdm import tqdm

T = TypeVar("T")

BUDGETS = ("smoke", "lesson", "paper")
DEFAULT_BUDGET = "lesson"
ENV_VAR = "VGPL_BUDGET"


def get_budget(budget: str | None = None) -> str:
    """The budget in force: ``budget`` if given, else ``$VGPL_BUDGET``, else ``"lesson"``."""
    if budget is not None:
        value, source = budget, "argument"
    elif os.environ.get(ENV_VAR, "").strip():
        value, source = os.environ[ENV_VAR], ENV_VAR
    else:
        return DEFAULT_BUDGET
    name = value.strip().lower()
    if name not in BUDGETS:
        allowed = ", ".join(repr(b) for b in BUDGETS)
        raise ValueError(f"budget must be one of {allowed}; got {value!r} (from {source})")
    return name


def pick(smoke: T, lesson: T, paper: T, budget: str | None = None) -> T:
    """The value for the budget in force, e.g. ``episodes = pick(2, 50, 1000)``."""
    return {"smoke": smoke, "lesson": lesson, "paper": paper}[get_budget(budget)]


def is_quiet(budget: str | None = None) -> bool:
    """True at the smoke budget, where progress bars stay silent."""
    return get_budget(budget) == "smoke"


def progress(iterable: Iterable[T], budget: str | None = None, **tqdm_kwargs: Any) -> Iterable[T]:
    """``tqdm(iterable, **tqdm_kwargs)``, disabled at the smoke budget."""
    tqdm_kwargs.setdefault("disable", is_quiet(budget))
    return tqdm(iterable, **tqdm_kwargs)
