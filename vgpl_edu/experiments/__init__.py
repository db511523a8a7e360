"""One module per dissertation table; `python -m vgpl_edu reproduce <table>` runs one.

Each experiment module defines `NAME`, `DESCRIPTION`, `DISSERTATION` (the dissertation's rows)
and `run(budget, options) -> (rows, seeds)` (our rows; a third item, a dict, adds keys to the JSON,
e.g. an ablation's rows; `options`, a `RunOptions`, gives the training seeds and where the
trainings run), and may define `format(result) -> str` for its printed report (else ours beside
the dissertation's, `side_by_side`). `reproduce()` times it, writes `data/results/<name>.json`
(`paper`; `data/results/<budget>/<name>.json` at another budget) with provenance, and returns our
table beside the dissertation's; `shown_result` is what a notebook shows (the committed result of
its budget unless asked to re-test).
Later chapters add their tables to `EXPERIMENTS`.
"""
from __future__ import annotations

import importlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

from .. import paths
from ..budget import get_budget
from ..evaluation import SummaryTable
from ..utils import checkpoint
from ..utils.executor import check_executor
from ..utils.io import atomic_write_json, provenance, source_state

EXPERIMENTS: dict[str, str] = {  # table name -> "module" or "module:object" with NAME, DESCRIPTION, DISSERTATION, run
    "table2.1": "vgpl_edu.experiments.reward_from_vision:TABLE_2_1",
    "table3.1-baselines": "vgpl_edu.experiments.world_tour",  # the tour's Oracle / Random check in house 0
    "table3.1": "vgpl_edu.experiments.hiem:TABLE_3_1",
    "table3.2": "vgpl_edu.experiments.hiem:TABLE_3_2",
    "table4.1": "vgpl_edu.experiments.approach:TABLE_4_1",
    "table4.2": "vgpl_edu.experiments.approach:TABLE_4_2",
    "table4.3": "vgpl_edu.experiments.approach:TABLE_4_3",
    "table4.4": "vgpl_edu.experiments.approach:TABLE_4_4",
    "fig4.6": "vgpl_edu.experiments.approach:FIG_4_6",
    "fig4.8": "vgpl_edu.experiments.approach:FIG_4_8",
    "table5.1": "vgpl_edu.experiments.goal_grid:TABLE_5_1",
    "table5.3": "vgpl_edu.experiments.goal_grid:TABLE_5_3",
    "table5.4": "vgpl_edu.experiments.goal_grid:TABLE_5_4",
    "table5.5": "vgpl_edu.experiments.grg_search:TABLE_5_5",
    "table5.6": "vgpl_edu.experiments.grg_search:TABLE_5_6",
    "fig5.6": "vgpl_edu.experiments.grg_search:FIG_5_6",
    "demo-graph": "vgpl_edu.experiments.demo_graph:DEMO_GRAPH",
    "table6.1": "vgpl_edu.experiments.vln:TABLE_6_1",
    "tradeoff": "vgpl_edu.experiments.tradeoff:TRADEOFF",  # chapter 7: optimality vs generalizability, from the committed tables
}
WATCH: dict[str, str] = {  # notebook -> "module:function" of its "Watch it learn" cell (`utils.learning_curves`)
    "01_reward_from_vision": "vgpl_edu.experiments.reward_from_vision:watch_it_learn",
    "02_hiem": "vgpl_edu.experiments.hiem:watch_it_learn",
    "03_generalizable_approach": "vgpl_edu.experiments.approach:watch_it_learn",
    "04_goals_relational_graph": "vgpl_edu.experiments.goal_grid:watch_it_learn",
    "04b_grg_object_search": "vgpl_edu.experiments.grg_search:watch_it_learn",
    "05_human_priors": "vgpl_edu.experiments.vln:watch_it_learn",
}
"""Each function is `watch_it_learn(size="lesson", seeds=(1, 2, 3), progress=None) -> LiveCurves`: a small
agent of the chapter trained now, per seed, beside Random on the same tasks. `size` is a budget name
(smoke: a few seconds, a curve that need not rise; lesson and paper: at most 2 minutes on 2 cores, one
progress bar) or "test", the size where the curve rises in every seed, at most 30 s
(`tests/test_watch_it_learn.py`)."""
WATCH_SIZES = ("smoke", "lesson", "paper", "full", "test")


def watch_function(notebook: str):
    """The "Watch it learn" function of a notebook (`WATCH`)."""
    if notebook not in WATCH:
        raise ValueError(f"no 'Watch it learn' cell for {notebook!r}; the notebooks with one: {', '.join(WATCH)}")
    module, _, name = WATCH[notebook].partition(":")
    return getattr(importlib.import_module(module), name)


