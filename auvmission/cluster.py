"""Independent planning tasks run on Dask: a local scheduler, or an existing cluster.

:func:`run_tasks` submits one Dask task per argument and returns the results in the order of the
arguments, whoever ran them. Tasks must be deterministic functions of their arguments (a block is
planned with its own seed), so a laptop and a cluster give the same files. A worker lost while it
runs a task does not lose the plan: the scheduler gives the task to another worker (Dask counts
such losses per task and gives up after ``distributed.scheduler.allowed-failures``, 3 by
default); an exception raised by the task itself is the task's answer and is raised here.

Dask is imported only when tasks are run, so the rest of the package starts without it.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from auvmission.errors import AuvMissionError, InputError

__all__ = ["ClusterError", "run_tasks"]

T = TypeVar("T")

#: How long to wait for an existing scheduler to answer, s.
CONNECT_TIMEOUT_S = 10.0


class ClusterError(AuvMissionError):
    """The Dask scheduler cannot be reached, or the cluster lost a task for good."""


def _local_cluster(workers: int) -> Any:
    from dask.distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,  # the planner is NumPy-bound: one task per process
        processes=True,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",  # no fixed port: another cluster may hold 8787
        silence_logs=logging.ERROR,
    )


def run_tasks(
    func: Callable[..., T],
    arguments: Sequence[tuple[Any, ...]],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    names: Sequence[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[T]:
    """Run ``func(*args)`` for every ``args`` of ``arguments`` as Dask tasks.

    Parameters
    ----------
    func
        A function importable by the workers (module level), deterministic in its arguments.
    arguments
        One tuple of positional arguments a task.
    scheduler
        Address of an existing ``dask.distributed`` scheduler (``tcp://HOST:PORT``); None starts
        a local one with ``workers`` processes.
    workers
        Processes of the local scheduler (default: every core); 1 runs the tasks in this
        process, one after another (the same results: tasks are deterministic).
    names
        A name per task (Dask keys; shown in Dask's dashboard).
    progress
        Called as ``progress(done, total)`` when a task finishes.

    Raises
    ------
    ClusterError
        When the scheduler cannot be reached or a task was lost on too many workers.
    """
    from dask.distributed import Client, as_completed
    from distributed.scheduler import KilledWorker

    total = len(arguments)
    if total == 0:
        return []
    if workers is not None and workers < 1:
        raise InputError(f"workers = {workers} must be >= 1")
    labels = list(names) if names is not None else [f"task-{k}" for k in range(total)]
    if len(labels) != total:
        raise InputError("names must give one name a task")
    if scheduler is None and workers == 1:  # one worker: this process, no cluster to start
        results = []
        for k, args in enumerate(arguments):
            results.append(func(*args))
            if progress is not None:
                progress(k + 1, total)
        return results
    cluster = None
    try:
        if scheduler:
            try:
                client = Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise ClusterError(
                    f"cannot reach the Dask scheduler at {scheduler}: {exc}".rstrip(": ")
                ) from None
        else:
            cluster = _local_cluster(workers or os.cpu_count() or 1)
            client = Client(cluster, set_as_default=False)
        try:
            token = os.urandom(4).hex()  # keys unique to this run: a cluster may hold old ones
            futures = [
                client.submit(func, *args, key=f"auvmission-{label}-{token}", pure=False)
                for label, args in zip(labels, arguments, strict=True)
            ]
            done = 0
            for _ in as_completed(futures, loop=client.loop):
                done += 1
                if progress is not None:
                    progress(done, total)
            try:
                return list(client.gather(futures))
            except KilledWorker as exc:
                raise ClusterError(f"the Dask cluster lost a task on too many workers: {exc}") from None
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()
