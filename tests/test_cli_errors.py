"""The command line never shows a traceback for a user's mistake (issue 31): every bad value,
unwritable folder, missing file or cluster is one line, ``error: ...``, naming the problem and the
fix, with exit code 2; the folders a run writes are checked before it spends any time; every
documented environment variable is honoured or named."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

import vgpl_edu
from vgpl_edu import experiments, paths
from vgpl_edu.__main__ import main
from vgpl_edu.utils import checkpoint, executor


def run_cli(argv, capsys) -> tuple[int, str]:
    """main(argv)'s exit code and its stderr (argparse's own exits included)."""
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    return rc, capsys.readouterr().err


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "a_file.txt"
    path.write_text("not a folder")
    return path


UNWRITABLE = "/proc/vgpl-no-such-folder"  # mkdir fails there even for root


def one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, f"expected one line, got:\n{err}"
    assert lines[0].startswith("error: ") and "Traceback" not in err
    return lines[0]


CASES = {  # id -> (argv, a fragment the one line must contain)
    "tour --out unwritable": (["tour", "--out", UNWRITABLE, "--budget", "smoke"], UNWRITABLE),
    "tour --out a file": (["tour", "--out", "{file}", "--budget", "smoke"], "is a file, not a folder"),
    "tour --target unicorn": (["tour", "--out", "{tmp}", "--target", "unicorn", "--budget", "smoke"], "'unicorn'"),
    "tour --target not in the house": (["tour", "--out", "{tmp}", "--target", "bathtub", "--house", "0",
                                        "--budget", "smoke"], "house 0 has no 'bathtub'"),
    "tour --house -1": (["tour", "--out", "{tmp}", "--house", "-1"], "house must be a non-negative int"),
    "tour --house x": (["tour", "--out", "{tmp}", "--house", "x"], "argument --house"),
    "tour --budget huge": (["tour", "--out", "{tmp}", "--budget", "huge"], "budget must be one of"),
    "reproduce unknown table": (["reproduce", "table9.9"], "unknown table 'table9.9'"),
    "reproduce --out a file": (["reproduce", "table5.1", "--budget", "smoke", "--out", "{file}"],
                               "is a file, not a folder"),
    "reproduce --out unwritable": (["reproduce", "table5.1", "--budget", "smoke", "--out", UNWRITABLE],
                                   "give --out a folder you can write to"),
    "reproduce --seeds a,b": (["reproduce", "table5.1", "--seeds", "a,b"], "--seeds takes comma-separated"),
    "reproduce --seeds 1,1": (["reproduce", "table5.1", "--budget", "smoke", "--out", "{tmp}", "--seeds", "1,1"],
                              "seeds must differ"),
    "reproduce --seeds -1": (["reproduce", "table5.1", "--budget", "smoke", "--out", "{tmp}", "--seeds", "-1"],
                             "seeds must be non-negative"),
    "reproduce --workers 0": (["reproduce", "table5.1", "--workers", "0"], "argument --workers"),
    "reproduce --models cloud": (["reproduce", "table5.1", "--models", "cloud"], "argument --models"),
    "reproduce --executor slurm": (["reproduce", "table5.1", "--executor", "slurm"], "argument --executor"),
    "reproduce --ship with shipped": (["reproduce", "table5.1", "--budget", "smoke", "--out", "{tmp}", "--models",
                                       "shipped", "--ship"], "--models auto or train"),
    "reproduce --estimate without one": (["reproduce", "table3.1-baselines", "--estimate"], "has no full-budget"),
    "bench --steps 0": (["bench", "--steps", "0"], "argument --steps"),
    "vln-data --out unwritable": (["vln-data", "--budget", "smoke", "--out", UNWRITABLE], UNWRITABLE),
    "models-wheel --out a file": (["models-wheel", "--out", "{file}"], "is a file, not a folder"),
    "validity --reprobed without --stamp": (["validity", "--reprobed", "x"], "--reprobed goes with --stamp"),
    "an unknown command": (["frobnicate"], "invalid choice: 'frobnicate'"),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_a_users_mistake_is_one_line_and_exit_code_2(case, tmp_path, a_file, capsys):
    argv, fragment = CASES[case]
    argv = [a.format(file=a_file, tmp=tmp_path / "out") for a in argv]
    rc, err = run_cli(argv, capsys)
    assert rc == 2 and fragment in one_line(err), err


ENV_CASES = {  # id -> (variable, value, argv, fragment)
    "VGPL_WORKERS=abc": ("VGPL_WORKERS", "abc", ["reproduce", "table5.1", "--budget", "smoke", "--out", "{tmp}"],
                         "VGPL_WORKERS must be a positive integer"),
    "VGPL_WORKERS=0": ("VGPL_WORKERS", "0", ["reproduce", "table5.1", "--budget", "smoke", "--out", "{tmp}"],
                       "VGPL_WORKERS must be a positive integer"),
    "VGPL_MODELS=cloud": ("VGPL_MODELS", "cloud", ["reproduce", "table5.1", "--budget", "smoke", "--out", "{tmp}"],
                          "(from VGPL_MODELS)"),
    "VGPL_BUDGET=huge": ("VGPL_BUDGET", "huge", ["reproduce", "table5.1", "--out", "{tmp}"], "(from VGPL_BUDGET)"),
}


@pytest.mark.parametrize("case", ENV_CASES, ids=list(ENV_CASES))
def test_a_bad_environment_variable_is_named(case, tmp_path, monkeypatch, capsys):
    name, value, argv, fragment = ENV_CASES[case]
    monkeypatch.setenv(name, value)
    rc, err = run_cli([a.format(tmp=tmp_path / "out") for a in argv], capsys)
    assert rc == 2 and fragment in one_line(err), err


def test_vgpl_models_is_honoured_by_reproduce(tmp_path, monkeypatch, capsys):
    """`VGPL_MODELS=shipped` reaches the run when --models is left out (it used to lose to argparse's default)."""
    seen = {}

    def fake_reproduce(name, budget, out, options, ship=False):
        seen["models"] = options.models
        raise ValueError("stop here")

    monkeypatch.setattr(experiments, "reproduce", fake_reproduce)
    monkeypatch.setenv("VGPL_MODELS", "shipped")
    assert run_cli(["reproduce", "table5.1", "--budget", "smoke"], capsys)[0] == 2
    assert seen["models"] == "shipped"
    assert experiments.RunOptions().models == "shipped" and experiments.RunOptions(models="train").models == "train"
    monkeypatch.delenv("VGPL_MODELS")
    assert experiments.RunOptions().models == "auto"


def test_an_unwritable_model_cache_is_found_before_training(tmp_path, a_file, monkeypatch, capsys):
    """A read-only cache used to train the low level and then throw it away with an OSError traceback."""
    monkeypatch.setattr(checkpoint, "CHECKPOINTS_DIR", a_file)
    table = experiments.load("table5.1")
    monkeypatch.setattr(type(table), "run", lambda *a, **k: pytest.fail("trained with an unwritable cache"))
    rc, err = run_cli(["reproduce", "table5.1", "--budget", "smoke", "--out", str(tmp_path)], capsys)
    assert rc == 2 and "the model cache" in one_line(err) and "VGPL_CACHE" in err
    monkeypatch.setattr(checkpoint, "CHECKPOINTS_DIR", paths.Path(UNWRITABLE))
    rc, err = run_cli(["reproduce", "table5.1", "--budget", "smoke", "--out", str(tmp_path)], capsys)
    assert rc == 2 and "is not writable" in one_line(err) and "VGPL_CACHE" in err


@pytest.mark.parametrize("error, fragment", [
    (PermissionError(13, "Permission denied", "/data/x.json"), "Permission denied: /data/x.json; choose a folder"),
    (OSError(28, "No space left on device", "/data/x.pt"), "the disk is full"),
    (OSError(30, "Read-only file system", "/mnt/x"), "read-only"),
    (FileNotFoundError("data/vln/full/train.json is missing; regenerate it with `python -m vgpl_edu vln-data`"),
     "regenerate it with"),
    (ConnectionError(111, "Connection refused"), "Connection refused"),
    (ImportError('executor "ray" needs Ray, an optional extra'), "optional extra"),
    (ValueError("a message\nover two lines"), "a message over two lines"),
])
def test_errors_from_inside_a_run_are_one_line(error, fragment, monkeypatch, capsys):
    def fail(*args, **kwargs):
        raise error

    monkeypatch.setattr(experiments, "reproduce", fail)
    rc, err = run_cli(["reproduce", "table5.1", "--budget", "smoke"], capsys)
    assert rc == 2 and fragment in one_line(err), err


def test_ctrl_c_is_one_line_and_exit_code_130(monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(experiments, "reproduce", interrupted)
    rc, err = run_cli(["reproduce", "table5.1", "--budget", "smoke"], capsys)
    assert rc == 130 and err.strip().startswith("interrupted") and len(err.strip().splitlines()) == 1


def test_ray_without_a_cluster_is_named(tmp_path, monkeypatch):
    """RAY_ADDRESS=auto and no cluster: ray's ConnectionError traceback became one named line."""
    pytest.importorskip("ray")
    monkeypatch.setenv("RAY_ADDRESS", "auto")
    with pytest.raises(ValueError, match=r"RAY_ADDRESS='auto': no Ray cluster answers there .*ray start --head"):
        executor.run_jobs(abs, [(1,), (2,)], executor="ray")


def test_version_and_where(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"vgpl_edu {vgpl_edu.__version__}"
    assert main(["where"]) == 0
    out = capsys.readouterr().out
    assert "layout: checkout" in out and f"cache: {checkpoint.CHECKPOINTS_DIR}" in out


def test_a_traceback_never_reaches_the_user_from_a_fresh_process(tmp_path):
    """The same through `python -m vgpl_edu` (what a user types): stderr one line, exit code 2."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("VGPL_")} | {"VGPL_BUDGET": "smoke"}
    run = subprocess.run([sys.executable, "-m", "vgpl_edu", "tour", "--out", UNWRITABLE], capture_output=True,
                         text=True, env=env, cwd=tmp_path, timeout=120)
    assert run.returncode == 2 and UNWRITABLE in one_line(run.stderr)


def test_the_environment_variables_move_the_data_and_the_cache(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith("VGPL_")}
    code = "import json, vgpl_edu.paths as p; print(json.dumps(p.where()))"
    moved = env | {"VGPL_CACHE": str(tmp_path / "cache"), "VGPL_DATA": str(tmp_path / "data")}
    where = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=moved,
                                      cwd=tmp_path, check=True, timeout=60).stdout)
    assert where["cache"] == str(tmp_path / "cache") and where["data"] == str(tmp_path / "data")
    assert where["models"] == str(tmp_path / "data" / "models")
    assert where["results (written)"] == str(tmp_path / "data" / "results")
    here = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                                     cwd=tmp_path, check=True, timeout=60).stdout)
    assert here["layout"] == "checkout" and here["data"] == str(paths.REPO_DIR / "data")
    assert here["cache"] == str(paths.REPO_DIR / "data" / "checkpoints")


# ---------------------------------------------------------------------------- library calls of the same kinds
def test_the_panel_names_a_bad_seed_and_the_missing_extra(monkeypatch):
    import gymnasium as gym

    from vgpl_edu.interactive import Panel

    env = gym.make("vgpl/GoalGrid-v0")
    for seed, match in (("abc", "seed must be a non-negative int"), (-1, "seed must be a non-negative int"),
                        (True, r"got True \(a bool")):
        with pytest.raises(ValueError, match=match):
            Panel(env, seed=seed)
    with pytest.raises(ValueError, match="view_scale must be an int from 1 to 16"):
        Panel(env, view_scale=0)
    with pytest.raises(ValueError, match="options must be a dict"):
        Panel(env, options=["target"])
    monkeypatch.setitem(sys.modules, "ipywidgets", None)  # as if the notebooks extra were not installed
    with pytest.raises(ImportError, match=r"vgpl_edu\[notebooks\]"):
        Panel(env)


def test_tradeoff_without_committed_tables_is_an_error_not_zero_agents(tmp_path, monkeypatch):
    monkeypatch.setattr(experiments, "RESULTS_DIR", tmp_path)
    with pytest.raises(ValueError, match="there are none under"):
        experiments.load("tradeoff").run("lesson")


def test_shipped_models_missing_names_the_fix(tmp_path, monkeypatch):
    monkeypatch.setattr(paths, "MODELS_DIR", tmp_path / "models")
    assert "git checkout -- data/models" in paths.shipped_models_missing()
    monkeypatch.setattr(paths, "IN_CHECKOUT", False)
    assert "vgpl_edu_models" in paths.shipped_models_missing()
    monkeypatch.setattr(paths, "MODELS_DIR", paths.REPO_DIR / "data" / "models")
    assert paths.shipped_models_missing() is None
