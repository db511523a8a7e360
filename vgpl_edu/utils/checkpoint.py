"""Checkpoints and the model cache: a trained model is a file keyed by its config, valid while its code computes the same thing.

A checkpoint is two files side by side (`utils.checkpoint_files`): ``name.pt`` (the state dicts
and the training record) and ``name.json``, for the cache the whole meta record (config, trainer
family and its probe's fingerprint, seed, training time, git commit, torch version, CPU, ...).

``ModelCache.get_or_train(name, config, family, train)`` loads the model trained with this config
by code that still computes the same thing, or trains and saves it. ``family`` is the trainer's
`vgpl_edu.utils.validity.Family`: a model is valid while its family's probe gives the fingerprint
its manifest recorded (the same parsed source is accepted at once), so a comment, docstring,
rename or move retrains nothing and an edit to what the trainer computes retrains its models
(``docs/ARCHITECTURE.md``, "Validity").

Shipped models. The models behind the committed tables (and the ``lesson`` models the notebooks
use) are committed under ``data/models/<experiment>/<budget>/`` (``ship``): the same two files,
the state dicts stored as float16, and the ``.json`` (the manifest) adding the file's sha256 and
size. A cache made with ``shipped=`` a folder looks there first; where it looks is the *models
source* (``get_models_source``, ``$VGPL_MODELS``, ``reproduce --models``):

- ``auto`` (the default): a shipped model whose config matches and which is valid, else the
  local cache, trained if missing; so a notebook finds trained agents at once, and a change to
  what a family computes retrains its models, saying why in one line (`report_stale`);
- ``shipped``: shipped models only, matched by config; a model whose family computes something
  else now is used with a warning, a missing one is an error, nothing trains (``reproduce
  --models shipped`` re-tests the committed tables in minutes);
- ``train``: the local cache only (trained if missing), the shipped models ignored.
"""
from __future__ import annotations

import datetime
import hashlib
import json
import os
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from torch import nn

from .. import paths
from . import validity
from .io import atomic_write_json, package_version, source_state
from .checkpoint_files import (EXTRA, _atomic_torch_save, _state_dicts, _torch_bytes, json_form, load_checkpoint,
                               plain, read_checkpoint_config, sha256_file)
from .validity import Family

MODEL_SOURCES = ("auto", "shipped", "train")
MODELS_ENV_VAR = "VGPL_MODELS"
CHECKPOINTS_DIR = paths.CACHE_DIR  # the local caches (data/checkpoints, git-ignored; `vgpl_edu.paths`)
SHIPPED_DIR = paths.MODELS_DIR  # the committed models (data/models)
MAX_SHIPPED_BYTES = 5 * 2**20  # no shipped file over 5 MB


def get_models_source(source: str | None = None) -> str:
    """Where models come from: ``source`` if given, else ``$VGPL_MODELS``, else ``"auto"``
    (see the module docstring); a ValueError names an unknown value."""
    value = source if source is not None else (os.environ.get(MODELS_ENV_VAR, "").strip() or "auto")
    name = value.strip().lower()
    if name not in MODEL_SOURCES:
        where = "argument" if source is not None else MODELS_ENV_VAR
        raise ValueError(f"models must be one of {', '.join(map(repr, MODEL_SOURCES))}; got {value!r} (from {where})")
    return name


@contextmanager
def models_source(source: str) -> Iterator[str]:
    """``with models_source("shipped"):`` every cache in this process (and the worker processes
    started inside) takes its models from there; the old setting comes back afterwards."""
    name = get_models_source(source)
    old = os.environ.get(MODELS_ENV_VAR)
    os.environ[MODELS_ENV_VAR] = name
    try:
        yield name
    finally:
        if old is None:
            os.environ.pop(MODELS_ENV_VAR, None)
        else:
            os.environ[MODELS_ENV_VAR] = old


# ---------------------------------------------------------------- the model cache
def _check_family(family: Any) -> Family:
    if not isinstance(family, Family):
        raise ValueError(f"family must be a vgpl_edu.utils.validity.Family (the trainer and its probe); "
                         f"got {type(family).__name__}")
    return family


