"""Tasks on Dask: a real scheduler and two worker processes on localhost, against a local run."""

from __future__ import annotations

import functools
import json
import os
import re
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from auvmission.cluster import ClusterError, run_tasks
from auvmission.schedule import assign_sorties

DASK = Path(sys.executable).parent / "dask"


class DaskCluster:
    """A ``dask scheduler`` and ``dask worker`` processes, as an operator starts them."""

    def __init__(self, tmp: Path, workers: int = 2) -> None:
        self.tmp = tmp
        self.file = tmp / "scheduler.json"
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
        self.env = env
        self.scheduler = subprocess.Popen(
            [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(self.file)],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        deadline = time.monotonic() + 60
        while not self.file.exists():
            if time.monotonic() > deadline or self.scheduler.poll() is not None:
                self.close()
                pytest.fail("the dask scheduler did not start")
            time.sleep(0.1)
        time.sleep(0.2)
        self.address = json.loads(self.file.read_text())["address"]
        self.workers = [self.start_worker() for _ in range(workers)]
        self.wait_for_workers(workers)

    def start_worker(self) -> subprocess.Popen[bytes]:
        return subprocess.Popen(
            [str(DASK), "worker", self.address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
             "--no-nanny", "--host", "127.0.0.1", "--death-timeout", "60"],
            env=self.env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip

    def wait_for_workers(self, n: int) -> None:
        from dask.distributed import Client

        with Client(self.address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(n, timeout=60)

    def close(self) -> None:
        for proc in [*getattr(self, "workers", []), self.scheduler]:
            proc.terminate()
        for proc in [*getattr(self, "workers", []), self.scheduler]:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()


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
