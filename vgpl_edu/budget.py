"""The compute budget every experiment and notebook runs at.

Four budgets, from the environment variable ``VGPL_BUDGET`` or an explicit argument:

- ``smoke``: seconds; checks that the code runs (tests, CI); progress bars are silent.
- ``lesson``: minutes on a laptop; the default, enough to see the effect a chapter teaches.
- ``paper``: about an hour per chapter on 2 cores; the committed tables, at the dissertation's
  test settings and as much training as that hour allows.
- ``full``: the dissertation's training sizes (e.g. 100,000 episodes per chapter 5 model):
  core-days, meant for a cluster (``reproduce --executor ray``); never run by the tests.

An experiment's sizes per budget are a ``Scale`` subclass: ``LowLevelScale.at(budget)``.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import os
import textwrap
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, ClassVar, Self, TypeVar

from tqdm.auto import tqdm

T = TypeVar("T")

BUDGETS = ("smoke", "lesson", "paper", "full")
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


def pick(smoke: T, lesson: T, paper: T, budget: str | None = None, *, full: T | None = None) -> T:
    """The value for the budget in force, e.g. ``episodes = pick(2, 50, 1000)``; at ``full``,
    ``full`` if given, else the ``paper`` value."""
    return {"smoke": smoke, "lesson": lesson, "paper": paper,
            "full": paper if full is None else full}[get_budget(budget)]


QUIET_ENV_VAR = "VGPL_QUIET"  # set (to anything but "" or "0"): no progress bars at any budget


def is_quiet(budget: str | None = None) -> bool:
    """True where progress bars stay silent: at the smoke budget, and wherever `VGPL_QUIET` is set
    (the executor's worker processes set it: their caller shows one bar over the jobs)."""
    return get_budget(budget) == "smoke" or os.environ.get(QUIET_ENV_VAR, "").strip() not in ("", "0")


def progress(iterable: Iterable[T], budget: str | None = None, *, quiet: bool | None = None,
             **tqdm_kwargs: Any) -> Iterable[T]:
    """``tqdm(iterable, **tqdm_kwargs)``, disabled where ``quiet`` (None: ``is_quiet(budget)``, so at
    the smoke budget). A library trainer takes ``quiet`` and passes it here; an experiment gives it
    ``quiet=is_quiet(budget)``."""
    tqdm_kwargs.setdefault("disable", is_quiet(budget) if quiet is None else quiet)
    return tqdm(iterable, **tqdm_kwargs)


@dataclass(frozen=True)
class Scale:
    """Base of an experiment's sizes per budget.

    Subclass it as a frozen dataclass, with a docstring under each field and a class attribute
    ``BUDGETS = {"smoke": {...}, "lesson": {...}, "paper": {...}}`` of field values::

        @dataclass(frozen=True)
        class GridScale(Scale):
            episodes: int
            "Training episodes of each method."

            BUDGETS = {"smoke": {"episodes": 20}, "lesson": {"episodes": 3000},
                       "paper": {"episodes": 20000}}

    ``GridScale.at()`` is the sizes at the budget in force (at ``full``, the ``paper`` sizes unless
    BUDGETS has a ``"full"`` entry); ``GridScale.fields_doc()`` what each means.
    """

    BUDGETS: ClassVar[dict[str, dict[str, Any]]] = {}

    @classmethod
    def at(cls, budget: str | None = None, **overrides: Any) -> Self:
        """The sizes at ``get_budget(budget)``, with ``overrides`` replacing some of them."""
        name = get_budget(budget)
        table = cls.BUDGETS
        unknown = sorted(set(table) - set(BUDGETS))
        if unknown:
            raise ValueError(f"{cls.__name__}.BUDGETS has unknown budgets {unknown}; allowed: {list(BUDGETS)}")
        if name == "full" and "full" not in table:
            name = "paper"  # a table without its own full sizes runs its paper sizes
        if name not in table:
            raise ValueError(f"{cls.__name__}.BUDGETS has no {name!r} budget (it has {list(table)})")
        fields = [f.name for f in dataclasses.fields(cls)]
        for source, values in ((f"{cls.__name__}.BUDGETS[{name!r}]", table[name]), ("overrides", overrides)):
            extra = sorted(set(values) - set(fields))
            if extra:
                raise ValueError(f"{source}: unknown fields {extra}; {cls.__name__} has {fields}")
        values = table[name] | overrides
        missing = [f for f in fields if f not in values and not _has_default(cls, f)]
        if missing:
            raise ValueError(f"{cls.__name__}.BUDGETS[{name!r}] lacks fields {missing}")
        return cls(**values)

    @classmethod
    def fields_doc(cls) -> dict[str, str]:
        """Field name -> the docstring written under it (base classes' fields first; "" if none)."""
        docs: dict[str, str] = {}
        for klass in reversed(cls.__mro__):
            if dataclasses.is_dataclass(klass):
                docs |= _attribute_docs(klass)
        return {f.name: docs.get(f.name, "") for f in dataclasses.fields(cls)}


def _has_default(cls: type, name: str) -> bool:
    f = cls.__dataclass_fields__[name]
    return f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING


def _attribute_docs(klass: type) -> dict[str, str]:
    """The string literals right under the annotated attributes of ``klass``'s own source."""
    try:
        source = textwrap.dedent(inspect.getsource(klass))
    except (OSError, TypeError):  # no source file (e.g. a class typed into a REPL)
        return {}
    body = ast.parse(source).body[0].body  # type: ignore[attr-defined]
    docs = {}
    for stmt, after in zip(body, body[1:]):
        if (isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name)
                and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)):
            docs[stmt.target.id] = inspect.cleandoc(after.value.value)
    return docs
