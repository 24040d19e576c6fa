"""Worker processes on this machine (the ``local`` backend), on joblib's loky executor.

:class:`LocalEngine` keeps one loky ``ProcessPoolExecutor`` of ``n`` workers and at most ``n`` jobs
submitted, pulling the next job from its iterator only when one returns. Each worker imports the
executor (and lets it warm up) as it starts, in the executor's initializer, so the workers start
while the parent is still in ``prepare``; the prepared :class:`WorkerContext` is pickled once into a
file of the engine's private folder and loaded by each worker once, before its first job.

A worker that dies (a segfault, the out-of-memory killer, ``kill -9``) breaks a loky executor:
every future in flight fails with ``TerminatedWorkerError`` and loky SIGKILLs the other workers.
The engine then:

- reads the exit codes of the workers at the moment the executor broke (a callback of the failed
  futures, which loky runs before it ends the other workers), and which job each dead worker
  held (every worker writes the id of the job it starts into ``<pid>.job``); that job is recorded
  failed with the cause (``WorkerDied: ... segmentation fault (SIGSEGV)``);
- runs every other job that was in flight again, alone, in a fresh single-worker executor: one
  that kills its worker there is recorded failed, the others complete and are stored once;
- starts a new executor of ``n`` workers and goes on with the remaining jobs.

The cost of a dead worker is the start of fresh workers (about a second each) and one more run of
each innocent job that was in flight. A worker ended by SIGTERM, SIGINT or SIGHUP was stopped, not
broken (SLURM's ``scancel`` signals every process of the job): the run is interrupted
(:class:`pantowind.errors.Interrupted`). Workers ignore SIGINT (a Ctrl-C in the terminal reaches the
whole process group; the parent decides), die with the parent (``PR_SET_PDEATHSIG`` on Linux) and do
not run the parent's ``__main__`` (loky's default ``loky`` start method).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import shutil
import signal
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, Future, wait
from multiprocessing.connection import wait as wait_sentinels
from pathlib import Path
from typing import Any

from joblib.externals.loky import BrokenProcessPool, ProcessPoolExecutor
from joblib.externals.loky.backend import get_context, resource_tracker

from ..errors import Interrupted, RunStopped
from ._jobs import Job
from ._signals import signals_blocked
from ._store import JobOutcome

#: Signals that mean "stop the run" when they end a worker (not a failure of its job).
STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)
#: Seconds a worker has to exit after SIGTERM before it is SIGKILLed.
TERMINATE_GRACE_S = 3.0
CONTEXT_FILE = "context.pickle"

_CAUSES = {
    signal.SIGKILL: "killed by SIGKILL (kill -9, or the out-of-memory killer)",
    signal.SIGSEGV: "segmentation fault (SIGSEGV)",
    signal.SIGBUS: "bus error (SIGBUS)",
    signal.SIGABRT: "aborted (SIGABRT)",
    signal.SIGFPE: "floating-point exception (SIGFPE)",
    signal.SIGILL: "illegal instruction (SIGILL)",
}


def exit_cause(exitcode: int | None) -> str:
    """Words for a worker's exit code (negative: the signal that ended it)."""
    if exitcode is None:
        return "still running"
    if exitcode < 0:
        sig = signal.Signals(-exitcode)
        return _CAUSES.get(sig, f"ended by {sig.name}")
    return f"exited with status {exitcode}"


# ------------------------------------------------------------------------------ in the workers
_loaded: dict[str, Any] = {}  # {folder: WorkerContext}, filled by the first job of a worker


def _die_with_parent(parent_pid: int) -> None:
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)


def _init_worker(parent_pid: int, executor_spec: str) -> None:
    """The executor's initializer: runs once in every worker as it starts (SIGINT blocked)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT])
    _die_with_parent(parent_pid)
    from ._executor import load_executor

    warm = getattr(load_executor(executor_spec), "warm_up", None)
    if warm is not None:
        warm()


def _started() -> int:
    return os.getpid()


def _write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _run_job(folder: str, job: Job) -> JobOutcome:
    """One job in a worker; the context is loaded from ``folder`` by the worker's first job."""
    from ._work import execute_job

    context = _loaded.get(folder)
    if context is None:
        with open(Path(folder, CONTEXT_FILE), "rb") as fh:
            context = _loaded[folder] = pickle.load(fh)
        with open(Path(folder, f"{os.getpid()}.context"), "a") as fh:  # LocalEngine.context_loads
            fh.write(f"{job.job_id}\n")
    _write(Path(folder, f"{os.getpid()}.job"), job.job_id)
    return execute_job(context, job)


