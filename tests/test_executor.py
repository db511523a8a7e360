"""The executors that run a table's trainings (vgpl_edu.utils.executor)."""
import os

import pytest

from vgpl_edu.utils.executor import run_jobs


def square_and_pid(x: int) -> tuple[int, int]:
    return x * x, os.getpid()


def fail_on_two(x: int) -> int:
    if x == 2:
        raise RuntimeError("job 2 failed")
    return x


def test_in_process_when_one_worker():
    out = run_jobs(square_and_pid, [(i,) for i in range(3)], workers=1)
    assert [r for r, _ in out] == [0, 1, 4]
    assert {pid for _, pid in out} == {os.getpid()}


def test_worker_processes_keep_the_order():
    out = run_jobs(square_and_pid, [(i,) for i in range(5)], workers=2)
    assert [r for r, _ in out] == [0, 1, 4, 9, 16]
    assert os.getpid() not in {pid for _, pid in out}


def test_a_job_error_reaches_the_caller():
    with pytest.raises(RuntimeError, match="job 2 failed"):
        run_jobs(fail_on_two, [(i,) for i in range(4)], workers=2)


@pytest.mark.parametrize("kwargs, match", [({"executor": "dask"}, "executor must be one of 'local', 'ray'"),
                                           ({"workers": 0}, "workers must be a positive integer")])
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        run_jobs(square_and_pid, [(1,)], **kwargs)


def test_no_jobs():
    assert run_jobs(square_and_pid, [], executor="ray") == []


def _tiny_dqn():
    from vgpl_edu.agents.dqn import DQNConfig

    return DQNConfig(episodes=4, eps_episodes=2, curriculum_episodes=2, learning_starts=16, batch_size=8,
                     num_envs=2, seed=3)


def test_ray_tasks_give_the_same_training_as_this_process():
    """A training as a Ray task on a local instance with 2 CPUs equals the same training here."""
    pytest.importorskip("ray")
    import torch

    from vgpl_edu.agents.dqn import train_dqn

    (here, _), = run_jobs(train_dqn, [(_tiny_dqn(),)], executor="local", workers=1)
    (there, _), = run_jobs(train_dqn, [(_tiny_dqn(),)], executor="ray", workers=2)
    a, b = here.state_dict(), there.state_dict()
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_reproduce_cli_takes_the_executor(tmp_path, capsys):
    from vgpl_edu.__main__ import main

    with pytest.raises(SystemExit) as exc:  # argparse's one line
        main(["reproduce", "table3.1-baselines", "--budget", "smoke", "--out", str(tmp_path), "--workers", "0"])
    assert exc.value.code == 2 and "argument --workers: takes a positive integer" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # nothing half-written
    assert main(["reproduce", "table3.1-baselines", "--budget", "smoke", "--out", str(tmp_path),
                 "--executor", "local", "--workers", "1"]) == 0
    assert (tmp_path / "table3.1-baselines.json").exists()


def test_reproduce_seeds_option(tmp_path, capsys):
    from vgpl_edu.__main__ import main
    from vgpl_edu.experiments import RunOptions

    assert RunOptions(seeds=[3, 1]).seeds == (3, 1)
    for bad in ([], [1, 1], [-1], [1.5]):
        with pytest.raises(ValueError, match="seeds must"):
            RunOptions(seeds=bad)
    assert main(["reproduce", "table3.1-baselines", "--budget", "smoke", "--out", str(tmp_path), "--seeds", "1,5"]) == 2
    assert "does not take training seeds yet" in capsys.readouterr().err


ORPHAN_SCRIPT = '''
import os, sys, time

def job(folder):
    open(os.path.join(folder, f"{os.getpid()}.pid"), "w").close()
    time.sleep(120)

if __name__ == "__main__":
    from vgpl_edu.utils.executor import run_jobs
    run_jobs(job, [(sys.argv[1],), (sys.argv[1],)], workers=2)
'''


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has ended
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc to see the workers")
def test_workers_end_when_the_process_that_started_them_is_killed(tmp_path):
    """`kill -9` of a `reproduce` leaves no worker training on alone (each watches its parent)."""
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    (tmp_path / "orphan_job.py").write_text(ORPHAN_SCRIPT)
    root = Path(__file__).resolve().parents[1]
    env = os.environ | {"PYTHONPATH": os.pathsep.join([str(tmp_path), str(root), os.environ.get("PYTHONPATH", "")])}
    parent = subprocess.Popen([sys.executable, str(tmp_path / "orphan_job.py"), str(tmp_path)], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while len(list(tmp_path.glob("*.pid"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
        workers = [int(p.stem) for p in tmp_path.glob("*.pid")]
        assert len(workers) == 2 and all(_alive(w) for w in workers)
    finally:
        parent.send_signal(signal.SIGKILL)
        parent.wait()
    deadline = time.monotonic() + 15
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = [w for w in workers if _alive(w)]
    for w in left:
        os.kill(w, signal.SIGKILL)
    assert not left, f"workers {left} outlived their parent"


def quiet_here(budget: str) -> bool:
    from vgpl_edu.budget import is_quiet

    return is_quiet(budget)


def test_worker_processes_show_no_progress_bars_of_their_own(monkeypatch):
    monkeypatch.delenv("VGPL_QUIET", raising=False)
    assert run_jobs(quiet_here, [("paper",), ("paper",)], workers=2) == [True, True]
    assert run_jobs(quiet_here, [("paper",)], workers=1) == [False]  # this process keeps its bars
