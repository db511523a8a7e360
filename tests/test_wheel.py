"""The wheel works outside the checkout (issue 31): `pip wheel .` of the tracked files and the companion
models wheel (`python -m vgpl_edu models-wheel`), installed into a fresh venv, give every env, `tour`,
`reproduce table5.1 --budget smoke` and a `lesson` table from the shipped models, with everything
written into the user cache and nothing inside site-packages.

The fresh venv gets the two wheels by pip (offline, `--no-deps`) and the dependencies (torch, pymunk,
...) from this test's own environment through a `.pth` line, so the test installs nothing from an index;
the package itself can only come from the wheel (the interpreter runs outside the checkout, and a
`.pth` line adds a folder without running the editable install's finder that lies there)."""
from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from vgpl_edu import paths

ROOT = Path(__file__).resolve().parents[1]
pytestmark = [pytest.mark.slow,  # builds and installs two wheels in a fresh venv: the slow lane
              pytest.mark.skipif(not (ROOT / ".git").exists(), reason="builds the wheel from a git checkout's files")]

BUILD_FILES = ("pyproject.toml", "setup.py", "README.md", "LICENSE")
BUILD_TREES = ("vgpl_edu", "data")
NOT_BUILT = ("data/models/", "data/checkpoints/")  # the models go into their own wheel; the cache into none


def _tracked_sources(dest: Path) -> None:
    """The files a wheel is built from, as git has them (tracked, or new and not ignored: no local cache,
    no local results)."""
    listed = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard", "--",
                             *BUILD_FILES, *BUILD_TREES], cwd=ROOT, check=True, capture_output=True).stdout
    for rel in filter(None, listed.decode().split("\0")):
        if rel.startswith(NOT_BUILT) or not (ROOT / rel).is_file():
            continue
        (dest / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, dest / rel)