# ------------------------------------------------------------------------------ in the parent
class _Workers:
    """One loky executor, its processes, and their exit codes when it broke."""

    def __init__(self, n: int, executor_spec: str):
        self.executor = ProcessPoolExecutor(
            n, context=get_context("loky"), initializer=_init_worker,
            initargs=(os.getpid(), executor_spec), timeout=None)
        # the n processes start now, and (like loky's thread) with SIGINT blocked
        with signals_blocked(signal.SIGINT):
            self.executor.submit(_started)
        # loky has no public list of its processes: {pid: process}, taken once they are started
        self.processes = dict(self.executor._processes)
        self.exit_codes: dict[int, int] | None = None  # {pid: code} of the dead, at the break
        self._submitter = threading.get_ident()

    def submit(self, folder: str, job: Job) -> Future:
        future = self.executor.submit(_run_job, folder, job)
        future.add_done_callback(self._on_done)
        return future

    def _on_done(self, future: Future) -> None:
        # loky sets the exception of every future in flight and only then SIGKILLs the other
        # workers; this callback runs in loky's thread between the two, so the workers dead now
        # are those that broke the executor. (Called in the submitting thread only when the
        # future had already failed: too late to tell, nobody is blamed.)
        if self.exit_codes is not None or not isinstance(future.exception(), BrokenProcessPool):
            return
        if threading.get_ident() == self._submitter:
            self.exit_codes = {}
            return
        self.exit_codes = {pid: p.exitcode for pid, p in self._all().items()
                           if p.exitcode is not None}

    def _all(self) -> dict[int, Any]:
        # with those loky started in place of a worker that exited on its own (a memory leak)
        self.processes.update(self.executor._processes)
        return self.processes

    def pids(self) -> list[int]:
        return list(self._all())

    def stop(self, grace_s: float = TERMINATE_GRACE_S) -> None:
        """SIGTERM the workers, SIGKILL those still there after ``grace_s``; shut loky down."""
        alive = {p.sentinel: p for p in self._all().values()}
        alive = {s: p for s, p in alive.items() if not wait_sentinels([s], 0)}
        for p in alive.values():
            with contextlib.suppress(OSError):
                os.kill(p.pid, signal.SIGTERM)
        deadline = time.monotonic() + grace_s
        while alive and time.monotonic() < deadline:
            for s in wait_sentinels(list(alive), deadline - time.monotonic()):
                alive.pop(s)
        for p in alive.values():
            with contextlib.suppress(OSError):
                os.kill(p.pid, signal.SIGKILL)
        self.executor.shutdown(wait=False, kill_workers=True)


def _died(job: Job, pid: int, code: int | None) -> JobOutcome:
    return JobOutcome(job, "failed",
                      error=f"WorkerDied: the worker process running this job died: "
                            f"{exit_cause(code)}",
                      worker=f"{os.uname().nodename}:{pid}", started_unix=time.time())


def _check_stopped(codes: dict[int, int]) -> None:
    for code in codes.values():
        if code < 0 and signal.Signals(-code) in STOP_SIGNALS:
            raise Interrupted(-code, f"a worker process was stopped by "
                              f"{signal.Signals(-code).name}")