_STALE: dict[str, tuple[str, str, float | None]] = {}  # .pt path -> (family id, why, recorded train seconds)


def report_stale(out=None) -> list[str]:
    """Print one line per family whose models were found stale since the last report (why, how
    many models, about how long their recorded trainings took) and forget them; the lines.
    The executor calls it before it trains (`vgpl_edu.utils.executor.run_jobs`)."""
    by_family: dict[str, list] = {}
    for family, why, seconds in _STALE.values():
        by_family.setdefault(family, [why, 0, 0.0])
        by_family[family][1] += 1
        by_family[family][2] += seconds or 0.0
    _STALE.clear()
    if os.environ.get("VGPL_QUIET"):  # a worker process: the caller reported them
        return []
    lines = []
    for family, (why, count, seconds) in sorted(by_family.items()):
        took = f"about {seconds / 60:.0f} min" if seconds >= 60 else f"about {seconds:.0f} s"
        lines.append(f"retraining {count} model{'s' * (count != 1)} of {why}; their trainings took {took} "
                     "(--models shipped uses them anyway)")
    for line in lines:
        print(line, file=out or sys.stderr, flush=True)
    return lines


@dataclass
class CacheEntry:
    """A model of the cache: its state dicts, training record and meta."""

    path: Path  # root/name.pt
    state: dict[str, dict]  # state dicts by network name, as saved
    extra: dict  # the training record train() returned (curves, GRG counts, ...)
    meta: dict  # name, config, family, probe, seed, train_seconds, commit, dirty, version, torch, cpu, date
    trained: bool  # True if this call trained it, False if it was loaded
    shipped: bool = False  # True if it was read from the shipped models (data/models)

    def load_into(self, net: nn.Module, key: str = "net") -> nn.Module:
        """``net.load_state_dict(state[key])``; returns ``net.eval()``. A ValueError names the
        file and the key when the key is missing or the shapes do not match."""
        if key not in self.state:
            raise ValueError(f"checkpoint {self.path} has no network {key!r}; it holds {sorted(self.state)}")
        try:
            net.load_state_dict(self.state[key])
        except RuntimeError as err:
            raise ValueError(f"checkpoint {self.path}: network {key!r} does not fit "
                             f"{type(net).__name__}: {err}") from None
        return net.eval()


_USED: dict[str, "CacheEntry"] = {}  # the entries this process looked up or trained, by .pt path (for ship)


def used_entries() -> list[CacheEntry]:
    """The cache entries this process has returned since ``forget_used()`` (what ``reproduce --ship`` ships)."""
    return list(_USED.values())


def forget_used() -> None:
    """Start a new record of the entries used (``reproduce`` calls it at the start of a run)."""
    _USED.clear()


def shipped_folder(cache_folder: str | Path) -> Path:
    """Where a local cache folder's models are shipped: ``data/checkpoints/X`` -> ``data/models/X``;
    a ValueError for a folder outside ``CHECKPOINTS_DIR``."""
    try:
        return SHIPPED_DIR / Path(cache_folder).resolve().relative_to(CHECKPOINTS_DIR.resolve())
    except ValueError:
        raise ValueError(f"only models of the package's caches (under {CHECKPOINTS_DIR}) are shipped; "
                         f"got {cache_folder}") from None


def _as_float32(state: dict) -> dict:
    """A shipped (float16) state dict back in float32, as the networks were trained."""
    return {k: v.float() if isinstance(v, torch.Tensor) and v.dtype == torch.float16 else v for k, v in state.items()}