KEYS = ("method", "split", "scenario")  # what identifies a row; the other fields are metrics

RESULTS_DIR = paths.SHIPPED_RESULTS_DIR  # the committed results (data/results; `vgpl_edu.paths`)


@dataclass(frozen=True)
class RunOptions:
    """A run's training seeds and where its trainings run (the executor and the workers do not
    change the rows; the seeds do)."""

    executor: str = "local"
    """"local" (worker processes on this machine) or "ray" (Ray tasks; `vgpl_edu.utils.executor`)"""
    workers: int | None = None
    """local worker processes (default: one per core, at most 2), or the CPUs of a local Ray instance"""
    seeds: tuple[int, ...] | None = None
    """training seeds, one model per (method, seed); None: the budget's (the dissertation's 1, 5, 13,
    45, 99 at `paper`). Only for tables whose module sets TRAINING_SEEDS = True."""
    models: str | None = None
    """where trained models come from: "auto" (shipped if they match, else the local cache, trained
    if missing), "shipped" (the committed models only, nothing trains) or "train" (the local cache,
    trained if missing); None: ``$VGPL_MODELS``, else "auto" (`vgpl_edu.utils.checkpoint`)"""

    def __post_init__(self) -> None:
        check_executor(self.executor, self.workers)
        object.__setattr__(self, "models", checkpoint.get_models_source(self.models))
        if self.seeds is not None:
            seeds = tuple(self.seeds)
            if not seeds or any(not isinstance(x, int) or isinstance(x, bool) or x < 0 for x in seeds):
                raise ValueError(f"seeds must be non-negative integers; got {self.seeds!r}")
            if len(set(seeds)) != len(seeds):
                raise ValueError(f"seeds must differ from each other; got {self.seeds!r}")
            object.__setattr__(self, "seeds", seeds)


def load(name: str):
    """The experiment module of a table name; a clear ValueError for an unknown one."""
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown table {name!r}; available: {', '.join(sorted(EXPERIMENTS))}")
    module, _, attr = EXPERIMENTS[name].partition(":")
    module = importlib.import_module(module)
    return getattr(module, attr) if attr else module


def reproduce(name: str, budget: str | None = None, out_dir: str | Path | None = None,
              options: RunOptions | None = None, ship: bool = False) -> dict:
    """Run one table at a budget, write its JSON (atomically; into `out_dir`, by default
    `result_path`: in a checkout where the committed result of that budget lies) and return it.
    The folders it will write are checked first (`check_locations`).

    `options.models` says where the trained models come from (`RunOptions`). With `ship`, the
    models the run used are then shipped (`checkpoint.ship`: float16, under `data/models/`) and
    the table is tested again from the shipped files, so the JSON written is exactly what
    `--models shipped` writes later (a module with `train_models(budget, options)` only trains
    before shipping, so its table is tested once)."""
    module = load(name)
    budget = get_budget(budget)
    options = options or RunOptions()
    if options.seeds is not None and not getattr(module, "TRAINING_SEEDS", False):
        raise ValueError(f"{name} does not take training seeds yet (it trains one model per method); "
                         f"leave out --seeds")
    if ship and options.models == "shipped":
        raise ValueError("ship: the models must come from training (--models auto or train), not from the shipped ones")
    path = Path(out_dir) / f"{name}.json" if out_dir else result_path(name, budget)
    check_locations(path.parent, ship)  # an unwritable folder is found now, not after the training
    state = source_state()  # the code the run starts from, whatever changes while it runs
    start = time.perf_counter()
    checkpoint.forget_used()
    with checkpoint.models_source(options.models):
        if ship and hasattr(module, "train_models"):  # train (or find) every model; the test runs once, below
            module.train_models(budget, options)
        else:
            rows, seeds, *extra = module.run(budget, options)  # an optional third item: more keys for the JSON
    models = options.models
    if ship:
        shipped = [checkpoint.ship(e, checkpoint.shipped_folder(e.path.parent)) for e in checkpoint.used_entries()
                   if not e.shipped]
        print(f"shipped {len(shipped)} models under {checkpoint.SHIPPED_DIR}")
        start = time.perf_counter()  # the JSON's wall time: the re-test from the shipped models
        with checkpoint.models_source("shipped"):
            rows, seeds, *extra = module.run(budget, options)
        models = "shipped"
    wall = time.perf_counter() - start
    result = {"table": name, "description": module.DESCRIPTION, "rows": rows, **(extra[0] if extra else {}),
              "dissertation": module.DISSERTATION,
              "provenance": provenance(budget, seeds, round(wall, 2), state) | {"models": models}}
    atomic_write_json(path, result)
    result["path"] = str(path)
    return result


