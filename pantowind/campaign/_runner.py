"""The resumable campaign runner.

``run_campaign`` expands the jobs, opens (or resumes) the store, builds the shared state once in the
parent (``executor.prepare``), hands the pending jobs one by one to worker processes (``local``:
:class:`~pantowind.campaign._local.LocalEngine`, joblib's loky workers on this machine; ``dask``:
a Dask cluster; ``serial``: this process), and writes every outcome as it arrives. Workers only
compute; the parent is the only writer.

Faults (what each does, and what the user does next: docs/campaigns.md, "Faults"):

- a job that raises, or whose worker process dies: recorded as failed with the cause; the others
  go on; exit status 1; ``--retry-failed`` reruns it;
- SIGINT / SIGTERM: workers stopped, jobs in flight discarded, the store closed; exit 130 / 143
  (:class:`pantowind.errors.Interrupted`); a second signal ends the process at once;
- a store write that fails (disk full, quota, directory removed), a lost Dask scheduler: the run
  stops with :class:`pantowind.errors.RunStopped` (exit 1); no record is left half-written.
"""

from __future__ import annotations

import os
import sys
import time
import traceback
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigError, Interrupted, RunStopped
from ._jobs import Job, expand_jobs
from ._schema import Campaign
from ._signals import StopOnSignal
from ._store import JobOutcome, StoreWriter, read_manifest, reusable_records, scan_records
from ._work import WorkerContext, execute_job

BACKENDS = ("local", "serial", "dask")


def prepare_groups(campaign: Campaign, jobs: list[Job]) -> dict[str, list[str]]:
    """Variants of ``jobs`` grouped by the physics ``prepare`` builds from: ``{key: [names]}``
    (the executor's ``prepare_key(config)`` if it has one, else the variant's resolved physics).
    Variants that differ only where prepare does not look share one prepared state."""
    from ._canonical import content_hash

    key_of = getattr(campaign.executor, "prepare_key", None)
    groups: dict[str, list[str]] = {}
    for name in dict.fromkeys(j.variant for j in jobs):
        v = campaign.variant(name)
        key = content_hash(key_of(v.physics) if key_of is not None else v.resolved)
        groups.setdefault(key, []).append(name)
    return groups


def prepare_all(
    campaign: Campaign, jobs: list[Job], speeds: list[float]
) -> dict[str, Any]:
    """``{variant name: prepared state}``: ``executor.prepare`` once per distinct physics."""
    out: dict[str, Any] = {}
    for names in prepare_groups(campaign, jobs).values():
        prepared = campaign.executor.prepare(campaign.variant(names[0]).physics, speeds)
        for name in names:
            out[name] = prepared
    return out


def add_statistics(campaign: Campaign, outcome: JobOutcome) -> JobOutcome:
    """In the parent: the per-job statistics of a finished simulation (about 10 ms per job;
    doing it here keeps the assessment package, and its imports, out of the workers). If they
    raise, the job is failed and keeps its histories."""
    if outcome.status != "done" or outcome.result is None:
        return outcome
    t0 = time.perf_counter()
    try:
        physics = campaign.variant(outcome.job.variant).physics
        outcome.statistics = list(campaign.executor.statistics(physics, outcome.result))
    except Exception as exc:
        outcome.status = "failed"
        outcome.statistics = None
        outcome.error = f"statistics: {type(exc).__name__}: {exc}"
        outcome.traceback = traceback.format_exc()
    outcome.statistics_s = time.perf_counter() - t0
    return outcome


@dataclass
class RunSummary:
    """What a call of :func:`run_campaign` did and timed (times in s, wall clock)."""

    out_dir: Path
    total: int
    done: int
    failed: int
    pending: int
    ran: int = 0
    found_done: int = 0
    reused: int = 0  # done records copied in from other stores (``reuse``)
    rerun_damaged: list[tuple[str, str]] = field(default_factory=list)
    failures: list[tuple[str, str]] = field(default_factory=list)  # (job_id, error) of this call
    wall_s: float = 0.0
    prepare_s: float = 0.0
    simulation_s: float = 0.0  # sum over jobs of the in-worker simulation time
    statistics_s: float = 0.0  # sum over jobs of the in-worker statistics time
    store_s: float = 0.0  # parent time spent writing records and the index
    n_workers: int = 1
    simulation_cpu_s: float = 0.0  # sum over jobs of the worker's CPU time in the simulation
    prepare_cpu_s: float = 0.0  # CPU time of the parent in prepare
    #: sequential campaigns: one row per cell (``_sequential.CELL_COLUMNS``); None when fixed
    cells: list[dict[str, Any]] | None = None

    @property
    def exit_code(self) -> int:
        """0 when every job of the campaign is done (sequential: every cell decided or at its
        maximum), 1 otherwise."""
        if self.cells is not None:
            return 0 if all(c["stop_reason"] in ("decided", "maximum reached")
                            for c in self.cells) else 1
        return 0 if self.done == self.total else 1


