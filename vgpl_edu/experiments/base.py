"""What every chapter's experiment module shares, written once (docs/ARCHITECTURE.md, "Where a
chapter's code goes"):

- `Chapter`: a chapter's folders (its local model cache under ``data/checkpoints/<folder>`` and
  its shipped models under ``data/models/<folder>``), the model cache of a budget, the training
  seeds of a run, where a run's jobs go (the executor and workers of its `RunOptions`), and
  results kept on disk under a digest of what they depend on (test metrics, rendered views).
- `Table`: one table of a chapter. A chapter declares its training (`train`, the models in the
  order they must train), its test jobs (`test_jobs` / `test_job`), its rows (`rows`) and its
  claims (`claims`); the base runs them (`run`), trains what `reproduce --ship` ships
  (`train_models`), estimates the `full` budget's cost from the shipped `paper` training times
  (`full_estimate`) and prints the report (`format`).
- Claims: `claim()` gives each a stable id (e.g. ``"table3.1/spl_above/HIEM/DQN"``) that tests and
  notebooks look claims up by (`find_claim`), never by their wording; `format_claims` prints them.

Tests redirect a chapter's caches in one place: ``monkeypatch.setattr(module.CHAPTER,
"checkpoints", tmp)`` (and ``"shipped"``); by default both follow `utils.checkpoint`'s roots.
"""
from __future__ import annotations

import hashlib
import json
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..utils import checkpoint
from ..utils.checkpoint import ModelCache
from ..utils.executor import run_jobs
from ..utils.checkpoint_files import sha256_file
from ..utils.io import atomic_write_json, atomic_write_npz, atomic_write_text


def digest(key: Any, length: int = 16) -> str:
    """A short, stable hex digest of a JSON-able key (dict keys sorted; other objects by `str`)."""
    return hashlib.sha256(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:length]


def weights_id(net, length: int = 16) -> str:
    """A short digest of a network's weights (its state dict, by name): the identity of the model that
    what is computed from it depends on (a detector's scene tables, a frozen trunk's features)."""
    h = hashlib.sha256()
    for name, t in sorted(net.state_dict().items()):
        h.update(name.encode() + b"\0" + t.detach().contiguous().cpu().numpy().tobytes())
    return h.hexdigest()[:length]


