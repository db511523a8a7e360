"""Where things are: the one module that decides where the package reads its data and writes its files.

Two layouts (docs/ARCHITECTURE.md, "Locations"):

- **a checkout** (``vgpl_edu/`` beside ``pyproject.toml`` and ``data/``): everything under
  ``data/``, as the repository keeps it: the shipped models (``data/models``), the committed
  results (``data/results``), the datasets (``data/vln``, ``data/goalgrid``, ``data/demos``) and
  the local model cache (``data/checkpoints``, git-ignored).
- **an installed wheel**: the data comes with the package (``vgpl_edu/_data/``; the shipped models
  with the companion wheel ``vgpl_edu_models``, built by ``python -m vgpl_edu models-wheel``,
  which installs them into ``vgpl_edu/_data/models``), read only; everything the package writes
  (the model cache, results, regenerated datasets) goes to the user cache directory
  (``$XDG_CACHE_HOME/vgpl_edu``, by default ``~/.cache/vgpl_edu``).

Two environment variables move them, read once at import:

- ``VGPL_DATA``: the data folder (the layout of ``data/``: ``models/``, ``results/``, ``vln/``, ...);
  results are then written under it too.
- ``VGPL_CACHE``: the model cache (what ``data/checkpoints`` is in a checkout).
"""
from __future__ import annotations

import errno
import os
import sys
import tempfile
from pathlib import Path

DATA_ENV_VAR = "VGPL_DATA"
CACHE_ENV_VAR = "VGPL_CACHE"

PACKAGE_DIR = Path(__file__).resolve().parent  # vgpl_edu/
REPO_DIR = PACKAGE_DIR.parent  # the checkout, where there is one
IN_CHECKOUT = (REPO_DIR / "pyproject.toml").is_file() and (REPO_DIR / "data").is_dir()
PACKAGED_DATA = PACKAGE_DIR / "_data"  # an installed wheel's data (and, with vgpl_edu_models, its models)


def _env_path(name: str) -> Path | None:
    value = os.environ.get(name, "").strip()
    if not value:
        return None
    return Path(value).expanduser().resolve()  # a file or an unwritable folder is named when it is used


def user_cache_dir() -> Path:
    """The user cache directory of vgpl_edu: ``$XDG_CACHE_HOME/vgpl_edu`` (``~/.cache/vgpl_edu``),
    ``~/Library/Caches/vgpl_edu`` on macOS, ``%LOCALAPPDATA%\\vgpl_edu`` on Windows."""
    if sys.platform == "win32" and os.environ.get("LOCALAPPDATA"):
        return Path(os.environ["LOCALAPPDATA"]) / "vgpl_edu"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "vgpl_edu"
    base = os.environ.get("XDG_CACHE_HOME", "").strip()
    return (Path(base) if base else Path.home() / ".cache") / "vgpl_edu"


_DATA = _env_path(DATA_ENV_VAR)
_CACHE = _env_path(CACHE_ENV_VAR)

DATA_DIR: Path = _DATA or (REPO_DIR / "data" if IN_CHECKOUT else PACKAGED_DATA)
"""The data the package reads: shipped models, committed results, datasets."""
WRITABLE_DATA = _DATA is not None or IN_CHECKOUT
"""Whether results and regenerated datasets are written into DATA_DIR (else into the user cache)."""
MODELS_DIR: Path = DATA_DIR / "models"
"""The shipped models (``data/models``; installed: from the ``vgpl_edu_models`` wheel)."""
SHIPPED_RESULTS_DIR: Path = DATA_DIR / "results"
"""The committed results (the tables the README quotes, the ``lesson`` results the notebooks show)."""
CACHE_DIR: Path = _CACHE or (REPO_DIR / "data" / "checkpoints" if IN_CHECKOUT else user_cache_dir() / "checkpoints")
"""The local model cache: models trained here (git-ignored ``data/checkpoints`` in a checkout)."""
OUTPUT_DIR: Path = DATA_DIR if WRITABLE_DATA else user_cache_dir()
"""Where results (``results/``) and regenerated datasets (``vln/``) are written."""
RESULTS_DIR: Path = OUTPUT_DIR / "results"
"""Where ``reproduce`` writes a table by default (in a checkout: ``data/results``, the committed ones)."""


