"""The build's one hook: the wheel carries the data an installed package reads, as ``vgpl_edu/_data/``.

``data/``'s committed results, VLN routes, grid maps, demonstrations and bench reference go into the
wheel (a few MB); the shipped models do not (170 MB: the companion wheel, ``python -m vgpl_edu
models-wheel``), nor the local cache. An editable install reads ``data/`` in place (`vgpl_edu.paths`).
Everything else is in pyproject.toml.
"""
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

DATA = Path(__file__).resolve().parent / "data"
PACKAGED = ("README.md", "results", "vln", "goalgrid", "demos", "bench")  # under data/
LEFT_OUT = ("results/smoke", "results/full")  # a local run's results (git-ignored)


class BuildWithData(build_py):
    """build_py, then data/'s packaged parts copied to vgpl_edu/_data in the build folder."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        dest = Path(self.build_lib) / "vgpl_edu" / "_data"
        missing = [name for name in PACKAGED if not (DATA / name).exists()]
        if missing:  # a wheel without them would install, then fail at the first table
            raise SystemExit(f"building vgpl_edu: data/{', data/'.join(missing)} missing beside setup.py "
                             "(build from a checkout or from the sdist, which carries them: MANIFEST.in)")
        for name in PACKAGED:
            src = DATA / name
            if src.is_file():
                (dest / name).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dest / name)
                continue
            for path in sorted(src.rglob("*")):
                rel = path.relative_to(DATA)
                if path.is_dir() or path.name.startswith(".") or any(rel.as_posix().startswith(x + "/") for x in LEFT_OUT):
                    continue
                (dest / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(path, dest / rel)


setup(cmdclass={"build_py": BuildWithData})
