"""The runner and the store: resume, failures, determinism across workers and backends."""

from __future__ import annotations

import subprocess
import sys

import h5py
import numpy as np
import pytest

from pantowind.campaign import expand_jobs, load_campaign, open_store, run_campaign
from pantowind.campaign._store import StoreLock
from pantowind.errors import ConfigError

from .conftest import CLI, record_files, store_contents, subprocess_env


def run(path, out, **kw):
    kw.setdefault("n_jobs", 1)
    return run_campaign(load_campaign(path), out, progress=False, **kw)


def test_run_stores_every_job_with_its_parameters(write_campaign, tmp_path):
    path = write_campaign()
    out = tmp_path / "out"
    summary = run(path, out)
    assert (summary.total, summary.done, summary.failed, summary.ran) == (8, 8, 0, 8)
    assert summary.exit_code == 0
    store = open_store(out)
    jobs = store.jobs()
    assert list(jobs.status) == ["done"] * 8
    expected = {j.job_id: j for j in expand_jobs(load_campaign(path))}
    assert set(jobs.job_id) == set(expected)
    for row in jobs.itertuples(index=False):
        j = expected[row.job_id]
        assert (row.wind_speed_mps, row.turbulence_intensity, row.realisation, row.seed) == (
            j.wind_speed_mps, j.turbulence_intensity, j.realisation, j.seed)
        result = store.load_result(row.job_id)
        assert result.attrs["seed"] == j.seed
        stats = store.load_statistics(row.job_id)
        # the stored statistics are those of the stored history (recomputed independently here)
        f = result.contact_force[0][result.window_mask(0)]
        assert stats[0]["mean_N"] == float(f.mean()) and stats[0]["std_N"] == float(f.std())
        assert stats[0]["n_samples"] == f.size and isinstance(stats[0]["exceeds_stat_max"], bool)
    # plain h5py reads a record
    with h5py.File(record_files(out)[0], "r") as fh:
        assert fh.attrs["status"] == "done"
        assert fh["run/contact_force"].shape[0] == 1
        assert fh["statistics/mean_N"].shape == (1,)
    # a second run finds everything done and runs nothing
    again = run(path, out)
    assert (again.ran, again.done, again.found_done) == (0, 8, 8)


def test_diverging_and_nan_jobs_fail_alone_and_retry_failed_reruns_them(write_campaign, tmp_path):
    path = write_campaign(speeds=(20, 30, 40, 50), simulation_extra="diverge_speeds = [30.0]\n"
                          "nan_speeds = [40.0]")
    path.write_text(path.read_text() + "fail_speeds = [50.0]\n")  # ends [assessment]
    out = tmp_path / "out"
    summary = run(path, out)
    assert (summary.done, summary.failed, summary.exit_code) == (4, 12, 1)
    store = open_store(out)
    jobs = store.jobs()
    assert set(jobs[jobs.wind_speed_mps == 20.0].status) == {"done"}
    failed = jobs[jobs.status == "failed"]
    assert set(failed.wind_speed_mps) == {30.0, 40.0, 50.0}
    # statistics that fail after a finished simulation: failed, histories kept for inspection
    stat_failed = failed[failed.wind_speed_mps == 50.0]
    assert all(e.startswith("statistics: ValueError") for e in stat_failed.error)
    with h5py.File(out / "jobs" / f"{stat_failed.job_id.iloc[0]}.h5", "r") as fh:
        assert "run" in fh and "statistics" not in fh
    assert all("diverged at U = 30.0" in e for e in failed[failed.wind_speed_mps == 30.0].error)
    assert all("non-finite" in e for e in failed[failed.wind_speed_mps == 40.0].error)
    record = store.load_record(failed.job_id.iloc[0])
    assert "Traceback" in record["traceback"] and "SimulationError" in record["traceback"]
    with pytest.raises(KeyError):
        store.load_result(failed.job_id.iloc[0])
    # without --retry-failed nothing reruns; the exit code still says some failed
    again = run(path, out)
    assert (again.ran, again.exit_code) == (0, 1)
    # fix the cause, retry: only the failed jobs run
    path.write_text(path.read_text().replace("diverge_speeds = [30.0]", "diverge_speeds = []")
                    .replace("nan_speeds = [40.0]", "nan_speeds = []"))
    with pytest.raises(ConfigError):  # the fix changed the model, so the store refuses ...
        run(path, out, retry_failed=True)
    # ... which is right: a changed model is a new campaign. Same file, retry with the cause kept:
    path.write_text(path.read_text().replace("diverge_speeds = []", "diverge_speeds = [30.0]")
                    .replace("nan_speeds = []", "nan_speeds = [40.0]"))
    retry = run(path, out, retry_failed=True)
    assert (retry.ran, retry.failed) == (12, 12)


