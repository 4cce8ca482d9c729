"""Independent planning tasks run on Dask: a local scheduler, or an existing cluster.

:class:`TaskPool` holds one Dask client (a local cluster, an existing scheduler, or, for one
local worker, this process) for as many tasks as a caller has, including tasks it submits while
earlier ones are still running: a campaign submits the halves of a block as soon as that block
comes back, instead of waiting for the round's slowest block. :func:`run_tasks` runs a fixed list
of tasks on a pool and returns the results in the order of the arguments, whoever ran them.

Tasks must be deterministic functions of their arguments (a block is planned with its own seed),
so a laptop and a cluster give the same files. A worker lost while it
runs a task does not lose the plan: the scheduler gives the task to another worker (Dask counts
such losses per task and gives up after ``distributed.scheduler.allowed-failures``, 3 by
default); an exception raised by the task itself is the task's answer and is raised here.

Dask is imported only when tasks are run, so the rest of the package starts without it.
"""

from __future__ import annotations

import logging
import os
import sys
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, TypeVar

from auvmission.errors import AuvMissionError, InputError

__all__ = ["ClusterError", "TaskPool", "run_tasks"]

T = TypeVar("T")

#: How long to wait for an existing scheduler to answer, s.
CONNECT_TIMEOUT_S = 10.0
#: How long to wait for an existing scheduler to have a worker, s (found by an audit: a
#: scheduler whose workers were never started waited for ever).
WORKER_WAIT_S = 30.0


class ClusterError(AuvMissionError):
    """The Dask scheduler cannot be reached, or the cluster lost a task for good."""


#: Dask's settings for the local workers that differ from its defaults. Both defaults cost the
#: planner time and buy it nothing: the statistical profiler samples every task's stack each
#: 10 ms (for the dashboard), and ``MALLOC_TRIM_THRESHOLD_`` fixes glibc's trim threshold, which
#: also stops glibc from raising its mmap threshold, so each of the planner's large temporary
#: arrays is mapped and unmapped again (measured on the reference plan in one process: ten times
#: the page faults and six times the system time). The BLAS libraries keep Dask's one thread a
#: worker: the workers are the parallelism. The workers log errors only: their standard error
#: is the null device when the cluster starts them (:func:`_workers_quiet`), but a worker the
#: nanny starts again later, after one died, writes to this process's terminal, where Dask's own
#: logging would print its start and its closing comms at INFO.
LOCAL_WORKER_CONFIG: dict[str, object] = {
    "distributed.worker.profile.enabled": False,
    "distributed.nanny.pre-spawn-environ": {
        "OMP_NUM_THREADS": 1,
        "MKL_NUM_THREADS": 1,
        "OPENBLAS_NUM_THREADS": 1,
        "DASK_LOGGING__DISTRIBUTED": "error",  # read as the worker imports distributed
    },
}


def _local_cluster(workers: int) -> Any:
    import dask
    from dask.distributed import LocalCluster
    from distributed.deploy.spec import SpecCluster

    before = set(SpecCluster._instances)
    with dask.config.set(LOCAL_WORKER_CONFIG), _workers_quiet():  # config read as workers start
        try:
            return LocalCluster(
                n_workers=workers,
                threads_per_worker=1,  # the planner is NumPy-bound: one task per process
                processes=True,
                host="127.0.0.1",
                dashboard_address="127.0.0.1:0",  # no fixed port: another cluster may hold 8787
                silence_logs=logging.ERROR,
            )
        except BaseException:  # an interrupt while it starts: the cluster is never returned
            # Dask's exit hook would close it and assert on its half-started workers, printing
            # a traceback after the program's one ``Error:`` line (so would the event loop, for
            # the start it abandoned); its worker processes end with this one
            for cluster in set(SpecCluster._instances) - before:
                SpecCluster._instances.discard(cluster)
            _silence_dask()
            raise


def _silence_dask() -> dict[str, int]:
    """Stop this process's Dask, Tornado and asyncio loggers (each one Dask's logging setup gave
    a level of its own, such as ``distributed.client``, as well as their parents), and return
    their levels as they were.

    For a pool that ends with an exception: its scheduler and client still log as they close,
    and the local cluster's own silencing ends when it is closed, so a comm its workers closed
    first (a terminal's Ctrl-C reaches them too) was logged with a traceback after the
    program's one ``Error:`` line.
    """
    names = {"asyncio", "distributed", "tornado"}
    names.update(n for n in logging.root.manager.loggerDict if n.split(".")[0] in names)
    levels = {name: logging.getLogger(name).level for name in sorted(names)}
    for name in levels:
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    return levels


