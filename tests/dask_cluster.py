"""A real ``dask scheduler`` and ``dask worker`` processes on localhost, for the tests."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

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
        if workers:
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

    def kill_worker(self, index: int = 0) -> None:
        """Kill one worker process outright (SIGKILL: no goodbye to the scheduler)."""
        self.workers[index].kill()
        self.workers[index].wait(timeout=10)

    def close(self) -> None:
        for proc in [*getattr(self, "workers", []), self.scheduler]:
            proc.terminate()
        for proc in [*getattr(self, "workers", []), self.scheduler]:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:  # a loaded machine: a worker may take its time to leave
                proc.kill()
                proc.wait(timeout=10)
