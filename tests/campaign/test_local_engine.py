"""The local engine (joblib's loky workers): the context loaded once per worker, jobs taken one at
a time from an iterator, the innocent job in flight when a worker dies, a worker stopped by
SIGTERM."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from pantowind.campaign import expand_jobs, load_campaign, open_store, run_campaign
from pantowind.campaign._local import LocalEngine
from pantowind.campaign._runner import prepare_all
from pantowind.campaign._work import WorkerContext
from pantowind.errors import Interrupted

from .conftest import record_files, store_contents
from .toy import TRACE_ENV


def engine_inputs(path):
    campaign = load_campaign(path)
    jobs = expand_jobs(campaign)
    prepared = prepare_all(campaign, jobs, sorted({j.wind_speed_mps for j in jobs}))
    return campaign, jobs, WorkerContext(campaign.executor, prepared)


def starts(trace):
    """{seed: [pid, ...]} of every job start the toy traced, oldest first."""
    out: dict[int, list[int]] = {}
    for p in sorted(trace.iterdir(), key=lambda p: p.stat().st_mtime_ns):
        seed, pid = (int(v) for v in p.name.split("."))
        out.setdefault(seed, []).append(pid)
    return out


def test_context_is_loaded_once_per_worker_and_jobs_are_taken_when_a_worker_is_free(
        write_campaign):
    path = write_campaign(speeds=(20, 30), intensities=(0.1, 0.2), realisations=2,
                          simulation_extra="sleep_s = 0.05")
    campaign, jobs, context = engine_inputs(path)
    assert len(jobs) == 8
    taken = []

    def pending():
        for job in jobs:
            taken.append(job.job_id)
            yield job

    engine = LocalEngine(2, campaign.executor_spec)
    try:
        outcomes = []
        for outcome in engine.run(context, pending()):
            # never more than two jobs taken and not yet returned (one per worker)
            assert len(taken) - len(outcomes) <= 2
            outcomes.append(outcome)
        loads = engine.context_loads()
    finally:
        engine.terminate()
    assert sorted(o.job.job_id for o in outcomes) == sorted(j.job_id for j in jobs)
    assert all(o.status == "done" for o in outcomes)
    workers = {o.worker for o in outcomes}
    assert 1 <= len(workers) <= 2
    assert loads == len(workers)  # once per worker process, not once per job (8)


def test_innocent_job_in_flight_when_a_worker_segfaults_runs_again_and_is_stored_once(
        write_campaign, tmp_path, monkeypatch):
    # the 30 m/s job segfaults after 0.2 s while the 20 m/s job (3 s) is still running: loky ends
    # the innocent job's worker too; the engine runs that job again, alone
    path = write_campaign(speeds=(20, 30), intensities=(0.1,), realisations=1,
                          simulation_extra="sleep_s = 3.0\ncrash_speeds = [30.0]\n"
                                           "crash_after_s = 0.2")
    trace = tmp_path / "trace"
    trace.mkdir()
    monkeypatch.setenv(TRACE_ENV, str(trace))
    campaign = load_campaign(path)
    out = tmp_path / "out"
    summary = run_campaign(campaign, out, n_jobs=2, progress=False)
    assert (summary.done, summary.failed, summary.ran, summary.exit_code) == (1, 1, 2, 1)
    jobs = open_store(out).jobs()
    failed = jobs.query("status == 'failed'")
    assert list(failed.wind_speed_mps) == [30.0]
    assert "WorkerDied" in failed.error.iloc[0]
    assert "segmentation fault (SIGSEGV)" in failed.error.iloc[0]
    innocent = jobs.query("status == 'done'")
    assert list(innocent.wind_speed_mps) == [20.0]
    seed = int(innocent.seed.iloc[0])
    pids = starts(trace)[seed]
    assert len(pids) == 2 and len(set(pids)) == 2  # it ran again, in another process
    assert open_store(out).load_record(innocent.job_id.iloc[0])["worker"].endswith(f":{pids[1]}")
    assert [p.stem for p in record_files(out)].count(innocent.job_id.iloc[0]) == 1
    # and its record is that of the same job run serially, without the crashing job
    ref = tmp_path / "ref"
    run_campaign(load_campaign(write_campaign(name="ref.toml", speeds=(20,), intensities=(0.1,),
                                              realisations=1)), ref, backend="serial",
                 progress=False)
    (ref_row,) = open_store(ref).jobs().itertuples(index=False)
    assert ref_row.seed == seed
    stored = store_contents(out)[innocent.job_id.iloc[0]]
    assert stored[0] == "done" and stored[1:] == store_contents(ref)[ref_row.job_id][1:]


def test_a_worker_stopped_by_sigterm_interrupts_the_run(write_campaign, tmp_path, monkeypatch):
    path = write_campaign(speeds=(20,), intensities=(0.1,), realisations=4,
                          simulation_extra="sleep_s = 2.0")
    trace = tmp_path / "trace"
    trace.mkdir()
    monkeypatch.setenv(TRACE_ENV, str(trace))

    def scancel_one_worker():
        deadline = time.monotonic() + 60
        while not list(trace.iterdir()) and time.monotonic() < deadline:
            time.sleep(0.02)
        pid = int(next(trace.iterdir()).name.split(".")[1])
        os.kill(pid, signal.SIGTERM)

    killer = threading.Thread(target=scancel_one_worker)
    killer.start()
    out = tmp_path / "out"
    with pytest.raises(Interrupted) as info:
        run_campaign(load_campaign(path), out, n_jobs=2, progress=False)
    killer.join()
    assert info.value.exit_code == 143
    assert "stopped by SIGTERM" in str(info.value)
    assert record_files(out) == []  # the stopped jobs are not recorded (neither failed nor done)