def check_locations(out: Path, ship: bool = False) -> None:
    """Before a run spends any time: the result's folder, the model cache and (``ship``) the
    shipped models' folder are writable folders; a ValueError names the one that is not and the fix."""
    paths.check_writable(out, "the output folder", "give --out a folder you can write to")
    paths.check_writable(checkpoint.CHECKPOINTS_DIR, "the model cache",
                         f"set {paths.CACHE_ENV_VAR} to a folder you can write to")
    if ship:
        if not paths.WRITABLE_DATA:
            raise ValueError("--ship writes the shipped models into a checkout's data/models (or VGPL_DATA's "
                             "models/); this is an installed copy")
        paths.check_writable(checkpoint.SHIPPED_DIR, "the shipped models' folder", "ship from a checkout you can write to")


def result_path(name: str, budget: str | None = None) -> Path:
    """Where `reproduce` writes a table by default: in a checkout where its committed result lies
    (`committed_path`), installed under the user cache (`vgpl_edu.paths.RESULTS_DIR`)."""
    return _table_file(paths.RESULTS_DIR, name, budget)


def committed_path(name: str, budget: str | None = None) -> Path:
    """Where the committed result of a table at a budget lies: `data/results/<name>.json` for
    `paper` (the tables the README quotes), `data/results/<budget>/<name>.json` for another budget
    (the `lesson` results the notebooks show, re-tested from the shipped `lesson` models)."""
    return _table_file(RESULTS_DIR, name, budget)


def _table_file(root: Path, name: str, budget: str | None) -> Path:
    """`root/<name>.json` at `paper`, `root/<budget>/<name>.json` at another budget."""
    budget = get_budget(budget)
    return root / f"{name}.json" if budget == "paper" else root / budget / f"{name}.json"


def shown_result(name: str, budget: str | None = None, retest: bool = False) -> tuple[dict | None, str]:
    """The result a notebook shows for a table, and a line saying which it is.

    - `smoke` (the tests): the committed `paper` result, nothing run;
    - `lesson` or `paper`: the committed result of that budget (`committed_path`: written by
      `reproduce --models shipped` from the shipped models, so a re-test gives the same rows), or,
      with `retest` or where none is committed, the table run now into a temporary folder (from the
      shipped models where they match this code, else trained);
    - `full`: run now.
    """
    import tempfile

    budget = get_budget(budget)
    path = committed_path(name, "paper" if budget == "smoke" else budget)
    if budget == "smoke" or (budget != "full" and not retest and path.exists()):
        if not path.exists():
            return None, f"budget {budget!r}: NOTHING WAS RUN NOW, and there is no committed result ({path})"
        result = json.loads(path.read_text())
        p = result["provenance"]
        return result, (f"budget {budget!r}: NOTHING WAS RUN NOW; showing the committed result "
                        f"{path.relative_to(RESULTS_DIR.parent)} (budget {p['budget']}, models {p.get('models')}, "
                        f"commit {str(p.get('commit'))[:7]})"
                        + ("" if budget == "smoke" else "; retest=True runs it now"))
    start = time.perf_counter()
    result = reproduce(name, budget, out_dir=tempfile.mkdtemp())
    return result, f"run now at budget {budget!r} in {time.perf_counter() - start:.0f} s"


def full_estimate(name: str) -> dict:
    """The estimated core-hours of a table at the `full` budget, from the measured `paper`
    training times (the table module's `full_estimate`; `reproduce <table> --budget full
    --estimate`). A ValueError for a table that does not train or has no estimate."""
    module = load(name)
    if not hasattr(module, "full_estimate"):
        raise ValueError(f"{name} has no full-budget estimate (it trains nothing, or its paper sizes are the full ones)")
    path = RESULTS_DIR / f"{name}.json"
    result = json.loads(path.read_text()) if path.exists() else None
    return module.full_estimate(result)


def side_by_side(result: dict, columns: tuple[str, ...]) -> SummaryTable:
    """Our rows and the dissertation's in one table ("ours" / "(diss.)" per metric)."""
    key = lambda r: tuple(r.get(k) for k in KEYS)  # noqa: E731
    theirs = {key(r): r for r in result["dissertation"]}
    keys = [k for k in KEYS if any(k in r for r in result["rows"])]
    rows = []
    for r in result["rows"]:
        row = {k: r[k] for k in keys}
        for c in columns:
            row[c] = r.get(c)
            ref = theirs.get(key(r), {}).get(c)
            row[f"{c} (diss.)"] = float("nan") if ref is None else ref
        rows.append(row)
    cols = keys + [x for c in columns for x in (c, f"{c} (diss.)")]
    return SummaryTable(rows, columns=cols)