def data_file(relative: str | Path) -> Path:
    """A data file or folder by its path under ``data/``: DATA_DIR's, else (installed) one
    regenerated into the user cache, else DATA_DIR's (so a message names where it belongs)."""
    for root in (DATA_DIR, OUTPUT_DIR):
        if (root / relative).exists():
            return root / relative
    return DATA_DIR / relative


def where() -> dict[str, str]:
    """The locations in force, by name (``python -m vgpl_edu --where`` prints them)."""
    layout = ("checkout" if IN_CHECKOUT else "installed") + (f", {DATA_ENV_VAR} set" if _DATA is not None else "")
    return {"layout": layout, "data": str(DATA_DIR), "models": str(MODELS_DIR), "results (committed)":
            str(SHIPPED_RESULTS_DIR), "results (written)": str(RESULTS_DIR), "cache": str(CACHE_DIR)}


def shipped_models_missing() -> str | None:
    """Why there are no shipped models here (a sentence with the fix), or None if there are."""
    if MODELS_DIR.is_dir() and any(MODELS_DIR.iterdir()):
        return None
    if IN_CHECKOUT and _DATA is None:
        return f"the shipped models are missing from {MODELS_DIR}; restore them with `git checkout -- data/models`"
    if _DATA is not None:
        return f"{DATA_ENV_VAR}={DATA_DIR} has no models/ folder (the layout of the repository's data/)"
    return ("the shipped models are not installed: install the companion wheel "
            "(`pip install vgpl_edu_models-<version>-py3-none-any.whl`, built in a checkout with "
            "`python -m vgpl_edu models-wheel --out DIR`)")


def restore_hint(path: Path) -> str:
    """How to restore a shipped file that changed: from git in a checkout, else the companion wheel."""
    try:
        relative = Path(path).resolve().relative_to(REPO_DIR.resolve())
    except ValueError:
        relative = None
    if IN_CHECKOUT and relative is not None:
        return f"restore it with `git checkout -- {relative.as_posix()}`"
    return "reinstall the models wheel (`pip install --force-reinstall vgpl_edu_models-<version>-py3-none-any.whl`)"


def check_writable(folder: str | Path, what: str, fix: str) -> Path:
    """``folder`` created if missing and a file written and removed in it, before any work is
    spent; a ValueError naming ``what``, the folder, why, and ``fix`` otherwise."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{what} {folder} is a file, not a folder; {fix}")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".vgpl-write-check.")
        os.close(fd)
        os.unlink(tmp)
    except OSError as err:
        raise ValueError(f"{what} {folder} is not writable ({err.strerror or err}); {fix}") from None
    return folder


def os_error_line(err: OSError) -> str:
    """An OSError as one line for the command line: what failed, on which path, and the fix."""
    if err.errno is None:  # raised with a message of its own (e.g. "x is missing; regenerate it with ...")
        return str(err)
    name = err.filename if err.filename is not None else ""
    reason = err.strerror or str(err)
    fixes = {errno.EACCES: "choose a folder you can write to (--out; VGPL_CACHE for the model cache)",
             errno.EPERM: "choose a folder you can write to (--out; VGPL_CACHE for the model cache)",
             errno.EROFS: "the file system is read-only: choose another folder (--out; VGPL_CACHE)",
             errno.ENOSPC: "the disk is full: free some space or set VGPL_CACHE to another disk",
             errno.ENOENT: "check that the path exists",
             errno.ENOTDIR: "a part of the path is a file, not a folder",
             errno.EISDIR: "the path names a folder where a file was expected"}
    fix = fixes.get(err.errno, "check the path and its permissions")
    return f"{reason}: {name}; {fix}" if name else f"{reason}; {fix}"