@dataclass
class PlannedJob:
    job: Job
    status: str  # "done", "failed" (stored), "reuse" (in a --reuse store) or "pending"


def plan(campaign: Campaign, out_dir: str | Path,
         reuse: Sequence[str | Path] = (), variants: Sequence[str] = ()) -> list[PlannedJob]:
    """Jobs with their stored status (read-only: for ``--dry-run``); ``reuse`` and ``variants``
    as in :func:`run_campaign` (status ``reuse`` for a pending job a run would copy in). Refuses,
    like a run would, a store written by a different campaign."""
    from ._store import check_compatible, refusal, refuse_foreign_dir

    out_dir = Path(out_dir)
    refuse_foreign_dir(out_dir)
    rows: dict[str, dict[str, Any]] = {}
    manifest = read_manifest(out_dir) if out_dir.is_dir() else None
    if manifest is not None:
        reasons = check_compatible(out_dir, manifest, campaign)
        if reasons:
            raise refusal(out_dir, reasons)
        rows = scan_records(out_dir)
    jobs = expand_jobs(campaign, variants)
    reused = reusable_records(reuse, (j.job_id for j in jobs if j.job_id not in rows),
                              campaign.fingerprint, out_dir) if reuse else {}
    return [
        PlannedJob(job, rows[job.job_id]["status"] if job.job_id in rows
                   else "reuse" if job.job_id in reused else "pending")
        for job in jobs
    ]


def default_n_jobs() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def run_campaign(
    campaign: Campaign,
    out_dir: str | Path,
    n_jobs: int | None = None,
    *,
    retry_failed: bool = False,
    backend: str = "local",
    scheduler: str | None = None,
    progress: bool = True,
    cluster: Any = None,
    reuse: Sequence[str | Path] = (),
    variants: Sequence[str] = (),
) -> RunSummary:
    """Run (or resume) ``campaign`` into the store ``out_dir``; returns a :class:`RunSummary`.

    ``backend``: ``local`` (``n_jobs`` worker processes on this machine; default: the cores
    available to this process), ``serial`` (the jobs one after another in this process: no worker
    start-up, but a job that crashes the process ends the run) or ``dask``. ``n_jobs`` with dask:
    the number of tasks in flight (default: twice the cluster's threads). ``scheduler``: address
    of a running dask scheduler (``tcp://host:8786``); without it (and without ``cluster``, a
    ``distributed`` cluster object) the dask backend starts a ``LocalCluster`` with ``n_jobs``
    single-threaded workers. Jobs already done are skipped, failed ones too unless
    ``retry_failed``; damaged records are moved aside and rerun. ``reuse``: other stores whose
    done records of this campaign's jobs (same job id, verified) are copied in instead of being
    run, e.g. a campaign that shares some (U, I, variant) points with another. ``variants``: run
    only the jobs of these variants (e.g. one just added to the file); the others are left as they
    are, and the summary counts the selected jobs only.

    Raises :class:`ConfigError` (bad input, refused resume, unreachable scheduler),
    :class:`pantowind.errors.Interrupted` (SIGINT/SIGTERM, in the main thread) and
    :class:`pantowind.errors.RunStopped` (store not writable, scheduler lost); in every case what
    was stored is kept and the same call resumes.
    """
    if backend not in BACKENDS:
        raise ConfigError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}",
                          key="--backend")
    if scheduler and backend != "dask":
        raise ConfigError("--scheduler needs --backend dask", key="--scheduler")
    if n_jobs is not None and n_jobs < 1:
        raise ConfigError(f"expected -j >= 1, got {n_jobs}", key="-j")
    jobs = expand_jobs(campaign, variants)
    with StopOnSignal() as stop:
        return _run_campaign(campaign, jobs, Path(out_dir), n_jobs, retry_failed, backend,
                             scheduler, progress, cluster, stop, tuple(reuse))