class LocalEngine:
    """``n`` loky worker processes; :meth:`run` streams the outcomes of an iterator of jobs."""

    def __init__(self, n: int, executor_spec: str):
        self.n = n
        self.executor_spec = executor_spec
        self.restarts = 0  # executors started again after a dead worker
        self.folder = tempfile.mkdtemp(prefix="pantowind-workers-")
        # removed by loky's resource tracker if this process dies before terminate()
        resource_tracker.register(self.folder, "folder")
        self._workers: _Workers | None = _Workers(n, executor_spec)
        self._alone: _Workers | None = None

    def pids(self) -> list[int]:
        """Worker processes (of the executor and of a job running alone)."""
        return [pid for w in (self._workers, self._alone) if w is not None for pid in w.pids()]

    def context_loads(self) -> int:
        """How many times worker processes have loaded the context so far (once each)."""
        return sum(len(p.read_text().splitlines()) for p in Path(self.folder).glob("*.context"))

    def run(self, context: Any, jobs: Iterator[Job]) -> Iterator[JobOutcome]:
        """Outcomes in completion order; the next job is taken from ``jobs`` only when a worker
        is free. A job whose worker died comes back failed with the cause."""
        tmp = Path(self.folder, f".{CONTEXT_FILE}.tmp")
        with tmp.open("wb") as fh:
            pickle.dump(context, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, Path(self.folder, CONTEXT_FILE))
        jobs = iter(jobs)
        backlog: deque[Job] = deque()  # taken from ``jobs`` but not submitted (executor broken)
        in_flight: dict[Future, Job] = {}
        while True:
            while len(in_flight) < self.n:
                job = backlog.popleft() if backlog else next(jobs, None)
                if job is None:
                    break
                try:
                    in_flight[self._workers.submit(self.folder, job)] = job
                except BrokenProcessPool:
                    backlog.appendleft(job)
                    break
            if not in_flight and not backlog:
                return
            done, _ = wait(in_flight, timeout=1.0, return_when=FIRST_COMPLETED)
            is_broken = bool(backlog) or any(
                isinstance(f.exception(), BrokenProcessPool) for f in done)
            if is_broken:  # every future still in flight fails (or has its result) at once
                done, _ = wait(in_flight)
            broken: list[Job] = []
            for future in done:
                job = in_flight.pop(future)
                outcome = self._outcome(future, job)
                if outcome is None:
                    broken.append(job)
                else:
                    yield outcome
            if is_broken:
                yield from self._recover(broken)

    @staticmethod
    def _outcome(future: Future, job: Job) -> JobOutcome | None:
        exc = future.exception()
        if exc is None:
            return future.result()
        if isinstance(exc, BrokenProcessPool):
            return None
        return JobOutcome(job, "failed", error=f"result cannot be sent to the parent "
                          f"({type(exc).__name__}: {exc})")

    def _holder(self, pid: int) -> str | None:
        try:
            return Path(self.folder, f"{pid}.job").read_text()
        except OSError:
            return None

    def _recover(self, broken: list[Job]) -> Iterator[JobOutcome]:
        """The executor broke: the jobs of dead workers failed, the others run alone, then a
        new executor."""
        workers, self._workers = self._workers, None
        codes = workers.exit_codes or {}
        workers.stop(grace_s=0.0)
        _check_stopped(codes)
        held = {self._holder(pid): pid for pid in codes}
        for pid in workers.pids():
            with contextlib.suppress(OSError):
                Path(self.folder, f"{pid}.job").unlink()
        for job in broken:
            if job.job_id in held:
                yield _died(job, held[job.job_id], codes[held[job.job_id]])
        for job in broken:
            if job.job_id not in held:
                yield self._run_alone(job)
        self._workers = _Workers(self.n, self.executor_spec)
        self.restarts += 1

    def _run_alone(self, job: Job) -> JobOutcome:
        """``job`` in a fresh single-worker executor: its outcome, or failed if it kills it."""
        self._alone = alone = _Workers(1, self.executor_spec)
        try:
            future = alone.submit(self.folder, job)
            while not wait([future], timeout=1.0).done:
                pass
            outcome = self._outcome(future, job)
            if outcome is not None:
                return outcome
            codes = alone.exit_codes or {}
            _check_stopped(codes)
            (pid,) = alone.pids()
            if pid not in codes:  # the executor broke with its worker alive
                return JobOutcome(job, "failed", error=f"{type(future.exception()).__name__}: "
                                  f"{future.exception()}", worker=f"{os.uname().nodename}:{pid}")
            if self._holder(pid) != job.job_id:
                raise RunStopped(f"worker processes die as they start ({exit_cause(codes[pid])})")
            return _died(job, pid, codes[pid])
        finally:
            alone.stop(grace_s=0.0)
            with contextlib.suppress(OSError):
                Path(self.folder, f"{alone.pids()[0]}.job").unlink()
            self._alone = None

    def close(self) -> None:
        """Stop the workers (SIGTERM, SIGKILL after the grace time) and remove the folder; jobs
        in flight are lost (the caller does not store them)."""
        for w in (self._workers, self._alone):
            if w is not None:
                w.stop()
        self._workers = self._alone = None
        if os.path.isdir(self.folder):
            shutil.rmtree(self.folder, ignore_errors=True)
            with contextlib.suppress(Exception):
                resource_tracker.unregister(self.folder, "folder")

    terminate = close