@contextmanager
def _workers_quiet() -> Iterator[None]:
    """The worker processes the local cluster starts write their standard error to the null
    device (this process's own is back once they are started).

    A terminal's Ctrl-C goes to the whole process group: worker processes still starting
    (importing, unpickling) printed a traceback each, or "can't initialize signals", around the
    one ``Error: interrupted`` line. A worker's failures reach this process as the tasks' errors
    (its log is silenced to errors anyway), so nothing of use goes with it.
    """
    sys.stderr.flush()
    saved = os.dup(2)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    except BaseException:  # an interrupt while they start: their start goes on in Dask's thread
        if _stderr_is_fd2():
            _stderr_beside(saved)
            saved = -1
        raise
    finally:
        if saved >= 0:
            os.dup2(saved, 2)
            os.close(saved)
        os.close(null)


def _stderr_beside(terminal: int) -> None:
    """This process's ``sys.stderr`` on ``terminal`` (a copy of its standard error), while the
    descriptor 2 that new processes inherit stays (or becomes) the null device.

    Found by an audit: after a Ctrl-C while the local cluster started (or while it ran: the
    nanny starts a worker that the Ctrl-C ended again), Dask's event loop, which runs on in its
    own thread until this process ends, still started worker processes; with standard error back
    on the terminal, each printed ``EOFError: Ran out of input`` (its parent gone before its
    start was sent) after the program's one ``Error:`` line.
    """
    sys.stderr.flush()
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 2)
    os.close(null)
    encoding = getattr(sys.stderr, "encoding", None) or "utf-8"
    sys.stderr = open(terminal, "w", encoding=encoding, errors="backslashreplace", buffering=1)


def _stderr_is_fd2() -> bool:
    """Whether ``sys.stderr`` writes to descriptor 2 (not a capture, such as click's test runner,
    which :func:`_stderr_beside` must leave alone)."""
    try:
        return bool(sys.stderr.fileno() == 2)
    except (AttributeError, OSError, ValueError):
        return False


def _check_scheduler_host(address: str) -> None:
    """Refuse a scheduler whose host name does not resolve, in those words (found by an audit: it
    was said to have timed out after 10 s)."""
    import socket
    from urllib.parse import urlsplit

    try:
        host = urlsplit(address).hostname
    except ValueError:
        return  # Dask says what is wrong with it
    if not host or address.startswith("inproc://"):
        return
    try:
        socket.getaddrinfo(host, None)
    except (OSError, UnicodeError) as exc:
        why = exc.args[-1] if exc.args else type(exc).__name__
        raise ClusterError(
            f"cannot reach the Dask scheduler at {address}: host {host!r} does not resolve ({why})"
        ) from None


