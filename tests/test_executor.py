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