def _run_campaign(campaign: Campaign, jobs: list[Job], out_dir: Path, n_jobs: int | None,
                  retry_failed: bool, backend: str, scheduler: str | None, progress: bool,
                  cluster: Any, stop: StopOnSignal,
                  reuse: tuple[str | Path, ...] = ()) -> RunSummary:
    t_start = time.perf_counter()
    writer = StoreWriter(out_dir, campaign, critical=stop.critical)
    writer.precheck()  # refuses a foreign directory or a changed campaign; writes nothing
    pool = session = None
    try:
        # The shared state is built before the store is created or changed, so that a problem
        # only prepare() can see (a preset that does not exist, a train speed above the wave
        # speed) leaves nothing behind.
        stored = scan_records(writer.dir) if writer.dir.is_dir() else {}
        pending = _pending(jobs, stored, retry_failed)
        if campaign.stopping.sequential and pending:
            pending = _still_needed(campaign, writer.dir, jobs, stored, pending, retry_failed)
        reused = reusable_records(reuse, (j.job_id for j in pending), campaign.fingerprint,
                                  writer.dir) if reuse else {}
        pending = [j for j in pending if j.job_id not in reused]
        if backend == "local" and pending:
            # started now, so that the workers import the physics while the parent prepares
            from ._local import LocalEngine

            pool = LocalEngine(min(n_jobs or default_n_jobs(), len(pending)),
                               campaign.executor_spec)
            stop.add_pids(pool.pids)
        if backend == "dask" and pending:
            session = _dask_session(scheduler, cluster, n_jobs)
        t0, c0 = time.perf_counter(), time.process_time()
        prepared = None
        speeds: set[float] = set()
        try:
            if pending:
                speeds = {j.wind_speed_mps for j in pending}
                prepared = prepare_all(campaign, pending, sorted(speeds))
        finally:
            prepare_s, prepare_cpu_s = time.perf_counter() - t0, time.process_time() - c0
        _open_store(writer)
        _adopt(writer, reused)
        summary = _run(campaign, writer, jobs, retry_failed, progress, prepared, speeds,
                       _Backend(backend, n_jobs, pool, session), stop)
        summary.reused = len(reused)
        summary.prepare_s += prepare_s
        summary.prepare_cpu_s += prepare_cpu_s
    finally:
        if pool is not None:
            pool.terminate()
        if session is not None:
            session.close()
        t_close = time.perf_counter()
        writer.close()
    summary.store_s += time.perf_counter() - t_close
    summary.wall_s = time.perf_counter() - t_start
    return summary


def _open_store(writer: StoreWriter) -> None:
    try:
        writer.open()
    except OSError as exc:
        raise RunStopped(_write_failure(writer, exc, "cannot create or update the store")) from None


def _adopt(writer: StoreWriter, records: dict[str, Path]) -> None:
    for job_id, record in records.items():
        try:
            writer.adopt(record)
        except OSError as exc:
            raise RunStopped(_write_failure(
                writer, exc, f"cannot copy the record of job {job_id} into")) from None


def _write_failure(writer: StoreWriter, exc: OSError, what: str) -> str:
    where = exc.filename or writer.dir
    return (f"{what} {writer.dir}: {exc.strerror or exc} ({where}). No record is half-written; "
            f"once the cause is fixed (space, quota, the directory), run the same command again "
            f"to resume")


def _pending(jobs: list[Job], rows: dict[str, dict[str, Any]], retry_failed: bool) -> list[Job]:
    skip = {"done"} if retry_failed else {"done", "failed"}
    return [j for j in jobs if rows.get(j.job_id, {}).get("status") not in skip]


def _still_needed(campaign: Campaign, store_dir: Path, jobs: list[Job],
                  rows: dict[str, dict[str, Any]], pending: list[Job],
                  retry_failed: bool) -> list[Job]:
    """``pending``, or none of it when every cell of a sequential campaign has stopped already
    (a resume of a finished sequential run starts no worker)."""
    feed = _feed(campaign, store_dir, jobs, rows, retry_failed)
    return pending if feed.has_next() else []


def _feed(campaign: Campaign, store_dir: Path, jobs: list[Job],
          rows: dict[str, dict[str, Any]], retry_failed: bool) -> Any:
    """The :class:`~pantowind.campaign._sequential.SequentialScheduler` of a sequential campaign
    over the store's records ``rows``."""
    from ._sequential import SequentialScheduler, decider
    from ._store import JOBS, read_record_statistics

    def statistics(job_id: str) -> list[dict[str, Any]]:
        return read_record_statistics(store_dir / JOBS / f"{job_id}.h5")

    return SequentialScheduler(jobs, rows, statistics, decider(campaign), retry_failed)


@dataclass
class _Backend:
    name: str
    n_jobs: int | None
    pool: Any = None  # LocalEngine for "local"
    session: Any = None  # DaskSession for "dask"