class Chapter:
    """A chapter's model caches and its run machinery.

    ``checkpoints`` / ``shipped`` (None: ``utils.checkpoint.CHECKPOINTS_DIR / folder`` and
    ``SHIPPED_DIR / folder``, read when used) redirect the chapter's local cache and its shipped
    models, e.g. in a test."""

    def __init__(self, folder: str) -> None:
        self.folder = folder
        self.checkpoints: Path | None = None
        self.shipped: Path | None = None

    def __repr__(self) -> str:
        return f"Chapter({self.folder!r})"

    @property
    def checkpoint_root(self) -> Path:
        """The chapter's local cache: one folder per budget, plus kept results (`cached_json`)."""
        return Path(self.checkpoints) if self.checkpoints is not None else checkpoint.CHECKPOINTS_DIR / self.folder

    @property
    def shipped_root(self) -> Path:
        """The chapter's committed models: one folder per budget (`reproduce ... --ship`)."""
        return Path(self.shipped) if self.shipped is not None else checkpoint.SHIPPED_DIR / self.folder

    def model_cache(self, budget: str) -> ModelCache:
        """The models of a budget: the local cache, backed by the shipped ones (`ModelCache`)."""
        return ModelCache(self.checkpoint_root / budget, self.shipped_root / budget)

    def shipped_file(self, budget: str, name: str) -> Path:
        """Where a shipped model's weights lie (whether or not they exist)."""
        return self.shipped_root / budget / f"{name}.pt"

    @staticmethod
    def where(options=None) -> dict:
        """The executor keywords of a run's `RunOptions` (none: the default local workers)."""
        return {} if options is None else {"executor": options.executor, "workers": options.workers}

    def run_jobs(self, fn: Callable, jobs: Sequence[tuple], desc: str, options=None) -> list:
        """``[fn(*job) for job in jobs]`` on the run's executor (`utils.executor.run_jobs`)."""
        return run_jobs(fn, list(jobs), desc=desc, **self.where(options))

    @staticmethod
    def seeds(default: Iterable[int], options=None) -> tuple[int, ...]:
        """A run's training seeds: `options.seeds` (`reproduce --seeds`), else the budget's."""
        given = getattr(options, "seeds", None)
        return tuple(given) if given else tuple(default)

    def _kept(self, folder: str, kind: str, key: Any, suffix: str) -> Path:
        return self.checkpoint_root / folder / f"{kind}-{digest(key)}{suffix}"

    def cached_json(self, folder: str, kind: str, key: Any, compute: Callable[[], Any]) -> Any:
        """`compute()`'s JSON result, kept under ``checkpoint_root/folder`` by a digest of `key`
        (everything the result depends on: models, tasks, the source that computes it), so that
        tables and worker processes share one computation."""
        path = self._kept(folder, kind, key, ".json")
        if path.exists() and _intact(path):
            return json.loads(path.read_text(encoding="utf-8"))
        out = compute()
        atomic_write_json(path, out)
        _record_digest(path)
        return out

    def cached_arrays(self, folder: str, kind: str, key: Any,
                      compute: Callable[[], tuple[np.ndarray, ...]]) -> tuple[np.ndarray, ...]:
        """`compute()`'s arrays, kept as one ``.npz`` like `cached_json`."""
        path = self._kept(folder, kind, key, ".npz")
        if path.exists() and _intact(path):
            with np.load(path) as f:
                return tuple(f[f"a{i}"] for i in range(len(f.files)))
        arrays = tuple(compute())
        atomic_write_npz(path, **{f"a{i}": a for i, a in enumerate(arrays)})
        _record_digest(path)
        return arrays


