"""The checkpoint files: a trained model is ``name.pt`` (``torch.save`` of ``{network name: state
dict, ..., "extra": training record}``, read back with ``torch.load(..., weights_only=True)``)
beside ``name.json`` (its config and version, or the model cache's whole manifest). Both are
written to a temporary file and renamed, the ``.json`` after the ``.pt``, so a ``.json`` always
stands next to a complete ``.pt``. The model cache on top of them is `utils.checkpoint`.
"""
from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from .io import atomic_write_json, package_version

EXTRA = "extra"  # the key of the training record in a .pt (not a network name)


# ---------------------------------------------------------------- plain values
def json_form(config: Any) -> Any:
    """The JSON form of a config: a dataclass as ``asdict``, tuples as lists, numpy as Python."""
    if dataclasses.is_dataclass(config) and not isinstance(config, type):
        config = dataclasses.asdict(config)

    def default(obj: Any) -> Any:
        if isinstance(obj, (np.ndarray, np.generic)):
            return obj.tolist()
        if isinstance(obj, os.PathLike):
            return os.fspath(obj)
        raise TypeError(f"{type(obj).__name__} is not JSON-serialisable")

    try:
        return json.loads(json.dumps(config, default=default))
    except (TypeError, ValueError) as err:
        raise ValueError(f"config must be JSON-serialisable (a dataclass or dict of plain values): {err}") from None


def plain(obj: Any, where: str = "extra") -> Any:
    """``obj`` with numpy arrays as lists and numpy scalars as Python numbers, so that
    ``torch.load(..., weights_only=True)`` reads it back; a ValueError names any other type.

    Allowed: None, bool, int, float, str, bytes, torch tensors, and lists, tuples, sets and
    dicts of them.
    """
    if obj is None or isinstance(obj, (bool, int, float, str, bytes, torch.Tensor)):
        return obj
    if isinstance(obj, (np.ndarray, np.generic)):
        return plain(obj.tolist(), where)  # an object array's items are checked too
    if isinstance(obj, Mapping):
        return {plain(k, f"{where} key"): plain(v, f"{where}[{k!r}]") for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        items = [plain(v, f"{where}[{i}]") for i, v in enumerate(obj)]
        return items if isinstance(obj, list) else type(obj)(items)
    raise ValueError(f"{where}: a {type(obj).__name__} cannot be read back with weights_only=True; "
                     "store tensors, numbers, strings, lists or dicts of them")


# ---------------------------------------------------------------- the files
def _torch_bytes(obj: Any) -> bytes:
    """``torch.save`` of ``obj`` into memory: the same object gives the same bytes (saved to a file,
    the archive's inner folder is named after the file, so a temporary name changes the bytes)."""
    buffer = io.BytesIO()
    torch.save(obj, buffer)
    return buffer.getvalue()


def _atomic_torch_save(obj: Any, path: Path) -> None:
    """``torch.save`` to a temporary file in the same directory, then a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(_torch_bytes(obj))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _state_dicts(nets: Mapping[str, nn.Module | Mapping], where: str) -> dict[str, dict]:
    if not isinstance(nets, Mapping):
        raise ValueError(f"{where}: nets must be a dict of network name -> nn.Module or state dict; "
                         f"got {type(nets).__name__}")
    out = {}
    for name, net in nets.items():
        if not isinstance(name, str) or name == EXTRA:
            raise ValueError(f"{where}: network names must be strings other than {EXTRA!r}; got {name!r}")
        state = net.state_dict() if isinstance(net, nn.Module) else net
        if not (isinstance(state, dict) and all(isinstance(v, torch.Tensor) for v in state.values())):
            state = plain(state, f"{where} network {name!r}")  # else kept as is (an OrderedDict's _metadata)
        out[name] = state
    return out


def save_checkpoint(path: str | Path, nets: dict[str, nn.Module], config: Any, extra: dict | None = None) -> Path:
    """torch.save of state dicts (and ``extra``) plus a JSON of the config and version, both atomic.

    ``nets`` maps names to networks (or state dicts); numpy values in ``extra`` are stored as
    lists / Python numbers (see ``plain``).
    """
    path = Path(path)
    obj = _state_dicts(nets, str(path)) | {EXTRA: plain(extra or {})}
    meta = {"version": package_version(), "config": json_form(config)}
    _atomic_torch_save(obj, path)
    atomic_write_json(path.with_suffix(".json"), meta)
    return path


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """The state dicts of a checkpoint (weights_only); a clear ValueError if corrupt or missing."""
    path = Path(path)
    try:
        obj = torch.load(path, weights_only=True)
    except FileNotFoundError:
        raise ValueError(f"checkpoint {path} does not exist") from None
    except Exception as err:  # a truncated or foreign file
        raise ValueError(f"checkpoint {path} is corrupt or not a vgpl_edu checkpoint ({err}); "
                         "delete it (and its .json) to retrain") from None
    if not isinstance(obj, dict):
        raise ValueError(f"checkpoint {path} is not a vgpl_edu checkpoint (it holds a {type(obj).__name__}, "
                         "not a dict of state dicts); delete it (and its .json) to retrain")
    return obj


def read_checkpoint_config(path: str | Path) -> dict[str, Any]:
    """The JSON next to a checkpoint (``{"version", "config", ...}``); a ValueError if missing or corrupt."""
    meta = Path(path).with_suffix(".json")
    try:
        return json.loads(meta.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"checkpoint config {meta} does not exist") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"checkpoint config {meta} is not valid JSON ({err}); "
                         "delete it and its .pt to retrain") from None


def sha256_file(path: str | Path) -> str:
    """The sha256 hex digest of a file."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