class ModelCache:
    """Trained models under one folder, each ``name.pt`` + ``name.json``, keyed by config and
    valid while their family's fingerprint holds.

    ``cache = ModelCache("data/checkpoints/goalgrid/lesson", shipped="data/models/goalgrid/lesson")``;
    ``entry = cache.get_or_train("dqn", cfg, family, lambda: ({"net": net}, {"returns": curve}))``.
    With ``shipped``, the committed models there come first (module docstring: the models source).
    Two processes that miss the same name at once both train; the last rename wins, and each
    file stays whole.
    """

    def __init__(self, root: str | Path, shipped: str | Path | None = None) -> None:
        self.root = Path(root)
        self.shipped = None if shipped is None else Path(shipped)

    def __repr__(self) -> str:
        return f"ModelCache({str(self.root)!r}, shipped={None if self.shipped is None else str(self.shipped)!r})"

    def path(self, name: str) -> Path:
        """root/name.pt (a ValueError for a name that is not a plain file name)."""
        if not isinstance(name, str) or not name or name != Path(name).name or name.startswith("."):
            raise ValueError(f"name must be a plain file name without folders, e.g. 'dqn'; got {name!r}")
        return self.root / f"{name}.pt"

    def key(self, config: Any, family: Family) -> dict:
        """What a cached model must match: ``{"config": json_form(config), "family": family.id}``
        (and, checked apart, its family's fingerprint: `vgpl_edu.utils.validity.check`)."""
        return {"config": json_form(config), "family": _check_family(family).id}

    def _meta(self, name: str, folder: Path | None = None) -> dict | None:
        meta_path = ((folder or self.root) / self.path(name).name).with_suffix(".json")
        if not meta_path.exists():
            return None
        shipped = folder is not None and folder == self.shipped
        if shipped:  # a committed file: restored, not deleted
            try:
                meta = json.loads(meta_path.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
                raise ValueError(f"shipped manifest {meta_path} cannot be read ({err}); "
                                 f"{paths.restore_hint(meta_path)}") from None
        else:
            meta = read_checkpoint_config(meta_path)
        if not isinstance(meta, dict):
            fix = paths.restore_hint(meta_path) if shipped else "delete it and its .pt to retrain"
            raise ValueError(f"checkpoint config {meta_path} is not a JSON object; {fix}")
        return meta

    def _valid(self, path: Path, meta: dict, family: Family) -> tuple[bool, str]:
        """Whether a model of this config was trained by code that computes what `family`'s does now."""
        ok, why = validity.check(meta.get("probe"), family)
        if not ok:
            _STALE[str(path)] = (family.id, why, meta.get("train_seconds"))
        return ok, why

    def _shipped_entry(self, name: str, family: Family, key: dict, source: str) -> CacheEntry | None:
        """The shipped model of this name and config, valid (or, with ``shipped``, used anyway
        with a warning), its file checked against its manifest."""
        meta = self._meta(name, self.shipped)
        if meta is None or meta.get("config") != key["config"]:
            return None
        path = self.shipped / f"{name}.pt"
        ok, why = self._valid(path, meta, family)
        if not ok:
            if source == "auto":
                return None
            _STALE.pop(str(path), None)
            warnings.warn(f"shipped model {name!r} ({self.shipped}) is used though {why}; its results are the "
                          "old code's", stacklevel=3)
        check_shipped(path, meta)
        obj = load_checkpoint(path)
        state = {k: _as_float32(v) for k, v in obj.items() if k != EXTRA}
        return CacheEntry(path, state, obj.get(EXTRA, {}), meta, trained=False, shipped=True)

    def lookup(self, name: str, config: Any, family: Family) -> CacheEntry | None:
        """The valid model of this config (`vgpl_edu.utils.validity`), from the models source in
        force (`get_models_source`): shipped first, then the local cache; None if absent or stale.

        A corrupt file raises a ValueError naming it (delete it to retrain); so does a shipped
        model whose hash does not match its manifest, and, with ``--models shipped``, a
        missing one.
        """
        source = get_models_source()
        key = self.key(config, family)
        path = self.path(name)  # checks the name
        if source != "train" and self.shipped is not None:
            entry = self._shipped_entry(name, family, key, source)
            if entry is not None:
                _STALE.pop(str(path), None)
                _USED[str(path)] = entry
                return entry
        if source == "shipped":
            missing = paths.shipped_models_missing()
            if missing and self.shipped is not None and self.shipped.resolve().is_relative_to(SHIPPED_DIR.resolve()):
                raise ValueError(f"models 'shipped': {missing}")
            raise ValueError(f"models 'shipped': no shipped model {name!r} with this config under "
                             f"{self.shipped or '(no shipped folder)'}; train it with --models auto (the default)")
        if not path.exists():
            return None
        meta = self._meta(name)
        if meta is None or meta.get("config") != key["config"] or not self._valid(path, meta, family)[0]:
            return None
        if not intact(path, meta):
            return None
        _STALE.pop(str(self.shipped / f"{name}.pt") if self.shipped is not None else "", None)
        obj = load_checkpoint(path)
        extra = obj.get(EXTRA, {})
        entry = CacheEntry(path, {k: v for k, v in obj.items() if k != EXTRA}, extra, meta, trained=False)
        _USED[str(path)] = entry
        return entry

    def get_or_train(self, name: str, config: Any, family: Family,
                     train: Callable[[], tuple[dict, dict]], seed: int | None = None) -> CacheEntry:
        """The cached entry, or ``train()`` timed, saved and returned (``trained=True``).

        ``train() -> (nets, extra)``: nets maps names to ``nn.Module`` or state dicts; extra is
        the training record (tensors, lists, dicts, numbers, strings). Numpy arrays and scalars
        in extra are stored as lists and Python numbers; other types raise a ValueError before
        anything is written. ``family`` is the trainer's family: its fingerprint for this
        checkout's code (`vgpl_edu.utils.validity.family_stamp`) goes into the meta. ``seed``
        is recorded in the meta. Get the models this one starts from (a pre-trained low level)
        before the call, so ``train_seconds`` times this one only.
        """
        entry = self.lookup(name, config, family)
        if entry is not None:
            return entry
        report_stale()
        path, key = self.path(name), self.key(config, family)
        probe = validity.family_stamp(family)  # the code that trains (and its upstream), before training
        commit, dirty = source_state()
        start = time.perf_counter()
        result = train()
        seconds = time.perf_counter() - start
        if not (isinstance(result, tuple) and len(result) == 2):
            raise ValueError(f"train() for {path} must return (nets, extra); got {type(result).__name__}")
        nets, extra = result
        obj = _state_dicts(nets, str(path)) | {EXTRA: plain({} if extra is None else extra)}
        meta = {"name": name, **key, "probe": probe, "seed": seed,
                "train_seconds": round(seconds, 3), "commit": commit, "dirty": bool(dirty),
                "version": package_version(), "torch": torch.__version__, "cpu": validity.cpu_name(),
                "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")}
        path.with_suffix(".json").unlink(missing_ok=True)  # no old meta stands next to the new .pt
        _atomic_torch_save(obj, path)
        meta |= {"sha256": sha256_file(path), "bytes": path.stat().st_size}  # checked on every load (`intact`)
        atomic_write_json(path.with_suffix(".json"), meta)
        # read back: a trained entry is exactly what a later lookup returns
        saved = load_checkpoint(path)
        entry = CacheEntry(path, {k: v for k, v in saved.items() if k != EXTRA}, saved[EXTRA], meta, trained=True)
        _USED[str(path)] = entry
        return entry

    def train_seconds(self, name: str) -> float | None:
        """The training wall time recorded for ``name`` (its shipped manifest, else the local
        cache's meta); None if neither has one."""
        for folder in (self.shipped, self.root):
            meta = None if folder is None else self._meta(name, folder)
            if meta is not None and meta.get("train_seconds") is not None:
                return float(meta["train_seconds"])
        return None