def _digest_path(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def _record_digest(path: Path) -> None:
    """A kept file's sha256 beside it (``name.sha256``), checked when it is read (`_intact`)."""
    atomic_write_text(_digest_path(path), sha256_file(path) + "\n")


def _intact(path: Path) -> bool:
    """Whether a kept file is the one written (its recorded sha256); if not, one line on stderr
    and it is computed again."""
    digest = _digest_path(path)
    if digest.exists() and digest.read_text(encoding="utf-8").strip() == sha256_file(path):
        return True
    why = "has no recorded sha256" if not digest.exists() else "does not match its recorded sha256 (corrupt or changed)"
    print(f"warning: cached result {path} {why}: computing it again", file=sys.stderr, flush=True)
    return False


# ---------------------------------------------------------------- claims
VERDICTS = ("holds", "not separated at this budget", "does not hold")


def claim(claim_id: str, table: str, text: str, verdict: str, **fields: Any) -> dict:
    """One claim of the dissertation, judged on our rows: ``{"id", "table", "claim", "verdict",
    **fields}``. `claim_id` is stable ("table3.1/spl_above/HIEM/DQN"): tests and notebooks find a
    claim by it (`find_claim`), so its wording may change freely."""
    if not claim_id or " " in claim_id:
        raise ValueError(f"a claim id is a short key without spaces; got {claim_id!r}")
    return {"id": claim_id, "table": table, "claim": text, "verdict": verdict, **fields}


def find_claim(claims: Iterable[Mapping], claim_id: str) -> Mapping:
    """The claim with this id; a KeyError lists the ids there are."""
    found = {c.get("id"): c for c in claims}
    if claim_id not in found:
        raise KeyError(f"no claim {claim_id!r}; the claims are: {', '.join(map(str, found))}")
    return found[claim_id]


def format_claims(claims: Iterable[Mapping], table: bool = True) -> str:
    """One line per claim: ``[table] claim: verdict``."""
    return "\n".join((f"[{c['table']}] " if table and c.get("table") else "") + f"{c['claim']}: {c['verdict']}"
                     for c in claims)


# ---------------------------------------------------------------- tables
@dataclass(frozen=True)
class Table:
    """One table of a chapter; subclasses declare what differs (see the module docstring).

    A subclass sets the class attribute ``CHAPTER`` and overrides `default_seeds`, `train`,
    `test_jobs`, `test_job` and `rows`; `model_names` and `paper_ratio` where it ships models
    and estimates the `full` budget; `claims` where the table states any."""

    TRAINING_SEEDS: ClassVar[bool] = True  # `reproduce --seeds` sets its training seeds
    CHAPTER: ClassVar[Chapter]

    NAME: str
    DESCRIPTION: str
    DISSERTATION: tuple

    # -- what a chapter declares
    def default_seeds(self, budget: str) -> Sequence[int]:
        """The budget's training seeds for this table (its `Scale`)."""
        raise NotImplementedError(f"{type(self).__name__} must say its budget's training seeds")

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        """Train what the cache lacks, in dependency order (a model several jobs need first, once);
        return how many trained. A table without trained models trains nothing."""
        return 0

    def model_entries(self, budget: str, seeds: Sequence[int]) -> Iterable:
        """Look up every model the table uses (so that `reproduce --ship` ships them all)."""
        return ()

    def test_jobs(self, budget: str, seeds: Sequence[int]) -> list[tuple]:
        """The table's tests, each a tuple of `test_job`'s arguments."""
        raise NotImplementedError(f"{type(self).__name__} must list its test jobs")

    @staticmethod
    def test_job(*job) -> dict:
        """One test (a module-level function, so that it pickles into worker processes)."""
        raise NotImplementedError

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        """Our rows from ``{job: test_job(*job)}``, and the JSON's other keys."""
        raise NotImplementedError(f"{type(self).__name__} must build its rows")

    def claims(self, result: Mapping) -> list[dict]:
        """The dissertation's claims on a result of this table (`claim`)."""
        return []

    def paper_trainings(self) -> Iterable[tuple[str, float]]:
        """For `full_estimate`: (shipped `paper` model name, ratio of its `full` training length to
        its `paper` one) of every model the table trains at `full`."""
        raise NotImplementedError(f"{type(self).__name__} has no full-budget estimate")

    # -- what the base runs
    def seeds(self, budget: str, options=None) -> list[int]:
        """The run's training seeds: `reproduce --seeds`, else the budget's for this table."""
        return list(Chapter.seeds(self.default_seeds(budget), options))

    def train_models(self, budget: str, options=None) -> int:
        """Train (or find) every model of the table, each then looked up so that `reproduce --ship`
        ships them all; nothing is tested. Returns how many trained."""
        seeds = self.seeds(budget, options)
        trained = self.train(budget, seeds, options)
        for _ in self.model_entries(budget, seeds):
            pass
        return trained

    def run(self, budget: str, options=None) -> tuple[list[dict], list[int], dict]:
        """Our rows: the missing models trained, then every test job run on `options`' executor."""
        seeds = self.seeds(budget, options)
        self.train(budget, seeds, options)
        jobs = self.test_jobs(budget, seeds)
        results = dict(zip(jobs, self.CHAPTER.run_jobs(self.test_job, jobs, "tests", options)))
        rows, extra = self.rows(budget, seeds, results)
        return rows, seeds, extra

    def full_estimate(self, result: dict | None = None) -> dict:
        """Estimated cost at `full`: each shipped `paper` model's training time times the ratio of
        its training length (time grows about linearly with it: an estimate, not a measurement)."""
        cache, seconds, paper_seconds, trainings = self.CHAPTER.model_cache("paper"), 0.0, 0.0, 0
        for name, ratio in self.paper_trainings():
            t = cache.train_seconds(name)
            if t is None:
                raise ValueError(f"no paper model {name!r} to time: ship the paper models first "
                                 f"(`reproduce {self.NAME} --budget paper --ship`)")
            seconds, paper_seconds, trainings = seconds + t * ratio, paper_seconds + t, trainings + 1
        return {"table": self.NAME, "trainings": trainings, "paper_core_hours": round(paper_seconds / 3600, 2),
                "full_core_hours": round(seconds / 3600, 1)}
