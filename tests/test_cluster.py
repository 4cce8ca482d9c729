"""Tasks on Dask: a real scheduler and two worker processes on localhost, against a local run."""

from __future__ import annotations

import functools
import re
from collections.abc import Iterator

import pytest
from dask_cluster import DaskCluster

from auvmission.cluster import ClusterError, run_tasks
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


def test_an_unreachable_scheduler_is_one_clear_error() -> None:
    with pytest.raises(ClusterError, match=re.escape("cannot reach the Dask scheduler at tcp://127.0.0.1:9")):
        run_tasks(len, [("x",)], scheduler="tcp://127.0.0.1:9")


def test_a_task_error_is_raised_as_itself(dask_cluster: DaskCluster) -> None:
    func = functools.partial(assign_sorties, vehicles=0)
    with pytest.raises(ValueError, match="vehicles = 0"):
        run_tasks(func, [([1.0],)], scheduler=dask_cluster.address)
