"""The companion wheel ``vgpl_edu_models``: the shipped models, for an installed vgpl_edu.

The package's own wheel (``pip wheel .``) carries the data it reads (``vgpl_edu/_data/``: the
committed results, the VLN routes, the grid maps, the demonstrations) but not the 170 MB of
shipped models. ``python -m vgpl_edu models-wheel --out DIR`` packs those (``data/models``, as
committed) into ``vgpl_edu_models-<version>-py3-none-any.whl``, whose files install into
``vgpl_edu/_data/models/``, where an installed vgpl_edu looks for them (`vgpl_edu.paths`). It
needs nothing but the standard library and installs offline:
``pip install vgpl_edu-<version>-py3-none-any.whl vgpl_edu_models-<version>-py3-none-any.whl``.

The wheel is reproducible: the same models give the same bytes (sorted entries, a fixed date).
"""
from __future__ import annotations

import base64
import hashlib
import os
import tempfile
import zipfile
from pathlib import Path

from . import __version__, paths

DIST = "vgpl_edu_models"
INSTALL_AT = "vgpl_edu/_data/models"  # where the files go inside site-packages
DATE = (1980, 1, 1, 0, 0, 0)  # the earliest a zip stores: the same models, the same wheel


def _record_hash(data: bytes) -> str:
    return "sha256=" + base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()


def model_files(root: Path | None = None) -> list[Path]:
    """The files of the shipped models' folder that go into the wheel (temporary files aside)."""
    root = Path(root or paths.MODELS_DIR)
    return sorted(p for p in root.rglob("*") if p.is_file() and not p.name.startswith("."))


def build_models_wheel(out: str | Path, root: str | Path | None = None) -> Path:
    """Write ``vgpl_edu_models-<version>-py3-none-any.whl`` into ``out`` (atomically) from the
    shipped models under ``root`` (default `paths.MODELS_DIR`); returns its path. A ValueError
    if there are no models there or ``out`` cannot be written."""
    root = Path(root or paths.MODELS_DIR)
    files = model_files(root) if root.is_dir() else []
    if not files:
        raise ValueError(f"no shipped models under {root}: the models wheel is built in a checkout "
                         "(data/models), or with VGPL_DATA naming a folder that has models/")
    out = paths.check_writable(out, "the wheel's folder", "give --out a folder you can write to")
    dist_info = f"{DIST}-{__version__}.dist-info"
    metadata = "\n".join([
        "Metadata-Version: 2.1", f"Name: {DIST}", f"Version: {__version__}",
        "Summary: The shipped trained models of vgpl_edu (float16, a manifest each), for an installed vgpl_edu",
        "License: MIT", f"Requires-Dist: vgpl_edu=={__version__}", "", ""])
    wheel = "\n".join(["Wheel-Version: 1.0", "Generator: vgpl_edu models-wheel", "Root-Is-Purelib: true",
                       "Tag: py3-none-any", "", ""])
    target = out / f"{DIST}-{__version__}-py3-none-any.whl"
    fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{target.name}.", suffix=".tmp")
    os.close(fd)
    record = []
    try:
        with zipfile.ZipFile(tmp, "w") as z:
            def add(name: str, data: bytes) -> None:
                info = zipfile.ZipInfo(name, DATE)
                # float16 weights barely compress (13% at the fastest level): stored, they build and install at once
                info.compress_type = zipfile.ZIP_STORED if name.endswith(".pt") else zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                z.writestr(info, data)
                record.append(f"{name},{_record_hash(data)},{len(data)}")

            for path in files:
                add(f"{INSTALL_AT}/{path.relative_to(root).as_posix()}", path.read_bytes())
            add(f"{dist_info}/METADATA", metadata.encode())
            add(f"{dist_info}/WHEEL", wheel.encode())
            record.append(f"{dist_info}/RECORD,,")
            info = zipfile.ZipInfo(f"{dist_info}/RECORD", DATE)
            info.external_attr = 0o644 << 16
            z.writestr(info, "\n".join(record) + "\n", compress_type=zipfile.ZIP_DEFLATED)
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    finally:
        Path(tmp).unlink(missing_ok=True)
    return target
