"""Tasks on Dask: a real scheduler and two worker processes on localhost, against a local run."""

from __future__ import annotations

import functools
import logging
import re
import subprocess
import sys
from collections.abc import Iterator

import pytest
from dask_cluster import DaskCluster

from auvmission.cluster import ClusterError, TaskPool, run_tasks
from auvmission.errors import InputError
from auvmission.schedule import assign_sorties


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[DaskCluster]:
    cluster = DaskCluster(tmp_path_factory.mktemp("dask"))
    try:
        yield cluster
    finally:
        cluster.close()


def instances() -> list[tuple[list[float]]]:
    return [([float(300 * ((7 * k + 3 * j) % 11 + 1)) for j in range(9)],) for k in range(6)]


def test_cluster_and_local_runs_agree(dask_cluster: DaskCluster) -> None:
    func = functools.partial(assign_sorties, vehicles=3, turnaround_s=600.0)
    seen: list[tuple[int, int]] = []
    remote = run_tasks(
        func, instances(), scheduler=dask_cluster.address, progress=lambda d, t: seen.append((d, t))
    )
    local = run_tasks(func, instances(), workers=2)
    serial = [func(*args) for args in instances()]
    assert remote == local == serial
    assert seen == [(k, 6) for k in range(1, 7)]


def _worker_settings(_: int) -> tuple[str | None, bool, int]:
    import os

    import dask

    profiling = bool(dask.config.get("distributed.worker.profile.enabled"))
    logs = logging.getLogger("distributed.batched").getEffectiveLevel()
    return os.environ.get("MALLOC_TRIM_THRESHOLD_"), profiling, logs


def test_local_workers_run_without_the_profiler_and_the_trim_threshold_and_log_errors_only() -> None:
    assert run_tasks(_worker_settings, [(0,), (1,)], workers=2) == [(None, False, logging.ERROR)] * 2


def test_an_unreachable_scheduler_is_one_clear_error() -> None:
    with pytest.raises(ClusterError, match=re.escape("cannot reach the Dask scheduler at tcp://127.0.0.1:9")):
        run_tasks(len, [("x",)], scheduler="tcp://127.0.0.1:9")


def test_a_scheduler_with_no_worker_is_one_clear_error(
    tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Found by an audit: a scheduler whose workers were never started waited for ever."""
    import auvmission.cluster

    monkeypatch.setattr(auvmission.cluster, "WORKER_WAIT_S", 1.0)
    cluster = DaskCluster(tmp_path_factory.mktemp("empty"), workers=0)
    try:
        with pytest.raises(
            ClusterError, match=r"has no worker \(none joined within 1 s\): start `dask worker"
        ):
            run_tasks(len, [("x",)], scheduler=cluster.address)
    finally:
        cluster.close()


def test_a_scheduler_whose_host_does_not_resolve_says_so_at_once() -> None:
    """Found by an audit: it was said to have timed out after 10 s."""
    with pytest.raises(ClusterError, match=r"host 'nosuchhost\.invalid' does not resolve"):
        run_tasks(len, [("x",)], scheduler="tcp://nosuchhost.invalid:8786")


def test_a_task_error_is_raised_as_itself(dask_cluster: DaskCluster) -> None:
    func = functools.partial(assign_sorties, vehicles=0)
    with pytest.raises(ValueError, match="vehicles = 0"):
        run_tasks(func, [([1.0],)], scheduler=dask_cluster.address)


def _grow(pool: TaskPool) -> dict[str, int]:
    """Tasks that submit more tasks as they come back: a tree of halvings from two roots."""
    pool.submit(pow, 2, 6, name="a")
    pool.submit(pow, 2, 5, name="b")
    seen: dict[str, int] = {}
    for name, value in pool.completed():
        seen[name] = value
        if value > 8:  # "does not fit": submit its two halves now, as a campaign does
            pool.submit(pow, 2, value.bit_length() - 2, name=f"{name}1")  # value / 2
            pool.submit(pow, 2, value.bit_length() - 2, name=f"{name}2")
    return seen


def test_a_pool_takes_tasks_submitted_while_it_runs(dask_cluster: DaskCluster) -> None:
    with TaskPool(workers=1) as pool:
        inline = _grow(pool)
    with TaskPool(scheduler=dask_cluster.address) as pool:
        remote = _grow(pool)
    assert inline == remote
    # 64 halves three times (1 + 2 + 4 + 8 tasks), 32 twice (1 + 2 + 4)
    assert len(inline) == 22
    assert sorted(k for k, v in inline.items() if v == 8) == sorted(
        [f"a{i}{j}{k}" for i in "12" for j in "12" for k in "12"] + [f"b{i}{j}" for i in "12" for j in "12"]
    )


def test_local_workers_are_capped_at_the_cores(monkeypatch: pytest.MonkeyPatch) -> None:
    """Found by an audit: `plan --workers 1024` would start 1,024 worker processes (about 55 MB
    each), where more than the cores plan no faster (replay caps its workers so)."""
    import auvmission.cluster as cluster

    started: list[int] = []

    def fake(n: int) -> None:
        started.append(n)
        raise RuntimeError("no cluster in this test")

    monkeypatch.setattr(cluster, "_local_cluster", fake)
    monkeypatch.setattr(cluster.os, "cpu_count", lambda: 3)
    for asked, got in ((1024, 3), (2, 2), (None, 3)):
        with pytest.raises(RuntimeError, match="no cluster"), TaskPool(workers=asked) as _:
            pass
        assert started[-1] == got


def test_a_pool_refuses_no_workers() -> None:
    with pytest.raises(InputError, match="workers = 0"):
        TaskPool(workers=0)


#: A pool interrupted inside its block, then what Dask's scheduler and client still log as they
#: finish closing: a comm the workers closed first (a terminal's Ctrl-C reaches them too).
INTERRUPTED_POOL = """
import logging, sys
from auvmission.cluster import TaskPool
try:
    with TaskPool(workers=2) as pool:
        pool.submit(pow, 2, 3, name="a")
        raise KeyboardInterrupt
except KeyboardInterrupt:
    pass
logging.getLogger("distributed.batched").info("Batched Comm Closed", exc_info=ValueError("closed"))
logging.getLogger("distributed.client").warning("Client closing")
print("Error: interrupted", file=sys.stderr)
"""


def test_an_interrupted_pool_leaves_dask_silent_as_the_program_ends() -> None:
    """Found by CI: a Ctrl-C just after a campaign's cluster started printed the scheduler's
    "Batched Comm Closed" traceback after the one ``Error:`` line, at INFO level once the local
    cluster's own silencing had ended with it."""
    proc = subprocess.run(
        [sys.executable, "-c", INTERRUPTED_POOL], capture_output=True, text=True, timeout=120, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "Error: interrupted\n", proc.stderr


def test_a_pool_ended_by_an_error_gives_dask_its_log_levels_back() -> None:
    import distributed  # noqa: F401  (its import sets its levels)

    names = ("distributed", "distributed.client", "tornado")
    levels = {name: logging.getLogger(name).level for name in names}
    with pytest.raises(ValueError, match="a task's error"), TaskPool(workers=2) as pool:
        pool.submit(pow, 2, 3, name="a")
        raise ValueError("a task's error")
    assert {name: logging.getLogger(name).level for name in levels} == levels