class TaskPool:
    """Where tasks run, for as long as the ``with`` block lasts.

    Parameters
    ----------
    scheduler
        Address of an existing ``dask.distributed`` scheduler (``tcp://HOST:PORT``); None starts
        a local one with ``workers`` processes.
    workers
        Processes of the local scheduler (default: every core); 1 runs the tasks in this
        process, one after another, in the order submitted (the same results: tasks are
        deterministic).

    Raises
    ------
    ClusterError
        On entry, when the scheduler cannot be reached.

    Examples
    --------
    >>> with TaskPool(workers=1) as pool:
    ...     pool.submit(pow, 2, 10, name="a")
    ...     [(name, value) for name, value in pool.completed()]
    [('a', 1024)]
    """

    def __init__(self, *, scheduler: str | None = None, workers: int | None = None) -> None:
        if workers is not None and workers < 1:
            raise InputError(f"workers = {workers} must be >= 1")
        self.scheduler = scheduler
        self.workers = workers
        self._inline = scheduler is None and workers == 1
        self._queue: deque[tuple[str, Callable[..., Any], tuple[Any, ...]]] = deque()
        self._cluster: Any = None
        self._client: Any = None
        self._completed: Any = None
        self._names: dict[str, str] = {}
        self._token = os.urandom(4).hex()  # keys unique to this pool: a cluster may hold old ones

    def __enter__(self) -> TaskPool:
        if self._inline:
            return self
        from dask.distributed import Client, as_completed

        try:
            if self.scheduler:
                _check_scheduler_host(self.scheduler)
                try:
                    self._client = Client(self.scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
                except (OSError, TimeoutError) as exc:
                    raise ClusterError(
                        f"cannot reach the Dask scheduler at {self.scheduler}: {exc}".rstrip(": ")
                    ) from None
                try:
                    self._client.wait_for_workers(1, timeout=WORKER_WAIT_S)
                except (OSError, TimeoutError):
                    raise ClusterError(
                        f"the Dask scheduler at {self.scheduler} has no worker (none joined within "
                        f"{WORKER_WAIT_S:g} s): start `dask worker {self.scheduler}` where the "
                        "blocks are to be planned"
                    ) from None
            else:
                # found by an audit: --workers 1024 started 1,024 interpreters (about 55 MB each);
                # more processes than cores plan no faster, as replay's workers are capped
                cores = os.cpu_count() or 1
                self._cluster = _local_cluster(min(self.workers or cores, cores))
                self._client = Client(self._cluster, set_as_default=False)
            self._completed = as_completed(loop=self._client.loop)
        except BaseException as exc:
            self.__exit__(type(exc), exc, exc.__traceback__)
            raise
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *_exc: object) -> None:
        """Close the client and the local cluster. When the block ends with an exception, Dask's
        loggers are silenced while they close (:func:`_silence_dask`); after an interrupt or
        ``SystemExit`` they stay silenced, since the program is ending and Dask goes on closing
        in its exit hooks."""
        levels = _silence_dask() if exc_type is not None and not self._inline else {}
        if (
            exc_type is not None
            and not issubclass(exc_type, Exception)
            and not self._inline
            and _stderr_is_fd2()
        ):
            _stderr_beside(os.dup(2))  # the program ends: workers the nanny starts again stay quiet
        try:
            if self._client is not None:
                self._client.close()
                self._client = None
            if self._cluster is not None:
                self._cluster.close()
                self._cluster = None
        finally:
            if exc_type is not None and issubclass(exc_type, Exception):
                for name, level in levels.items():
                    logging.getLogger(name).setLevel(level)

    def submit(self, func: Callable[..., Any], *args: Any, name: str) -> None:
        """Queue ``func(*args)`` under ``name`` (unique in the pool; a module-level function)."""
        if self._inline:
            self._queue.append((name, func, args))
            return
        key = f"auvmission-{name}-{self._token}"
        self._names[key] = name
        self._completed.add(self._client.submit(func, *args, key=key, pure=False))

    def completed(self) -> Iterator[tuple[str, Any]]:
        """``(name, result)`` of each task as it finishes, including tasks submitted meanwhile.

        Raises
        ------
        ClusterError
            When the cluster lost a task on too many workers.
        Exception
            What a task raised.
        """
        if self._inline:
            while self._queue:
                name, func, args = self._queue.popleft()
                yield name, func(*args)
            return
        from distributed.scheduler import KilledWorker

        for future in self._completed:
            try:
                result = future.result()
            except KilledWorker as exc:
                raise ClusterError(f"the Dask cluster lost a task on too many workers: {exc}") from None
            yield self._names.pop(future.key), result
            future.release()


def run_tasks(
    func: Callable[..., T],
    arguments: Sequence[tuple[Any, ...]],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    names: Sequence[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[T]:
    """Run ``func(*args)`` for every ``args`` of ``arguments`` as Dask tasks, on a
    :class:`TaskPool`, and return the results in the order of ``arguments``.

    Parameters
    ----------
    func
        A function importable by the workers (module level), deterministic in its arguments.
    arguments
        One tuple of positional arguments a task.
    scheduler, workers
        As :class:`TaskPool`'s.
    names
        A name per task (Dask keys; shown in Dask's dashboard).
    progress
        Called as ``progress(done, total)`` when a task finishes.

    Raises
    ------
    ClusterError
        When the scheduler cannot be reached or a task was lost on too many workers.
    """
    total = len(arguments)
    if workers is not None and workers < 1:
        raise InputError(f"workers = {workers} must be >= 1")
    if total == 0:
        return []
    labels = list(names) if names is not None else [f"task-{k}" for k in range(total)]
    if len(labels) != total or len(set(labels)) != total:
        raise InputError("names must give one distinct name a task")
    results: dict[str, T] = {}
    with TaskPool(scheduler=scheduler, workers=workers) as pool:
        for label, args in zip(labels, arguments, strict=True):
            pool.submit(func, *args, name=label)
        for label, result in pool.completed():
            results[label] = result
            if progress is not None:
                progress(len(results), total)
    return [results[label] for label in labels]