def test_cli_exit_codes_and_status(write_campaign, tmp_path):
    path = write_campaign(speeds=(20, 30), simulation_extra="diverge_speeds = [30.0]")
    out = tmp_path / "out"
    env = subprocess_env()
    proc = subprocess.run([*CLI, "run", str(path), "--out", str(out), "-j", "1", "--no-progress"],
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 1, proc.stderr
    assert "4/8 done, 4 failed" in proc.stdout
    status = subprocess.run([*CLI, "status", str(out)], capture_output=True, text=True, env=env,
                            timeout=60)
    assert status.returncode == 0
    lines = status.stdout.splitlines()
    rows = {tuple(ln.split()[:3]): ln.split()[3:] for ln in lines[2:6]}  # U, I as "10 %"
    assert rows[("20", "10", "%")] == ["2", "0", "0", "2"]
    assert rows[("30", "20", "%")] == ["0", "2", "0", "2"]
    assert lines[6].split() == ["all", "4", "4", "0", "8"]
    dry = subprocess.run([*CLI, "run", str(path), "--out", str(out), "--dry-run"],
                         capture_output=True, text=True, env=env, timeout=60)
    assert dry.returncode == 0
    statuses = [ln.split()[-1] for ln in dry.stdout.splitlines()[2:-1]]
    assert sorted(statuses) == ["done"] * 4 + ["failed"] * 4
    assert dry.stdout.splitlines()[-1] == "4 done, 4 failed, 0 pending"
    for j in expand_jobs(load_campaign(path)):
        assert f"{j.job_id}" in dry.stdout and str(j.seed) in dry.stdout


def test_additive_change_runs_only_new_jobs(write_campaign, tmp_path):
    out = tmp_path / "out"
    path = write_campaign(speeds=(20,), intensities=(0.1, 0.2), realisations=2)
    run(path, out)
    before = {p.name: p.stat().st_mtime_ns for p in record_files(out)}
    path = write_campaign(speeds=(20, 25), intensities=(0.1, 0.2), realisations=3)
    summary = run(path, out)
    assert (summary.total, summary.ran, summary.found_done) == (12, 8, 4)
    after = {p.name: p.stat().st_mtime_ns for p in record_files(out)}
    assert all(after[name] == t for name, t in before.items())  # untouched
    assert len(after) == 12
    assert open_store(out).axes.realisations == 3


def test_changed_or_shrunk_campaign_is_refused_with_explanation(write_campaign, tmp_path):
    out = tmp_path / "out"
    path = write_campaign(speeds=(20, 30))
    run(path, out)
    manifest = (out / "campaign.json").read_text()
    changed = tmp_path / "changed.toml"
    changed.write_text(path.read_text().replace("natural_frequency_hz = 1.3",
                                                "natural_frequency_hz = 1.4"))
    with pytest.raises(ConfigError) as info:
        run(changed, out)
    msg = str(info.value)
    assert "refusing to resume" in msg and "natural_frequency_hz" in msg and "1.3" in msg
    shrunk = write_campaign("shrunk.toml", speeds=(20,), realisations=1)
    with pytest.raises(ConfigError) as info:
        run(shrunk, out)
    msg = str(info.value)
    assert "mean_speeds: [30.0] removed" in msg and "realisations: 2 -> 1" in msg
    assert (out / "campaign.json").read_text() == manifest
    proc = subprocess.run([*CLI, "run", str(changed), "--out", str(out)], capture_output=True,
                          text=True, env=subprocess_env(), timeout=60)
    assert proc.returncode == 2 and "refusing to resume" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_second_concurrent_run_is_refused(write_campaign, tmp_path):
    out = tmp_path / "out"
    path = write_campaign()
    run(path, out, n_jobs=1)
    holder = StoreLock(out)
    holder.acquire()  # stands for a running `pantowind run`
    try:
        proc = subprocess.run([*CLI, "run", str(path), "--out", str(out)], capture_output=True,
                              text=True, env=subprocess_env(), timeout=60)
        assert proc.returncode == 2
        assert "another `pantowind run` is writing this store" in proc.stderr
    finally:
        holder.release()
    assert run(path, out).exit_code == 0


def test_truncated_and_corrupted_records_are_detected_and_rerun(write_campaign, tmp_path):
    path = write_campaign()
    ref, out = tmp_path / "ref", tmp_path / "out"
    run(path, ref)
    run(path, out)
    files = record_files(out)
    truncated, stat_flip, chunk_flip, emptied = files[0], files[3], files[4], files[6]
    data = truncated.read_bytes()
    truncated.write_bytes(data[: len(data) // 2])
    with h5py.File(stat_flip, "r") as fh:  # a contiguous dataset: the stored statistic itself
        stat_offset = fh["statistics/mean_N"].id.get_offset()
    with h5py.File(chunk_flip, "r") as fh:  # inside the gzip chunk of the contact force
        chunk = fh["run/contact_force"].id.get_chunk_info(0)
        chunk_offset = chunk.byte_offset + chunk.size // 2
    for target, offset in ((stat_flip, stat_offset + 3), (chunk_flip, chunk_offset)):
        raw = bytearray(target.read_bytes())
        raw[offset] ^= 0x10
        target.write_bytes(bytes(raw))
    emptied.write_bytes(b"")
    damaged = (truncated, stat_flip, chunk_flip, emptied)
    summary = run(path, out)
    assert sorted(j for j, _ in summary.rerun_damaged) == sorted(
        p.stem for p in damaged)
    assert summary.ran == 4 and summary.done == 8
    assert len(list((out / "jobs" / "corrupt").glob("*.h5"))) == 4
    assert store_contents(out) == store_contents(ref)


def test_index_is_a_cache_rebuilt_from_the_records(write_campaign, tmp_path):
    path = write_campaign()
    out = tmp_path / "out"
    run(path, out)
    full = open_store(out).jobs()
    (out / "index.csv").unlink()
    assert open_store(out).jobs().equals(full)
    (out / "index.csv").write_text("garbage\n1,2\n")
    assert open_store(out).jobs().equals(full)
    run(path, out)
    assert (out / "index.csv").read_text().count("\n") == 9


def test_j1_j2_and_dask_give_bitwise_identical_stores(write_campaign, tmp_path):
    from dask.distributed import LocalCluster

    # the toy also mutates the shared prepared state in run(): every job must still see a fresh
    # copy, whatever the backend does with the object
    path = write_campaign(speeds=(20, 30), intensities=(0.1, 0.2), realisations=2,
                          simulation_extra="mutate_prepared = true")
    run(path, tmp_path / "j1", n_jobs=1)
    run(path, tmp_path / "j2", n_jobs=2)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=None) as cluster:
        summary = run(path, tmp_path / "dask", n_jobs=None, backend="dask", cluster=cluster)
    assert summary.done == 8
    a = store_contents(tmp_path / "j1")
    assert len(a) == 8 and all(v[0] == "done" for v in a.values())
    assert store_contents(tmp_path / "j2") == a
    assert store_contents(tmp_path / "dask") == a
    # and the histories really differ between jobs (the comparison is not vacuous)
    forces = {k: v[2] for k, v in a.items()}
    assert len({f for f in forces.values()}) == 8
    assert np.isfinite([v[1][0]["std_N"] for v in a.values()]).all()


def test_problem_found_by_prepare_writes_nothing(write_campaign, tmp_path):
    path = write_campaign(simulation_extra="prepare_fails = true")
    out = tmp_path / "out"
    with pytest.raises(ConfigError, match="cannot be built"):
        run(path, out)
    assert not out.exists()


def test_a_dying_worker_fails_only_its_job_and_retry_failed_reruns_it(write_campaign, tmp_path):
    from pantowind.campaign._store import verify_job_record

    path = write_campaign(speeds=(20, 30), realisations=1,
                          simulation_extra="crash_speeds = [30.0]\nsleep_s = 0.05")
    out = tmp_path / "out"
    campaign = load_campaign(path)
    summary = run_campaign(campaign, out, n_jobs=2, progress=False)
    assert (summary.done, summary.failed, summary.exit_code) == (2, 2, 1)
    jobs = open_store(out).jobs()
    assert set(jobs.query("status == 'done'").wind_speed_mps) == {20.0}
    failed = jobs.query("status == 'failed'")
    assert set(failed.wind_speed_mps) == {30.0}
    assert all("segmentation fault (SIGSEGV)" in e for e in failed.error), failed.error
    # every job, including one whose worker was ended because another one died, stored once
    assert sorted(p.stem for p in record_files(out)) == sorted(jobs.job_id)
    assert jobs.job_id.is_unique and len(jobs) == 4
    for p in record_files(out):
        assert verify_job_record(p, campaign.fingerprint) == (True, "")
    # the lock was released; --retry-failed runs exactly the failed jobs again
    lock = StoreLock(out)
    lock.acquire()
    lock.release()
    again = run_campaign(campaign, out, n_jobs=2, retry_failed=True, progress=False)
    assert (again.ran, again.done, again.failed) == (2, 2, 2)


def test_a_script_without_main_guard_runs_its_campaign_once(write_campaign, tmp_path):
    """Worker processes do not run the parent's __main__ again (spawn would, by default)."""
    path = write_campaign(speeds=(20,), intensities=(0.1,), realisations=2)
    script = tmp_path / "script.py"
    script.write_text(
        "from pantowind.campaign import load_campaign, run_campaign\n"
        f"s = run_campaign(load_campaign({str(path)!r}), {str(tmp_path / 'out')!r}, n_jobs=2,\n"
        "                 progress=False)\n"
        "print('ran', s.ran)\n")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          env=subprocess_env(), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["ran", "2"]
