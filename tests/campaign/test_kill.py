"""kill -9 the runner at random moments (and inside store writes), resume, compare bit for bit."""

from __future__ import annotations

import csv
import random
import signal

from pantowind.campaign import expand_jobs, load_campaign, run_campaign
from pantowind.campaign._store import verify_job_record

from .conftest import kill_after, record_files, start, store_contents


def test_kill_minus_9_anywhere_then_resume_equals_uninterrupted_run(write_campaign, tmp_path):
    path = write_campaign(speeds=(20, 30, 40), intensities=(0.1, 0.2), realisations=6,
                          simulation_extra="sleep_s = 0.15")
    campaign = load_campaign(path)
    expected = {j.job_id for j in expand_jobs(campaign)}
    assert len(expected) == 36

    ref = tmp_path / "ref"
    run_campaign(campaign, ref, n_jobs=1, progress=False)
    reference = store_contents(ref)

    out = tmp_path / "out"
    codes = []
    # deterministic kills inside the store's writes: the temporary index, an open temporary
    # record, a complete record not yet renamed (a kill also proves the lock dies with the process)
    for crash in ("index-write:1", "job-write:3", "job-rename:2"):
        proc = start(path, out, PANTOWIND_TEST_CRASH=crash)
        codes.append(kill_after(proc, 60))
    # random moments (seeded so that a failure can be replayed), one with two worker processes.
    # Each job sleeps 0.15 s, so these runs cannot finish the 36 jobs even on a fast machine:
    # at most 3 (crash runs) + 8 + 8 + 2 x 8 (two workers) = 35 in 1.2 s each.
    rng = random.Random(20261212)
    for n_jobs in (1, 1, 2):
        proc = start(path, out, n_jobs=n_jobs)
        codes.append(kill_after(proc, rng.uniform(0.6, 1.2)))
    assert codes.count(-signal.SIGKILL) == len(codes)
    partial = {p.stem for p in record_files(out)}
    assert partial < expected

    final = start(path, out)
    stdout, stderr = final.communicate(timeout=120)
    assert final.returncode == 0, stderr
    assert f"ran {len(expected - partial)} job(s)" in stdout  # only the jobs not yet stored

    files = record_files(out)
    assert sorted(p.stem for p in files) == sorted(expected)  # every job exactly once
    assert not list((out / "jobs").glob(".*")) and not list(out.glob(".*.tmp"))
    for p in files:
        assert verify_job_record(p, campaign.fingerprint) == (True, "")
    with (out / "index.csv").open() as fh:
        ids = [row["job_id"] for row in csv.DictReader(fh)]
    assert sorted(ids) == sorted(expected)
    assert store_contents(out) == reference
