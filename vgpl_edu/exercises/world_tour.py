"""Exercises of notebook 00 (the world tour): SPL and the goal-pose rule.

A checker never raises on a wrong answer: it prints the first case that fails (inputs,
expected, got) and returns False; it prints "correct" and returns True when every case
matches the library. A function that still raises NotImplementedError gets a hint. Only a
`student_fn` that is not callable is an error (TypeError).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ..evaluation import EpisodeRecord
from ..evaluation import spl as _library_spl
from ..world.lattice import goal_poses as _library_goal_poses


def _require_callable(fn: Any, name: str) -> None:
    if not callable(fn):
        raise TypeError(f"{name} expects a function; got {type(fn).__name__} {fn!r}")


def _call(fn: Callable, args: tuple, kwargs: dict, case: str) -> tuple[bool, Any]:
    """(ok, result); prints what went wrong when the call raises."""
    try:
        return True, fn(*args, **kwargs)
    except NotImplementedError:
        print(f"{getattr(fn, '__name__', 'your function')} is not implemented yet: replace "
              "`raise NotImplementedError` with your code and run the cell again.")
    except Exception as err:  # a wrong answer is reported, never raised
        print(f"wrong on case {case}: your function raised {type(err).__name__}: {err}")
    return False, None


def _diagnosis(student_fn: Callable, cases: Sequence[tuple], mistakes: Mapping[str, Callable],
               same: Callable[[Any, Any], bool], copy: Callable[[tuple], tuple] = tuple) -> str:
    """The part a wrong answer gets wrong, for a checker's message: the first of `mistakes` (what is
    wrong -> the formula with that mistake, called like `student_fn`) whose value is the student's
    answer on every case of `cases` (argument tuples; `same(answer, mistake's value)`), as a line
    "what is wrong: ..."; "" where none is (or where the student's function raises). `copy` gives each
    call fresh arguments, so that a function that changes its inputs in place misleads nothing."""
    answers = []
    for args in cases:
        try:
            answers.append(student_fn(*copy(args)))
        except Exception:  # the checker has reported it already
            return ""
    for what, wrong in mistakes.items():
        try:
            if all(same(got, wrong(*copy(args))) for got, args in zip(answers, cases)):
                return f"\n  what is wrong: {what}"
        except (TypeError, ValueError, RuntimeError):  # an answer of another type or shape: not this mistake
            continue
    return ""


def _float_matches(case: str, got: Any, expected: float, label: str = "", detail: str = "") -> bool:
    """True if `got` is a float equal to `expected`; else print the case and return False."""
    try:
        value = float(got)
    except (TypeError, ValueError):
        print(f"wrong on case {case!r}: expected a float, got {got!r}")
        return False
    if not math.isclose(value, expected, rel_tol=1e-9, abs_tol=1e-12):
        print(f"wrong on case {case!r}: expected {label}{expected:.6f}, got {value:.6f}{detail}")
        return False
    return True


# ---------------------------------------------------------------------------- SPL
def _spl_cases() -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
    """(name, successes S, shortest l, taken p). Every l >= 1: an episode never starts at a goal."""
    B, I = np.array, (lambda *v: np.array(v, dtype=np.int64))  # noqa: E731
    cases = [
        ("one optimal success", B([True]), I(12), I(12)),
        ("one success, twice the shortest path", B([True]), I(10), I(20)),
        ("all failures", B([False, False, False]), I(5, 8, 13), I(500, 500, 500)),
        ("all optimal (p == l): SPL is the success rate", B([True, False, True, True]), I(4, 9, 7, 30),
         I(4, 500, 7, 30)),
        ("a mix of successes and failures", B([True, True, False, True]), I(10, 5, 7, 3), I(10, 10, 3, 12)),
        # Anderson et al. declare success within a radius of the goal, so p < l can happen;
        # the max(l, p) caps such an episode's term at 1.
        ("a success shorter than the shortest path (success radius)", B([True, True]), I(10, 8), I(6, 16)),
    ]
    rng = np.random.default_rng(2018)
    for i in range(8):
        n = int(rng.integers(1, 40))
        shortest = rng.integers(1, 60, size=n)
        taken = shortest + rng.integers(0, 200, size=n)
        cases.append((f"random {i + 1} ({n} episodes)", rng.random(n) < rng.random(), shortest, taken))
    return cases


def _reference_spl(successes, shortest, taken) -> float:
    records = [EpisodeRecord(episode=i, seed=0, target="", success=bool(s), steps=int(p), min_steps=int(l),
                             total_reward=0.0, discounted_reward=0.0)
               for i, (s, l, p) in enumerate(zip(successes, shortest, taken))]
    return _library_spl(records)


def check_spl(student_spl: Callable) -> bool:
    """Check `student_spl(successes, shortest, taken) -> float` against `vgpl_edu.evaluation.spl`.

    SPL = 1/N sum_i S_i l_i / max(l_i, p_i) (Anderson et al. 2018). The inputs are numpy
    arrays of equal length N: successes (bool), shortest path lengths l (int >= 1) and the
    steps actually taken p (int).
    """
    _require_callable(student_spl, "check_spl")
    cases = _spl_cases()
    for name, s, l, p in cases:
        ok, got = _call(student_spl, (s.copy(), l.copy(), p.copy()), {}, repr(name))
        if not ok:
            return False
        shown = "" if len(s) > 6 else f"\n  S = {s.astype(int).tolist()}, l = {l.tolist()}, p = {p.tolist()}"
        if not _float_matches(name, got, _reference_spl(s, l, p), detail=shown):
            return False
    print(f"correct: your SPL matches vgpl_edu.evaluation.spl on all {len(cases)} cases")
    return True


# ---------------------------------------------------------------------------- goal poses
def _goal_cases() -> list[tuple[str, np.ndarray, int]]:
    """(name, areas, k): target areas in pixels per pose."""
    I = lambda *v: np.array(v, dtype=np.int32)  # noqa: E731
    cases = [
        ("distinct areas", I(0, 3, 9, 8, 1, 7, 2, 5), 5),
        ("ties at the 5th largest area: every tied pose is a goal", I(4, 4, 4, 4, 4, 4, 1, 0), 5),
        ("ties above the threshold", I(0, 9, 9, 9, 2, 6, 6, 1, 0), 5),
        ("fewer than 5 poses see the target: every pose that sees it is a goal", I(0, 0, 2, 0, 1, 0, 0, 0), 5),
        ("the target is never seen: no goal pose", I(0, 0, 0, 0, 0, 0), 5),
        ("fewer poses than k", I(3, 0, 5), 5),
        ("k = 1", I(0, 3, 9, 8, 9, 7), 1),
        ("k = 3", I(10, 0, 30, 20, 20, 5), 3),
    ]
    rng = np.random.default_rng(5)
    for i in range(4):
        n = int(rng.integers(5, 300))
        areas = np.where(rng.random(n) < 0.7, 0, rng.integers(1, 50, size=n)).astype(np.int32)
        cases.append((f"random {i + 1} ({n} poses)", areas, 5))
    return cases


def _house_cases(house_seed: int, targets: int = 3) -> list[tuple[str, np.ndarray, int]]:
    """The target areas over every lattice pose of a generated house (the envs' cached table)."""
    from ..envs.context import WorldContext
    from ..world.camera import CameraConfig
    from ..world.catalog import label_of
    from ..world.generate import generate_house
    from ..world.physics import MotionConfig

    house = generate_house(house_seed)
    ctx = WorldContext.get(house, "nav6", MotionConfig(), CameraConfig())
    return [(f"house {house_seed}, target {name!r} ({len(ctx.lattice)} poses)",
             np.array(ctx.table.areas[:, label_of(name)]), 5) for name in house.categories[:targets]]


def check_goal_poses(student_fn: Callable, house_seed: int | None = 0) -> bool:
    """Check `student_fn(areas, k=5) -> pose ids` against `vgpl_edu.world.lattice.goal_poses`.

    The rule (chapter 2): the goal poses are those whose target area is at least the k-th
    largest area over the house, and above zero. `areas` is an int array (pixels per pose);
    the ids may come in any order. `house_seed`: also check a generated house's areas
    (None: the hand-made cases only).
    """
    _require_callable(student_fn, "check_goal_poses")
    cases = _goal_cases()
    if house_seed is not None:
        cases += _house_cases(house_seed)
    for name, areas, k in cases:
        ok, got = _call(student_fn, (areas.copy(),), {"k": k}, repr(name))
        if not ok:
            return False
        expected = _library_goal_poses(areas, k)
        try:
            ids = np.sort(np.asarray(got).ravel().astype(np.int64)) if np.size(got) else np.zeros(0, np.int64)
        except (TypeError, ValueError):
            print(f"wrong on case {name!r}: expected an array of pose ids, got {got!r}")
            return False
        if not np.array_equal(ids, expected):
            shown = f"\n  areas = {areas.tolist()}, k = {k}" if areas.size <= 12 else ""
            print(f"wrong on case {name!r}: expected pose ids {expected.tolist()}, got {ids.tolist()}{shown}")
            return False
    print(f"correct: your goal poses match vgpl_edu.world.lattice.goal_poses on all {len(cases)} cases")
    return True
