"""Learning you can watch: each chapter's "Watch it learn" agent, trained at its `test` size, ends
every seed's curve above where it began (the last tenth's success above the first tenth's) and above
Random's rate on the same tasks, and the
sentence the notebook prints is the curves' (issue 32, item 1)."""
from __future__ import annotations

import time

import numpy as np
import pytest

from vgpl_edu.experiments import WATCH, watch_function
from vgpl_edu.utils.learning_curves import LiveCurves, tenths

SEEDS = (1, 2, 3)
TEST_SECONDS = 30  # the limit per chapter (a loaded 2-core CI machine; the sizes aim at ~10 s)


@pytest.mark.parametrize("notebook", sorted(WATCH))
def test_the_live_agent_learns_in_every_seed(notebook):
    start = time.perf_counter()
    curves = watch_function(notebook)("test", seeds=SEEDS, progress=False)
    seconds = time.perf_counter() - start
    assert isinstance(curves, LiveCurves)
    assert curves.seeds == list(SEEDS)
    ends = curves.ends()
    assert all(curves.rises().values()), f"{notebook}: a seed's last tenth is not above its first: {ends}"
    assert "rose in every one of the 3 seeds" in curves.describe()
    random = curves.random_rate()
    assert all(last > random for _, last in ends.values()), f"{notebook}: a seed ends at or below Random's {random:.2f}: {ends}"
    assert seconds < TEST_SECONDS * 2, f"{notebook}: the test size took {seconds:.0f} s"


def test_describe_is_written_from_the_curves():
    x = np.arange(1, 21)
    up = np.linspace(0.0, 1.0, 20)
    flat = np.full(20, 0.3)
    curves = LiveCurves("A", x, {1: up, 2: flat}, {1: 0.1, 2: np.full(20, 0.1)}, "test", 1.0)
    assert curves.rises() == {1: True, 2: False}
    assert tenths(up) == (pytest.approx(up[:2].mean()), pytest.approx(up[-2:].mean()))
    text = curves.describe()
    assert "rose in 1 of the 2 seeds (seed 1), not in the others" in text
    assert "Random on the same tasks: 0.10" in text
    down = LiveCurves("A", x, {1: up[::-1]}, {1: 0.0}, "test", 1.0)
    assert "did not rise in any of the 1 seeds" in down.describe()
    back = LiveCurves.from_json(curves.to_json())
    assert back.rises() == curves.rises() and back.describe() == text


def test_live_curves_refuse_mismatched_seeds_and_lengths():
    with pytest.raises(ValueError, match="same seeds"):
        LiveCurves("A", [0, 1], {1: [0, 1]}, {2: 0.0}, "test", 0.0)
    with pytest.raises(ValueError, match="seed 1's curve has"):
        LiveCurves("A", [0, 1, 2], {1: [0, 1]}, {1: 0.0}, "test", 0.0)
