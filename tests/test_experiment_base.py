"""The experiment base (vgpl_edu.experiments.base): one place for caches, seeds, jobs, kept results,
tables and claims."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from vgpl_edu.experiments import RunOptions
from vgpl_edu.experiments.base import Chapter, Table, claim, digest, find_claim, format_claims
from vgpl_edu.utils import checkpoint


def test_a_chapter_follows_the_package_roots_unless_redirected(tmp_path, monkeypatch):
    ch = Chapter("toy")
    monkeypatch.setattr(checkpoint, "CHECKPOINTS_DIR", tmp_path / "c")
    monkeypatch.setattr(checkpoint, "SHIPPED_DIR", tmp_path / "m")
    cache = ch.model_cache("smoke")
    assert (cache.root, cache.shipped) == (tmp_path / "c" / "toy" / "smoke", tmp_path / "m" / "toy" / "smoke")
    ch.checkpoints, ch.shipped = tmp_path / "elsewhere", tmp_path / "ship"
    cache = ch.model_cache("paper")
    assert (cache.root, cache.shipped) == (tmp_path / "elsewhere" / "paper", tmp_path / "ship" / "paper")
    assert ch.shipped_file("paper", "m-seed1") == tmp_path / "ship" / "paper" / "m-seed1.pt"


def test_seeds_and_where_come_from_the_run_options():
    assert Chapter.seeds((1, 5, 13)) == (1, 5, 13)
    assert Chapter.seeds((1, 5, 13), RunOptions(seeds=(7, 8))) == (7, 8)
    assert Chapter.where(None) == {}
    assert Chapter.where(RunOptions(workers=1)) == {"executor": "local", "workers": 1}


def test_kept_results_are_computed_once_per_key(tmp_path):
    ch = Chapter("toy")
    ch.checkpoints = tmp_path
    calls = []

    def compute():
        calls.append(1)
        return {"SR": 0.5}

    assert ch.cached_json("tests", "m", {"seed": 1}, compute) == {"SR": 0.5}
    assert ch.cached_json("tests", "m", {"seed": 1}, compute) == {"SR": 0.5} and len(calls) == 1
    ch.cached_json("tests", "m", {"seed": 2}, compute)  # another key: computed again
    assert len(calls) == 2 and len(list((tmp_path / "tests").glob("m-*.json"))) == 2
    a = ch.cached_arrays("views", "house0", {"h": 0}, lambda: (np.arange(3), np.ones((2, 2))))
    b = ch.cached_arrays("views", "house0", {"h": 0}, lambda: pytest.fail("recomputed"))
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert digest({"a": 1, "b": 2}) == digest({"b": 2, "a": 1}) != digest({"a": 1, "b": 3})


def test_claims_are_found_by_their_id_not_their_wording():
    found = [claim("t/above/A/B", "t", "A's SR above B's", "holds"),
             claim("t/above/A/C", "t", "A's SR above C's", "does not hold", gap=0.1)]
    assert find_claim(found, "t/above/A/C")["gap"] == 0.1
    with pytest.raises(KeyError, match="t/above/A/B, t/above/A/C"):
        find_claim(found, "t/above/A/D")
    with pytest.raises(ValueError, match="without spaces"):
        claim("A above B", "t", "A above B", "holds")
    assert format_claims(found) == "[t] A's SR above B's: holds\n[t] A's SR above C's: does not hold"
    assert format_claims(found, table=False).splitlines()[0] == "A's SR above B's: holds"


def _square(x: int) -> dict:
    return {"value": x * x}


@dataclass(frozen=True)
class _Toy(Table):
    CHAPTER = Chapter("toy")

    def default_seeds(self, budget):
        return (1, 2) if budget == "smoke" else (1, 2, 3)

    def train(self, budget, seeds, options=None):
        self.trained.append(tuple(seeds))
        return len(seeds)

    @property
    def trained(self) -> list:
        return _TRAINED

    def test_jobs(self, budget, seeds):
        return [(s,) for s in seeds]

    test_job = staticmethod(_square)

    def rows(self, budget, seeds, results):
        return [{"method": "toy", "values": [results[(s,)]["value"] for s in seeds]}], {"n": len(seeds)}


_TRAINED: list = []


def test_a_table_trains_then_tests_its_jobs_and_builds_its_rows():
    _TRAINED.clear()
    t = _Toy("toy", "a toy table", ())
    rows, seeds, extra = t.run("smoke", RunOptions(workers=1))
    assert seeds == [1, 2] and rows == [{"method": "toy", "values": [1, 4]}] and extra == {"n": 2}
    assert _TRAINED == [(1, 2)]
    rows, seeds, _ = t.run("smoke", RunOptions(workers=1, seeds=(3, 4)))
    assert rows[0]["values"] == [9, 16] and _TRAINED[-1] == (3, 4)
    assert t.train_models("paper") == 3


def test_the_full_estimate_names_a_missing_paper_model(tmp_path):
    @dataclass(frozen=True)
    class Timed(_Toy):
        CHAPTER = Chapter("timed")

        def paper_trainings(self):
            return [("m-seed1", 10.0)]

    Timed.CHAPTER.checkpoints, Timed.CHAPTER.shipped = tmp_path / "c", tmp_path / "m"
    with pytest.raises(ValueError, match="no paper model 'm-seed1' to time"):
        Timed("timed", "", ()).full_estimate()