def intact(path: Path, meta: dict) -> bool:
    """Whether a cached model's file is the one its meta recorded (size and sha256); if not (a
    corrupt or changed file, or a meta from before the cache recorded them), one line on stderr
    says so and the model trains again."""
    if meta.get("sha256") is not None and path.stat().st_size == meta.get("bytes") \
            and sha256_file(path) == meta["sha256"]:
        return True
    why = "has no recorded sha256 (an older cache)" if meta.get("sha256") is None else \
        "does not match the sha256 recorded when it was trained (corrupt or changed)"
    print(f"warning: cached model {path} {why}: training it again", file=sys.stderr, flush=True)
    return False


# ---------------------------------------------------------------- shipping
NOT_MANIFESTS = ("probes.json", "probe_tolerance.json")  # data/models/'s JSON files that describe no model
MANIFEST_FIELDS = ("name", "config", "family", "probe", "seed", "train_seconds", "commit", "dirty", "sha256", "bytes")


def check_shipped(path: str | Path, meta: dict | None = None) -> dict:
    """A shipped model's manifest (``path``'s ``.json``) checked against its ``.pt``: every
    field of ``MANIFEST_FIELDS`` present, the size and the sha256 equal. Returns the manifest;
    a ValueError names the file and what is wrong."""
    path = Path(path)
    meta = read_checkpoint_config(path) if meta is None else meta
    missing = [f for f in MANIFEST_FIELDS if f not in meta]
    if missing:
        raise ValueError(f"shipped model {path}: its manifest {path.with_suffix('.json').name} lacks {missing}")
    if not path.exists():
        raise ValueError(f"shipped model {path} is missing (its manifest stands alone); {paths.restore_hint(path)}")
    size = path.stat().st_size
    if size != meta["bytes"] or sha256_file(path) != meta["sha256"]:
        raise ValueError(f"shipped model {path} does not match its manifest (bytes {size} vs {meta['bytes']}, "
                         f"or sha256): the file changed since it was shipped; {paths.restore_hint(path)}")
    return meta