def _run(
    campaign: Campaign,
    writer: StoreWriter,
    jobs: list[Job],
    retry_failed: bool,
    progress: bool,
    prepared: dict[str, Any] | None,
    prepared_speeds: set[float],
    backend: _Backend,
    stop: StopOnSignal,
) -> RunSummary:
    from tqdm import tqdm

    rows = writer.rows
    status = {j.job_id: rows[j.job_id]["status"] if j.job_id in rows else "pending" for j in jobs}
    pending = _pending(jobs, rows, retry_failed)
    feed = _feed(campaign, writer.dir, jobs, rows, retry_failed) if (
        campaign.stopping.sequential) else None
    if feed is not None and not feed.has_next():
        pending = []
    summary = RunSummary(
        out_dir=writer.dir,
        total=len(jobs),
        done=sum(s == "done" for s in status.values()),
        failed=sum(s == "failed" for s in status.values()),
        pending=len(pending),
        found_done=sum(s == "done" for s in status.values()),
        rerun_damaged=list(writer.moved_aside),
    )
    try:
        _sequential_progress(summary, feed, writer)
    except OSError as exc:
        raise RunStopped(_write_failure(writer, exc, "cannot write the cells of")) from None
    if not pending:
        return summary

    speeds = {j.wind_speed_mps for j in pending}
    if prepared is None or not speeds <= prepared_speeds or not (
        {j.variant for j in pending} <= set(prepared)
    ):
        # the verification found damaged records of speeds (or variants) that had nothing
        # pending before
        t0 = time.perf_counter()
        prepared = prepare_all(campaign, pending, sorted(speeds | prepared_speeds))
        summary.prepare_s = time.perf_counter() - t0
    # variants of the same physics share one prepared object (pickled once with the context)
    context = WorkerContext(campaign.executor, prepared)

    bar = tqdm(
        total=len(jobs) - len(pending) + (summary.pending if feed is not None else len(pending)),
        initial=len(jobs) - len(pending),
        desc=campaign.name,
        unit="job",
        disable=not progress,
        file=sys.stderr,
        dynamic_ncols=True,
        smoothing=0.1,
    )
    failed_now = 0 if retry_failed else summary.failed
    bar.set_postfix(failed=failed_now)
    last_index = time.perf_counter()
    try:
        for outcome in _outcomes(context, feed if feed is not None else pending, backend,
                                 summary):
            outcome = add_statistics(campaign, outcome)
            t_w = time.perf_counter()
            try:
                writer.write(outcome)
            except OSError as exc:
                raise RunStopped(_write_failure(
                    writer, exc, f"cannot write the record of job {outcome.job.job_id} into")
                ) from None
            previous = status[outcome.job.job_id]
            status[outcome.job.job_id] = outcome.status
            summary.ran += 1
            summary.pending -= 1
            summary.simulation_s += outcome.elapsed_s
            summary.simulation_cpu_s += outcome.cpu_s
            summary.statistics_s += outcome.statistics_s
            if previous == "failed":
                summary.failed -= 1
            if outcome.status == "done":
                summary.done += 1
            else:
                summary.failed += 1
                failed_now += 1
                summary.failures.append((outcome.job.job_id, outcome.error))
            if feed is not None:
                feed.record(outcome.job, outcome.status)
                _sequential_progress(summary, feed, None)
                bar.total = bar.n + 1 + summary.pending
            now = time.perf_counter()
            if now - last_index > 2.0:
                try:
                    writer.write_index()
                    _sequential_progress(summary, feed, writer)
                except OSError as exc:
                    raise RunStopped(_write_failure(writer, exc, "cannot write the index of"))\
                        from None
                last_index = now
            summary.store_s += time.perf_counter() - t_w
            bar.set_postfix(failed=failed_now, refresh=False)
            bar.update(1)
    except (Interrupted, RunStopped) as exc:
        exc.summary = summary  # type: ignore[attr-defined]
        raise
    finally:
        bar.close()
    try:
        _sequential_progress(summary, feed, writer)
    except OSError as exc:
        raise RunStopped(_write_failure(writer, exc, "cannot write the cells of")) from None
    return summary


def _sequential_progress(summary: RunSummary, feed: Any, writer: StoreWriter | None) -> None:
    """A sequential run's cells into ``summary`` (and, with ``writer``, into ``cells.csv``);
    ``summary.pending`` becomes the current estimate of the jobs still needed."""
    if feed is None:
        return
    from ._sequential import write_cells

    summary.cells = feed.cell_rows()
    summary.pending = feed.estimate_remaining()
    if writer is not None:
        with writer.critical():
            write_cells(writer.dir, summary.cells)


def _outcomes(context: WorkerContext, pending: Iterable[Job], backend: _Backend,
              summary: RunSummary):
    """Outcomes in completion order; every backend pulls the next job from ``pending`` only when
    it has a free slot (a sequential campaign's scheduler decides it as outcomes arrive)."""
    if backend.name == "serial":
        summary.n_workers = 1
        for job in pending:
            yield execute_job(context, job)
    elif backend.name == "local":
        summary.n_workers = backend.pool.n
        yield from backend.pool.run(context, iter(pending))
    else:
        from ._dask import dask_outcomes

        summary.n_workers = backend.session.n_workers()
        yield from dask_outcomes(backend.session, context, pending, backend.n_jobs)


def _dask_session(scheduler: str | None, cluster: Any, n_jobs: int | None) -> Any:
    from ._dask import connect

    return connect(scheduler, cluster, n_jobs or default_n_jobs())
