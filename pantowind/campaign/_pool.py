"""Worker processes on this machine, one job at a time each (the ``local`` backend).

Each worker is a spawned Python process with its own pipe to the parent. It imports the executor
(and lets it warm up) as soon as it starts, receives the pickled :class:`WorkerContext` once, then
runs one job per message and sends its :class:`JobOutcome` back. Because the parent knows which job
each worker holds, a worker that dies (a segfault, the out-of-memory killer, ``kill -9``) costs
exactly that job: it is returned as a failed outcome with the cause, a new worker is started, and
the other jobs go on.

Workers ignore SIGINT (a Ctrl-C in the terminal reaches the whole process group; the parent decides
what happens) and die with the parent (``PR_SET_PDEATHSIG`` on Linux; elsewhere they exit when
their pipe closes). A worker that ends by SIGTERM, SIGINT or SIGHUP was stopped, not broken (SLURM's
``scancel`` signals every process of the job): the run is interrupted, its job is not recorded.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import pickle
import signal
import sys
import time
import types
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

from ..errors import Interrupted, RunStopped
from ._jobs import Job
from ._signals import signals_blocked
from ._store import JobOutcome
from ._work import PullQueue

#: Signals that mean "stop the run" when they end a worker (not a failure of its job).
STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)
#: Seconds a worker has to exit after SIGTERM before it is SIGKILLed.
TERMINATE_GRACE_S = 3.0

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


def _die_with_parent(parent_pid: int) -> None:
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)


def worker_main(conn: Connection, executor_spec: str, parent_pid: int) -> None:
    """Body of a worker process."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT])
    _die_with_parent(parent_pid)
    try:
        payload = conn.recv_bytes()  # at once: the parent does not wait while this one imports
        from ._executor import load_executor
        from ._work import execute_job

        warm = getattr(load_executor(executor_spec), "warm_up", None)
        if warm is not None:
            warm()
        context = pickle.loads(payload)
        del payload
        while True:
            job = conn.recv()
            if job is None:
                return
            outcome = execute_job(context, job)
            try:
                conn.send(outcome)
            except (pickle.PicklingError, TypeError, AttributeError) as exc:
                conn.send(JobOutcome(job, "failed", error=f"result cannot be sent to the parent "
                                     f"({type(exc).__name__}: {exc})", worker=outcome.worker))
    except (EOFError, OSError):  # the parent went away
        return


@contextlib.contextmanager
def _main_module_hidden() -> Iterator[None]:
    """Start a worker without running the parent's ``__main__`` again in it (what the spawn start
    method does by default): a user's script without an ``if __name__ == "__main__":`` guard
    would otherwise start its campaign again in every worker. Everything a worker unpickles must
    therefore be importable by module name (as with Dask)."""
    main = sys.modules.get("__main__")
    sys.modules["__main__"] = types.ModuleType("__main__")
    try:
        yield
    finally:
        if main is not None:
            sys.modules["__main__"] = main


@dataclass
class _Worker:
    process: Any
    conn: Connection
    job: Job | None = None
    ready: bool = False  # has received the context


