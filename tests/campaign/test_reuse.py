"""``run --reuse STORE``: done records of the same jobs are copied in from another store instead of
being run, verified first; the copies are bitwise the records the other store holds."""

from __future__ import annotations

import subprocess

import pytest

from pantowind.campaign import expand_jobs, load_campaign, plan, run_campaign
from pantowind.errors import ConfigError

from . import toy
from .conftest import CLI, record_files, store_contents, subprocess_env


def _run_counting(monkeypatch, campaign, out, **kw):
    """Run serially, recording (U, I, seed) of each simulation the toy executor performs."""
    calls = []
    original = toy.ToyExecutor.run

    def counted(self, prepared, mean_wind_speed, turbulence_intensity, seed):
        calls.append((mean_wind_speed, turbulence_intensity, seed))
        return original(self, prepared, mean_wind_speed, turbulence_intensity, seed)

    monkeypatch.setattr(toy.ToyExecutor, "run", counted)
    summary = run_campaign(campaign, out, backend="serial", progress=False, **kw)
    return summary, calls


def test_reuse_copies_shared_jobs_and_runs_only_the_rest(write_campaign, tmp_path, monkeypatch):
    """A campaign on fewer axes (one U, one I) reuses the other store's jobs at that point: the
    same ids, bitwise the same records, none of them simulated again."""
    big = load_campaign(write_campaign("big.toml", speeds=(20.0, 30.0), intensities=(0.1, 0.2)))
    run_campaign(big, tmp_path / "big", backend="serial", progress=False)
    small = load_campaign(write_campaign("small.toml", speeds=(30.0,), intensities=(0.2,),
                                         realisations=3))
    shared = {j.job_id for j in expand_jobs(small)} & {j.job_id for j in expand_jobs(big)}
    assert len(shared) == 2  # realisations 0 and 1 of (30, 0.2); realisation 2 is new

    planned = plan(small, tmp_path / "small", reuse=[tmp_path / "big"])
    assert {p.job.job_id for p in planned if p.status == "reuse"} == shared

    summary, ran = _run_counting(monkeypatch, small, tmp_path / "small",
                                 reuse=[tmp_path / "big"])
    assert summary.reused == 2 and summary.ran == 1 and summary.done == 3
    new = [j for j in expand_jobs(small) if j.job_id not in shared]
    assert ran == [(j.wind_speed_mps, j.turbulence_intensity, j.seed) for j in new]
    mine, theirs = store_contents(tmp_path / "small"), store_contents(tmp_path / "big")
    for job_id in shared:
        assert mine[job_id] == theirs[job_id]
        assert (tmp_path / "small" / "jobs" / f"{job_id}.h5").read_bytes() == (
            tmp_path / "big" / "jobs" / f"{job_id}.h5").read_bytes()


def test_reuse_skips_damaged_records(write_campaign, tmp_path, monkeypatch):
    """A damaged record in the other store is not copied: its job runs here."""
    path = write_campaign()
    campaign = load_campaign(path)
    run_campaign(campaign, tmp_path / "a", backend="serial", progress=False)
    records = record_files(tmp_path / "a")
    damaged = records[0]
    data = damaged.read_bytes()
    damaged.write_bytes(data[: len(data) // 2])  # truncated: unreadable
    summary, ran = _run_counting(monkeypatch, campaign, tmp_path / "b", reuse=[tmp_path / "a"])
    job = next(j for j in expand_jobs(campaign) if j.job_id == damaged.stem)
    assert ran == [(job.wind_speed_mps, job.turbulence_intensity, job.seed)]
    assert summary.reused == len(records) - 1 and summary.done == summary.total


def test_reuse_of_a_different_campaign_copies_nothing(write_campaign, tmp_path, monkeypatch):
    """Another physics has other job ids: nothing matches, everything runs."""
    run_campaign(load_campaign(write_campaign("a.toml", base_seed=1)), tmp_path / "a",
                 backend="serial", progress=False)
    other = load_campaign(write_campaign("b.toml", base_seed=2))
    summary, ran = _run_counting(monkeypatch, other, tmp_path / "b", reuse=[tmp_path / "a"])
    assert summary.reused == 0 and len(ran) == summary.total


def test_reuse_of_a_directory_that_is_no_store_exits_2_writing_nothing(write_campaign,
                                                                       tmp_path):
    path = write_campaign()
    (tmp_path / "not-a-store").mkdir()
    proc = subprocess.run(
        [*CLI, "run", str(path), "--out", str(tmp_path / "out"), "--backend", "serial",
         "--reuse", str(tmp_path / "not-a-store"), "--no-progress"],
        capture_output=True, text=True, env=subprocess_env(),
    )
    assert proc.returncode == 2, proc.stderr
    assert "--reuse" in proc.stderr and "not-a-store" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()


def test_reuse_of_the_store_itself_is_refused(write_campaign, tmp_path):
    campaign = load_campaign(write_campaign())
    run_campaign(campaign, tmp_path / "a", backend="serial", progress=False)
    with pytest.raises(ConfigError, match="being run"):
        run_campaign(campaign, tmp_path / "a", backend="serial", progress=False,
                     reuse=[tmp_path / "a"])
