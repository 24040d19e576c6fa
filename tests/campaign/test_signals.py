"""SIGINT and SIGTERM to the parent of `pantowind run` at random moments, a second Ctrl-C, and
kill -9 of one worker process: real subprocesses, then a resume compared bit for bit."""

from __future__ import annotations

import random
import signal
import subprocess
import time

import psutil

from pantowind.campaign import load_campaign, open_store, run_campaign
from pantowind.campaign._store import verify_job_record

from .conftest import CLI, record_files, store_contents, subprocess_env


def start(path, out, *args, **env):
    return subprocess.Popen(
        [*CLI, "run", str(path), "--out", str(out), "--no-progress", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=subprocess_env(**env),
    )


def wait_for_records(out, n, proc, timeout=60.0):
    """Until ``out`` holds ``n`` job records (the run is under way: handlers installed)."""
    deadline = time.monotonic() + timeout
    while len(record_files(out)) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the run did not get going"
        time.sleep(0.02)


def workers_of(proc):
    return [c for c in psutil.Process(proc.pid).children(recursive=True)
            if "resource_tracker" not in " ".join(c.cmdline())]


def assert_consistent(out, fingerprint):
    for p in record_files(out):
        assert verify_job_record(p, fingerprint) == (True, "")
    assert not list((out / "jobs").glob(".*")) and not list(out.glob(".*.tmp"))


def test_sigint_and_sigterm_at_random_moments_then_resume_is_bitwise_equal(write_campaign,
                                                                          tmp_path):
    path = write_campaign(speeds=(20, 30), intensities=(0.1, 0.2), realisations=3,
                          simulation_extra="sleep_s = 0.1")
    campaign = load_campaign(path)
    ref = tmp_path / "ref"
    run_campaign(campaign, ref, backend="serial", progress=False)
    reference = store_contents(ref)
    assert len(reference) == 12

    out = tmp_path / "out"
    rng = random.Random(20261217)  # seeded: a failure can be replayed
    stored = 0
    # (the dask backend's SIGTERM is in test_dask_cluster.py)
    for sig, backend, n_jobs in ((signal.SIGINT, "local", 2), (signal.SIGTERM, "local", 2),
                                 (signal.SIGINT, "serial", 1)):
        proc = start(path, out, "--backend", backend, "-j", str(n_jobs))
        wait_for_records(out, stored + 1, proc)
        time.sleep(rng.uniform(0.0, 0.3))
        workers = workers_of(proc)
        assert len(workers) == (n_jobs if backend == "local" else 0)
        t0 = time.monotonic()
        proc.send_signal(sig)
        _, stderr = proc.communicate(timeout=10)
        assert time.monotonic() - t0 < 10
        assert proc.returncode == 128 + sig, (sig, backend, stderr)
        assert f"interrupted by {signal.Signals(sig).name}" in stderr
        assert "run the same command again to resume" in stderr
        assert "Traceback" not in stderr
        assert not [w for w in workers if w.is_running() and w.status() != "zombie"]
        assert_consistent(out, campaign.fingerprint)
        now = len(record_files(out))
        assert stored < now < 12
        stored = now

    final = start(path, out)
    stdout, stderr = final.communicate(timeout=120)
    assert final.returncode == 0, stderr
    assert f"ran {12 - stored} job(s)" in stdout
    assert_consistent(out, campaign.fingerprint)
    assert store_contents(out) == reference


def started_jobs(trace, n, proc, timeout=60.0):
    """(seed, pid) of the jobs started so far, once there are ``n`` (the toy's trace files)."""
    deadline = time.monotonic() + timeout
    while len(list(trace.iterdir())) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no job started"
        time.sleep(0.02)
    files = sorted(trace.iterdir(), key=lambda p: p.stat().st_mtime_ns)
    return [tuple(int(v) for v in p.name.split(".")) for p in files]  # oldest first


def test_second_ctrl_c_ends_everything_at_once(write_campaign, tmp_path):
    # workers that ignore SIGTERM: the first Ctrl-C waits for them (up to the grace time), the
    # second one does not
    path = write_campaign(speeds=(20,), intensities=(0.1,), realisations=4,
                          simulation_extra="sleep_s = 30.0\nignore_sigterm = true")
    out = tmp_path / "out"
    trace = tmp_path / "trace"
    trace.mkdir()
    proc = start(path, out, "-j", "2", PANTOWIND_TOY_TRACE_DIR=str(trace))
    started_jobs(trace, 2, proc)
    time.sleep(0.2)  # both jobs are running, SIGTERM ignored
    workers = workers_of(proc)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.3)
    assert proc.poll() is None  # still waiting for the stubborn workers
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=10)
    assert time.monotonic() - t0 < 1.0
    assert proc.returncode == 130
    time.sleep(0.2)
    assert not [w for w in workers if w.is_running() and w.status() != "zombie"]
    assert record_files(out) == []  # nothing finished, nothing stored
    assert not list((out / "jobs").glob(".*"))


def test_kill_minus_9_of_one_worker_fails_its_job_only(write_campaign, tmp_path):
    path = write_campaign(speeds=(20, 30), intensities=(0.1,), realisations=2,
                          simulation_extra="sleep_s = 0.2")
    campaign = load_campaign(path)
    out = tmp_path / "out"
    trace = tmp_path / "trace"
    trace.mkdir()
    proc = start(path, out, "-j", "2", PANTOWIND_TOY_TRACE_DIR=str(trace))
    wait_for_records(out, 1, proc)
    n = len(list(trace.iterdir()))
    seed, pid = started_jobs(trace, n + 1, proc)[-1]  # a job that has just started
    victim = psutil.Process(pid)
    victim.kill()
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 1, (stdout, stderr)
    assert "3/4 done, 1 failed" in stdout, stdout
    jobs = open_store(out).jobs()
    failed = jobs.query("status == 'failed'")
    assert len(failed) == 1 and (jobs.status != "missing").all()
    assert "killed by SIGKILL" in failed.error.iloc[0]
    record = open_store(out).load_record(failed.job_id.iloc[0])
    assert record["worker"].endswith(f":{pid}") and record["seed"] == seed
    assert_consistent(out, campaign.fingerprint)
    # a job whose worker was ended with the broken executor ran again (in another process), is
    # done, and is stored once
    starts = [s for s, _ in started_jobs(trace, 0, proc)]
    ran_again = {s for s in starts if starts.count(s) > 1}
    done_seeds = set(jobs.query("status == 'done'").seed)
    assert ran_again <= done_seeds and seed not in ran_again
    assert sorted(p.stem for p in record_files(out)) == sorted(jobs.job_id)
    assert jobs.job_id.is_unique and len(jobs) == 4

    again = start(path, out, "--retry-failed")
    stdout, stderr = again.communicate(timeout=60)
    assert again.returncode == 0, stderr
    assert "ran 1 job(s)" in stdout
    ref = tmp_path / "ref"
    run_campaign(campaign, ref, backend="serial", progress=False)
    assert store_contents(out) == store_contents(ref)