def ship(entry: CacheEntry, dest: str | Path) -> Path:
    """Copy a cache entry to the shipped folder ``dest``: state dicts as float16 (the training
    record as it is), the manifest = its meta + sha256 + bytes. Returns the ``.pt`` path; a
    ValueError if the file would exceed ``MAX_SHIPPED_BYTES``. An entry already shipped there
    with the same config and the same fingerprint is left as it is (git keeps every version)."""
    dest = Path(dest)
    out = dest / entry.path.name
    if entry.shipped and entry.path == out:
        return out
    if out.with_suffix(".json").exists():
        old = read_checkpoint_config(out.with_suffix(".json"))
        same_probe = (old.get("probe") or {}).get("values") is not None and validity.same_fingerprint(
            old["probe"]["values"], (entry.meta.get("probe") or {}).get("values") or [])
        if old.get("config") == entry.meta.get("config") and old.get("family") == entry.meta.get("family") \
                and same_probe:
            return out
    half = {name: {k: v.half() if isinstance(v, torch.Tensor) and v.is_floating_point() else v for k, v in state.items()}
            for name, state in entry.state.items()}
    data = _torch_bytes(half | {EXTRA: entry.extra})  # the same model, the same bytes and sha256
    if len(data) > MAX_SHIPPED_BYTES:
        raise ValueError(f"{entry.path.name}: {len(data) / 2**20:.1f} MB as float16, over the {MAX_SHIPPED_BYTES >> 20} MB "
                         "a shipped model may take")
    meta = {k: v for k, v in entry.meta.items() if k not in ("sha256", "bytes", "dtype")}
    meta |= {"sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data), "dtype": "float16"}
    dest.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=dest, prefix=f".{out.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        out.with_suffix(".json").unlink(missing_ok=True)  # no old manifest stands next to the new .pt
        os.replace(tmp, out)
    finally:
        Path(tmp).unlink(missing_ok=True)
    atomic_write_json(out.with_suffix(".json"), meta)
    return out


def shipped_manifests(root: str | Path = SHIPPED_DIR) -> list[Path]:
    """The ``.pt`` files of every shipped model under ``root`` (those with a manifest beside them;
    `NOT_MANIFESTS`, the trainer families' files, aside)."""
    return sorted(p.with_suffix(".pt") for p in Path(root).rglob("*.json") if p.name not in NOT_MANIFESTS)
