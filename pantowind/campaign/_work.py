"""What a worker runs: :func:`execute_job` on the :class:`WorkerContext` it received once.

Kept apart from the runner so that the worker back-ends (``_local.py``, ``_dask.py``) and the
runner import it without importing each other.
"""

from __future__ import annotations

import copy
import os
import socket
import time
import traceback
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from ._jobs import Job
from ._store import JobOutcome


@dataclass
class WorkerContext:
    """What every worker receives once (pickled once and sent to each local worker process,
    scattered once by dask): the executor and the prepared shared states by variant name
    (``{variant: prepared}``; variants of the same physics share one object, pickled once),
    nothing else (in particular not the assessment settings: a worker imports only what the
    simulation needs)."""

    executor: Any
    prepared: dict[str, Any]


def execute_job(context: WorkerContext, job: Job) -> JobOutcome:
    """Run one job's simulation in a worker; any exception becomes a failed outcome (never
    raises). The statistics are added by the parent (``add_statistics``)."""
    worker = f"{socket.gethostname()}:{os.getpid()}"
    started = time.time()
    t0 = time.perf_counter()
    try:
        # Every job starts from its own copy of the shared state: a dask worker (or -j 1) reuses
        # one object for many jobs, and so does a local worker process; a copy makes a job a
        # pure function of its arguments on every backend, whatever run() does with the state.
        prepared = copy.deepcopy(context.prepared[job.variant])
        t0 = time.perf_counter()
        c0 = time.process_time()
        result = context.executor.run(
            prepared, job.wind_speed_mps, job.turbulence_intensity, job.seed
        )
        result.validate()  # shapes and finiteness: a NaN is a failure, never a stored result
        t1 = time.perf_counter()
        cpu = time.process_time() - c0
    except Exception as exc:
        return JobOutcome(
            job,
            "failed",
            error=f"{type(exc).__name__}: {exc}",
            traceback=traceback.format_exc(),
            elapsed_s=time.perf_counter() - t0,
            worker=worker,
            started_unix=started,
        )
    return JobOutcome(job, "done", result, None, "", "", t1 - t0, 0.0, worker, cpu, started)


class PullQueue:
    """The pending jobs of a backend, pulled from an iterator one at a time, only when the
    backend has a free slot (a sequential campaign decides what comes next as outcomes arrive).

    It answers like the deque it replaces: truth (is there a next job? asked of the source's
    ``has_next()`` where it has one, so that nothing is handed out early), ``popleft()`` (the
    next job) and ``appendleft(job)`` (give back a job that could not be sent).
    """

    def __init__(self, jobs: Iterable[Job]):
        self._source = iter(jobs)
        self._back: deque[Job] = deque()
        self._has_next = getattr(jobs, "has_next", None)

    def __bool__(self) -> bool:
        if self._back:
            return True
        if self._has_next is not None:
            return bool(self._has_next())
        job = next(self._source, None)
        if job is None:
            return False
        self._back.append(job)
        return True

    def popleft(self) -> Job:
        if self._back:
            return self._back.popleft()
        return next(self._source)

    def appendleft(self, job: Job) -> None:
        self._back.appendleft(job)