class LocalPool:
    """``n`` worker processes; :meth:`run` streams the outcomes of a list of jobs."""

    def __init__(self, n: int, executor_spec: str):
        self.n = n
        self.executor_spec = executor_spec
        self._ctx = mp.get_context("spawn")
        self._payload: bytes | None = None
        self.workers: list[_Worker] = [self._start() for _ in range(n)]
        self.restarts = 0

    def pids(self) -> list[int]:
        return [w.process.pid for w in self.workers if w.process.pid is not None]

    def _start(self) -> _Worker:
        parent, child = self._ctx.Pipe(duplex=True)
        process = self._ctx.Process(target=worker_main, args=(child, self.executor_spec,
                                                              os.getpid()), daemon=True)
        with signals_blocked(signal.SIGINT), _main_module_hidden():
            process.start()  # the worker starts with SIGINT blocked
        child.close()
        worker = _Worker(process, parent)
        if self._payload is not None:
            self._send_context(worker)
        return worker

    def _send_context(self, worker: _Worker) -> None:
        try:
            worker.conn.send_bytes(self._payload)
            worker.ready = True
        except (BrokenPipeError, ConnectionResetError, EOFError):
            pass  # it died already; its sentinel says so

    def run(self, context: Any, jobs: Iterable[Job]) -> Iterator[JobOutcome]:
        """Outcomes in completion order; a job whose worker died comes back failed."""
        self._payload = pickle.dumps(context, protocol=pickle.HIGHEST_PROTOCOL)
        for w in self.workers:
            self._send_context(w)
        queue = PullQueue(jobs)  # pulled one job at a time, when a worker is free
        failed_starts = 0
        while queue or any(w.job is not None for w in self.workers):
            for w in self.workers:
                if w.job is None and queue and w.ready and w.process.is_alive():
                    job = queue.popleft()
                    try:
                        w.conn.send(job)
                        w.job = job
                    except (BrokenPipeError, ConnectionResetError):
                        queue.appendleft(job)
            conns = {w.conn: w for w in self.workers if w.job is not None}
            sentinels = {w.process.sentinel: w for w in self.workers}
            for ready in wait(list(conns) + list(sentinels), timeout=1.0):
                w = conns.get(ready) or sentinels[ready]
                if w not in self.workers:
                    continue  # already replaced in this round
                outcome = self._receive(w)
                if outcome is not None:
                    yield outcome
                if w.process.is_alive():
                    continue
                lost = self._replace(w, restart=bool(queue))
                if lost is not None:
                    yield lost
                else:
                    failed_starts += 1
                    if failed_starts > 3 * self.n:
                        raise RunStopped("worker processes die as they start "
                                         f"({exit_cause(w.process.exitcode)})")

    def _receive(self, w: _Worker) -> JobOutcome | None:
        """The outcome the worker sent, if any (None on EOF: the worker died)."""
        if w.job is None:
            return None
        try:
            if not w.conn.poll():
                return None
            outcome = w.conn.recv()
        except (EOFError, OSError):
            return None
        w.job = None
        return outcome

    def _replace(self, w: _Worker, restart: bool) -> JobOutcome | None:
        """A worker has ended: its job as a failed outcome (None if it held none); a new worker
        takes its place if there is work left (``restart``)."""
        w.process.join()
        code = w.process.exitcode
        if code is not None and code < 0 and signal.Signals(-code) in STOP_SIGNALS:
            raise Interrupted(-code, f"a worker process was stopped by "
                              f"{signal.Signals(-code).name}")
        job, w.job = w.job, None
        w.conn.close()
        if restart:
            self.workers[self.workers.index(w)] = self._start()
            self.restarts += 1
        else:
            self.workers.remove(w)
        if job is None:
            return None
        return JobOutcome(job, "failed",
                          error=f"WorkerDied: the worker process running this job died: "
                                f"{exit_cause(code)}",
                          worker=f"{os.uname().nodename}:{w.process.pid}",
                          started_unix=time.time())

    def close(self) -> None:
        """Ask idle workers to exit; stop the rest."""
        for w in self.workers:
            with contextlib.suppress(OSError, ValueError):
                if w.job is None and w.process.is_alive():
                    w.conn.send(None)
        deadline = time.monotonic() + 1.0
        for w in self.workers:
            w.process.join(max(0.0, deadline - time.monotonic()))
        self.terminate()

    def terminate(self) -> None:
        """SIGTERM every worker, SIGKILL those still there after the grace time; jobs in flight
        are lost (the caller does not store them)."""
        for w in self.workers:
            if w.process.is_alive():
                with contextlib.suppress(OSError):
                    w.process.terminate()
        deadline = time.monotonic() + TERMINATE_GRACE_S
        for w in self.workers:
            w.process.join(max(0.0, deadline - time.monotonic()))
            if w.process.is_alive():
                w.process.kill()
                w.process.join()
            with contextlib.suppress(OSError):
                w.conn.close()
