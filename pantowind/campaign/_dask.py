"""The ``dask`` backend: one Dask future per job on a ``distributed`` cluster.

The parent scatters the :class:`WorkerContext` to every worker once, keeps at most ``n_in_flight``
job futures submitted, and yields each outcome as it completes. Dask itself reruns a task whose
worker was lost (on another worker); a task that has lost ``distributed.scheduler.allowed-failures``
+ 1 workers comes back as ``KilledWorker`` and is recorded as a failed job. A lost scheduler stops
the run (:class:`pantowind.errors.RunStopped`); a scheduler that cannot be reached at the start is
a :class:`pantowind.errors.ConfigError` (nothing written).
"""

from __future__ import annotations

import logging
import re
import time
import uuid
from collections.abc import Iterable, Iterator
from concurrent.futures import CancelledError
from typing import Any

from ..errors import ConfigError, RunStopped
from ._jobs import Job
from ._store import JobOutcome

#: Times a result is gathered again after the worker holding it was lost.
MAX_REGATHER = 20
_ADDRESS = re.compile(r"^(tcp|tls|ws|wss|ucx|inproc)://\S+$")


class DaskSession:
    """A client, and the ``LocalCluster`` it owns when no scheduler or cluster was given."""

    def __init__(self, client: Any, own_cluster: Any = None, address: str = ""):
        self.client = client
        self.own_cluster = own_cluster
        self.address = address or str(getattr(client.scheduler, "address", ""))

    def n_workers(self) -> int:
        return len(self.client.scheduler_info().get("workers", {})) or 1

    def n_threads(self) -> int:
        workers = self.client.scheduler_info().get("workers", {})
        return sum(int(w.get("nthreads", 1)) for w in workers.values()) or 1

    def close(self) -> None:
        try:
            self.client.close(timeout=5)
        except Exception:  # a scheduler that is gone already
            pass
        if self.own_cluster is not None:
            self.own_cluster.close()


def connect(scheduler: str | None, cluster: Any, n_local: int) -> DaskSession:
    """Connect to ``scheduler`` (an address), to ``cluster`` (a cluster object), or start a
    ``LocalCluster`` of ``n_local`` single-threaded worker processes."""
    import dask
    from dask.utils import parse_timedelta
    from distributed import Client, LocalCluster

    if scheduler:
        if not _ADDRESS.match(scheduler):
            raise ConfigError(f"expected a scheduler address such as tcp://HOST:8786, got "
                              f"{scheduler!r}", key="--scheduler")
        # how long to try: Dask's own setting (DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT)
        timeout = parse_timedelta(dask.config.get("distributed.comm.timeouts.connect"))
        try:
            client = Client(scheduler, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise ConfigError(
                f"cannot reach the Dask scheduler at {scheduler} within {timeout:g} s "
                f"({type(exc).__name__}: {exc}); start it first (`dask scheduler`, see "
                "docs/campaigns.md) or check the address", key="--scheduler") from None
        # A lost scheduler or worker is reported once, by the runner, not as the client's
        # reconnection tracebacks (this process is only a client of the cluster).
        _quiet_distributed()
        return DaskSession(client, address=scheduler)
    if cluster is not None:
        return DaskSession(Client(cluster, set_as_default=False))
    own = LocalCluster(n_workers=n_local, threads_per_worker=1, processes=True,
                       dashboard_address=None)
    return DaskSession(Client(own, set_as_default=False), own)


def _failed(job: Job, error: str) -> JobOutcome:
    return JobOutcome(job, "failed", error=error, worker="dask", started_unix=time.time())


def dask_outcomes(session: DaskSession, context: Any, pending: Iterable[Job],
                  n_in_flight: int | None) -> Iterator[JobOutcome]:
    """Outcomes of ``pending`` in completion order; a job is pulled from ``pending`` only when
    fewer than ``n_in_flight`` are submitted."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    from ._work import PullQueue, execute_job

    client = session.client
    run_id = uuid.uuid4().hex[:8]
    futures: dict[str, tuple[Any, Job]] = {}
    queue = PullQueue(pending)
    completed = as_completed(loop=client.loop)
    try:
        try:
            ctx = client.scatter(context, broadcast=True, hash=False)
        except (OSError, TimeoutError) as exc:
            raise RunStopped(_lost(session, exc)) from None

        def submit() -> None:
            job = queue.popleft()
            future = client.submit(execute_job, ctx, job, pure=False,
                                   key=f"pantowind-{job.job_id}-{run_id}")
            futures[future.key] = (future, job)
            completed.add(future)

        limit = n_in_flight or 2 * session.n_threads()
        while len(futures) < limit and queue:
            submit()
        regathers: dict[str, int] = {}
        for future in completed:
            job = futures[future.key][1]
            error: BaseException | None = None
            try:
                outcome = _outcome(future, job, KilledWorker)
            except (OSError, TimeoutError) as exc:
                outcome, error = None, exc
            if outcome is None:
                # The worker holding the result went away before it was gathered (while the
                # scheduler is there, it computes the task again), or the scheduler is lost.
                if client.status != "running" or regathers.get(future.key, 0) >= MAX_REGATHER:
                    raise RunStopped(_lost(session, error))
                regathers[future.key] = regathers.get(future.key, 0) + 1
                time.sleep(0.5)
                completed.add(future)
                continue
            del futures[future.key]
            future.release()
            yield outcome
            try:
                while len(futures) < limit and queue:  # a decision may free several jobs
                    submit()
            except (OSError, TimeoutError) as exc:
                raise RunStopped(_lost(session, exc)) from None
    finally:
        if futures:
            try:
                client.cancel([f for f, _ in futures.values()], force=True)
            except Exception:
                pass


def _outcome(future: Any, job: Job, killed_worker: type) -> JobOutcome | None:
    """The job's outcome from a completed future (None if it was cancelled)."""
    if future.status == "finished":
        try:
            return future.result()
        except CancelledError:  # finished, but the scheduler was lost before its result came
            return None
    if future.status == "error":
        exc = future.exception()
        if isinstance(exc, killed_worker):
            return _failed(job, f"WorkerDied: every Dask worker that ran this job died ({exc})")
        return _failed(job, f"{type(exc).__name__}: {exc}")
    return None  # pending again (its result was lost with a worker), or cancelled


def _quiet_distributed() -> None:
    """Only CRITICAL messages from ``distributed`` in this process (a client of the cluster)."""
    names = [n for n in logging.root.manager.loggerDict if n.split(".")[0] == "distributed"]
    for name in ["distributed", *names]:
        logging.getLogger(name).setLevel(logging.CRITICAL)


def _lost(session: DaskSession, exc: BaseException | None) -> str:
    why = f" ({type(exc).__name__}: {exc})" if exc is not None else ""
    return (f"lost the Dask scheduler {session.address}{why}; jobs in flight are not stored. "
            "Start a scheduler and workers again and run the same command to resume")