def _files(folder: Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A fresh venv with the vgpl_edu wheel (and, after `no_models` has run, the models wheel)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src, dist = tmp / "src", tmp / "dist"
    _tracked_sources(src)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(src)],
                   check=True, capture_output=True, timeout=600)
    models = subprocess.run([sys.executable, "-m", "vgpl_edu", "models-wheel", "--out", str(dist)],
                            check=True, capture_output=True, text=True, timeout=600)
    assert "written:" in models.stdout
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    purelib = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                  check=True, capture_output=True, text=True).stdout.strip())
    (purelib / "_test_dependencies.pth").write_text("\n".join(site.getsitepackages() + [sysconfig.get_paths()["purelib"]])
                                                    + "\n")
    home, work = tmp / "home", tmp / "work"
    home.mkdir()
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("VGPL_", "PYTHON", "XDG_"))}
    env |= {"HOME": str(home), "MPLBACKEND": "Agg", "VGPL_QUIET": "1"}

    def pip_install(wheel: Path) -> None:
        subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps",
                        "--no-index", str(wheel)], check=True, capture_output=True, timeout=600)

    def run(*args: str, check: bool = True, **extra_env: str) -> subprocess.CompletedProcess:
        done = subprocess.run([str(python), *args], capture_output=True, text=True, cwd=work, env=env | extra_env,
                              timeout=600)
        if check and done.returncode:
            raise AssertionError(f"{args}: exit {done.returncode}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
        return done

    def start(*args: str) -> subprocess.Popen:
        return subprocess.Popen([str(python), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                cwd=work, env=env)

    pip_install(next(dist.glob("vgpl_edu-*.whl")))
    state = {"purelib": purelib, "home": home, "work": work, "run": run, "start": start, "dist": dist,
             "install_models": lambda: pip_install(next(dist.glob("vgpl_edu_models-*.whl")))}
    yield state


def test_the_wheel_carries_the_data_but_not_the_models_or_the_cache(installed):
    wheel = next(installed["dist"].glob("vgpl_edu-*.whl"))
    import zipfile

    names = zipfile.ZipFile(wheel).namelist()
    data = [n for n in names if n.startswith("vgpl_edu/_data/")]
    for needed in ("results/table5.1.json", "results/lesson/table3.1.json", "vln/smoke/train.json",
                   "goalgrid/maps.json", "demos/salad_0.npz", "bench/before_engine.json"):
        assert f"vgpl_edu/_data/{needed}" in data, needed
    assert not [n for n in data if n.startswith(("vgpl_edu/_data/models/", "vgpl_edu/_data/checkpoints/"))]
    assert wheel.stat().st_size < 20 * 2**20
    meta = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    assert "License-Expression: MIT" in meta and "Classifier: Programming Language :: Python :: 3.11" in meta
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)


def test_without_the_models_wheel_shipped_models_are_one_clear_line(installed):
    done = installed["run"]("-m", "vgpl_edu", "reproduce", "table5.1", "--budget", "lesson", "--models", "shipped",
                            check=False)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "the shipped models are not installed" in lines[0] and "vgpl_edu_models" in lines[0]


def test_installed_outside_the_checkout(installed):
    """Every env, tour, a smoke table and a lesson table from the shipped models; nothing inside site-packages."""
    installed["install_models"]()
    purelib, home, run = installed["purelib"], installed["home"], installed["run"]
    before = _files(purelib)

    probe = run("-c", "import json, vgpl_edu, vgpl_edu.paths as p, gymnasium as gym\n"
                      "from vgpl_edu.registration import registered_ids\n"
                      "ids = registered_ids()\n"
                      "for i in ids:\n"
                      "    env = gym.make(i); env.reset(seed=0); env.step(env.action_space.sample()); env.close()\n"
                      "print(json.dumps({'file': vgpl_edu.__file__, 'where': p.where(), 'ids': ids}))")
    found = json.loads(probe.stdout.strip().splitlines()[-1])
    assert Path(found["file"]).is_relative_to(purelib) and found["where"]["layout"] == "installed"
    assert len(found["ids"]) >= 3
    assert found["where"]["cache"] == str(home / ".cache" / "vgpl_edu" / "checkpoints")
    assert run("-m", "vgpl_edu", "--version").stdout.strip() == "vgpl_edu 0.1.0"

    # the lesson table from the shipped models (one seed, one process) runs beside the commands below
    out = home / "lesson"
    lesson = installed["start"]("-m", "vgpl_edu", "reproduce", "table6.1", "--budget", "lesson", "--models", "shipped",
                                "--seeds", "1", "--workers", "1", "--out", str(out))

    tour = home / "tour"
    run("-m", "vgpl_edu", "tour", "--out", str(tour), "--budget", "smoke")
    assert (tour / "house_map.png").exists() and (tour / "random_vs_oracle.gif").exists()

    run("-m", "vgpl_edu", "reproduce", "table5.1", "--budget", "smoke", "--workers", "1")
    written = home / ".cache" / "vgpl_edu" / "results" / "smoke" / "table5.1.json"
    assert json.loads(written.read_text())["rows"]
    assert any((home / ".cache" / "vgpl_edu" / "checkpoints").rglob("*.pt"))  # trained into the user cache

    stdout, stderr = lesson.communicate(timeout=600)
    assert lesson.returncode == 0, stdout[-3000:] + stderr[-3000:]
    ours = json.loads((out / "table6.1.json").read_text())
    committed = json.loads((paths.SHIPPED_RESULTS_DIR / "lesson" / "table6.1.json").read_text())
    assert ours["provenance"]["models"] == "shipped" and committed["provenance"]["seeds"][0] == 1
    mine = {(r["method"], r.get("split")): r for r in ours["rows"]}
    for r in committed["rows"]:  # seed 1's values: the committed table's first seed
        if "SR_seeds" in r:
            assert mine[(r["method"], r.get("split"))]["SR_seeds"] == r["SR_seeds"][:1], r["method"]

    assert _files(purelib) == before, "something was written inside site-packages"
    assert not (purelib / "data").exists() and not (purelib.parent / "data").exists()
