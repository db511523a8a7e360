"""Result files that are never half written, and the provenance stored next to each result."""

from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

from ..paths import REPO_DIR

_REPO_DIR = REPO_DIR  # the checkout holding vgpl_edu/ (`vgpl_edu.paths`)


def _atomic_write(path: str | os.PathLike[str], write, binary: bool) -> Path:
    """Call ``write(f)`` on a temporary file in ``path``'s directory, then rename it to ``path``.

    An interrupted run leaves either the old file or the new one, never half of one.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if binary else "w", **({} if binary else {"encoding": "utf-8"})) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` via a temporary file in the same directory and a rename."""
    return _atomic_write(path, lambda f: f.write(text), binary=False)


def atomic_write_json(path: str | os.PathLike[str], obj: Any, indent: int = 2) -> Path:
    """``atomic_write_text`` of ``obj`` as JSON (with a final newline)."""
    return atomic_write_text(path, json.dumps(obj, indent=indent) + "\n")


def atomic_write_npz(path: str | os.PathLike[str], **arrays: Any) -> Path:
    """``numpy.savez`` of ``arrays`` to ``path``, never half written (as `atomic_write_text`)."""
    import numpy as np

    return _atomic_write(path, lambda f: np.savez(f, **arrays), binary=True)


def package_version() -> str:
    """The installed (or checked-out) version of vgpl_edu."""
    try:
        from vgpl_edu import __version__  # type: ignore[attr-defined]

        return str(__version__)
    except ImportError:
        pass
    try:
        return metadata.version("vgpl_edu")
    except metadata.PackageNotFoundError:
        return "0.1.0"


def _git(*args: str) -> str | None:
    """Output of ``git args`` in the package's repository, or None outside a git checkout."""
    if not (_REPO_DIR / ".git").exists():  # an installed copy, not a checkout
        return None
    try:
        out = subprocess.run(
            ["git", *args], cwd=_REPO_DIR, capture_output=True, text=True, timeout=10, check=True
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


OUTPUTS = ("data/results", "data/models")  # what the package itself writes: not "uncommitted changes" of the code


def source_state() -> tuple[str | None, bool]:
    """The git commit of the checkout and whether its tree has uncommitted changes outside the
    package's own outputs (`OUTPUTS`: the result JSONs and the shipped models that `reproduce`
    writes, so that the second table of a run, or a model trained after one was shipped, still
    reads as coming from a clean tree)."""
    excludes = [f":(exclude){path}" for path in OUTPUTS]
    return _git("rev-parse", "HEAD"), bool(_git("status", "--porcelain", "--", ".", *excludes))


def provenance(budget: str, seeds: list[int] | int, wall_time_s: float,
               state: tuple[str | None, bool] | None = None) -> dict[str, Any]:
    """Where a result came from: budget, seeds, package version, git commit, machine, date.
    `state`: the `source_state()` taken when the run began (else it is read now)."""
    commit, dirty = source_state() if state is None else state
    return {
        "budget": budget,
        "seeds": seeds,
        "version": package_version(),
        "commit": commit or "unknown",
        "dirty": bool(dirty),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "wall_time_s": round(float(wall_time_s), 3),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
