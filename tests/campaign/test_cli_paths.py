"""Command-line paths, each with what the user sees (message and exit code): ``--reuse`` from a
store with a failed record, from several stores, with ``--retry-failed``; ``--retry-failed``
with variants; ``status`` of a directory that is no store; ``--scheduler`` without
``--backend dask``; ``report --recompute``. The toy executor (tests/campaign/toy.py) stands in
for the physics."""

from __future__ import annotations

import pandas as pd
import pytest
from click.testing import CliRunner

from pantowind.campaign import expand_jobs, load_campaign, open_store
from pantowind.cli import main
from pantowind.errors import SimulationError

from . import toy

SERIAL = ("--backend", "serial", "--no-progress")


def _cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _fail_seeds(monkeypatch, seeds):
    """Jobs whose seed is in the set ``seeds`` (mutable: change it between runs) fail in the toy
    executor with a simulation error; returns the list of seeds of every simulation run."""
    ran = []
    original = toy.ToyExecutor.run

    def run(self, prepared, mean_wind_speed, turbulence_intensity, seed):
        ran.append(seed)
        if seed in seeds:
            raise SimulationError(f"toy failure of seed {seed}")
        return original(self, prepared, mean_wind_speed, turbulence_intensity, seed)

    monkeypatch.setattr(toy.ToyExecutor, "run", run)
    return ran


def test_reuse_leaves_a_failed_record_of_the_source_and_runs_that_job(write_campaign, tmp_path,
                                                                      monkeypatch):
    path = write_campaign()
    jobs = expand_jobs(load_campaign(path))
    bad = jobs[1]
    failing = {bad.seed}
    ran = _fail_seeds(monkeypatch, failing)
    res = _cli("run", path, "--out", tmp_path / "src", *SERIAL)
    assert res.exit_code == 1 and "7/8 done, 1 failed" in res.output
    ran.clear()
    failing.clear()
    res = _cli("run", path, "--out", tmp_path / "dst", *SERIAL, "--reuse", tmp_path / "src")
    assert res.exit_code == 0, res.output
    assert "8/8 done, 0 failed, 0 pending; ran 1 job(s)" in res.output
    assert "reused 7 from --reuse" in res.output
    assert ran == [bad.seed]  # the failed one ran here, the done ones were copied
    assert set(open_store(tmp_path / "dst").jobs().status) == {"done"}


def test_reuse_from_several_stores(write_campaign, tmp_path, monkeypatch):
    a = write_campaign("a.toml", speeds=(20.0,))
    b = write_campaign("b.toml", speeds=(30.0,))
    both = write_campaign("ab.toml", speeds=(20.0, 30.0), realisations=3)
    assert _cli("run", a, "--out", tmp_path / "A", *SERIAL).exit_code == 0
    assert _cli("run", b, "--out", tmp_path / "B", *SERIAL).exit_code == 0
    ran = _fail_seeds(monkeypatch, set())
    res = _cli("run", both, "--out", tmp_path / "AB", *SERIAL, "--reuse", tmp_path / "A",
               "--reuse", tmp_path / "B")
    assert res.exit_code == 0, res.output
    assert "12/12 done, 0 failed, 0 pending; ran 4 job(s)" in res.output
    assert "reused 8 from --reuse" in res.output
    third = [j.seed for j in expand_jobs(load_campaign(both)) if j.realisation == 2]
    assert sorted(ran) == sorted(third)
    for src in ("A", "B"):
        for f in (tmp_path / src / "jobs").glob("*.h5"):
            assert (tmp_path / "AB" / "jobs" / f.name).read_bytes() == f.read_bytes()


def test_reuse_with_retry_failed_copies_the_done_record_over_the_failed_one(
        write_campaign, tmp_path, monkeypatch):
    path = write_campaign()
    bad = expand_jobs(load_campaign(path))[2]
    assert _cli("run", path, "--out", tmp_path / "src", *SERIAL).exit_code == 0
    failing = {bad.seed}
    ran = _fail_seeds(monkeypatch, failing)
    res = _cli("run", path, "--out", tmp_path / "dst", *SERIAL)
    assert res.exit_code == 1
    assert f"job {bad.job_id} failed: SimulationError: toy failure of seed {bad.seed}" \
        in res.output
    failing.clear()
    ran.clear()
    # without --retry-failed the failed job stays failed, --reuse or not
    res = _cli("run", path, "--out", tmp_path / "dst", *SERIAL, "--reuse", tmp_path / "src")
    assert res.exit_code == 1 and "7/8 done, 1 failed" in res.output
    assert "`--retry-failed` reruns them" in res.output
    res = _cli("run", path, "--out", tmp_path / "dst", *SERIAL, "--reuse", tmp_path / "src",
               "--retry-failed")
    assert res.exit_code == 0, res.output
    assert "8/8 done, 0 failed, 0 pending; ran 0 job(s)" in res.output
    assert "reused 1 from --reuse" in res.output
    assert ran == []
    name = f"{bad.job_id}.h5"
    assert (tmp_path / "dst" / "jobs" / name).read_bytes() == (
        tmp_path / "src" / "jobs" / name).read_bytes()


def test_retry_failed_with_variants_reruns_only_the_failed_variant_jobs(write_campaign,
                                                                        tmp_path, monkeypatch):
    path = write_campaign()
    path.write_text(path.read_text() + "\n[variants.stiff.model]\nnatural_frequency_hz = 2.1\n")
    jobs = expand_jobs(load_campaign(path))
    stiff = [j for j in jobs if j.variant == "stiff"]
    assert len(jobs) == 16 and len(stiff) == 8
    bad = stiff[0]  # seeds do not depend on the variant: fail by (seed, variant)
    original = toy.ToyExecutor.run
    calls = []

    def run(self, prepared, mean_wind_speed, turbulence_intensity, seed):
        variant = "stiff" if prepared["config"].natural_frequency_hz == 2.1 else "default"
        calls.append((seed, variant))
        if (seed, variant) == (bad.seed, "stiff") and fail[0]:
            raise SimulationError("toy failure")
        return original(self, prepared, mean_wind_speed, turbulence_intensity, seed)

    fail = [True]
    monkeypatch.setattr(toy.ToyExecutor, "run", run)
    res = _cli("run", path, "--out", tmp_path / "s", *SERIAL)
    assert res.exit_code == 1 and "15/16 done, 1 failed" in res.output
    status = _cli("status", tmp_path / "s")
    assert status.exit_code == 0
    assert "variants: default, stiff" in status.output
    assert f"failed {bad.job_id} U=20 I=10 % variant=stiff r=0: SimulationError: toy failure" \
        in status.output
    fail[0] = False
    calls.clear()
    res = _cli("run", path, "--out", tmp_path / "s", *SERIAL, "--retry-failed")
    assert res.exit_code == 0, res.output
    assert "16/16 done, 0 failed, 0 pending; ran 1 job(s)" in res.output
    assert calls == [(bad.seed, "stiff")]


def test_status_of_a_directory_that_is_no_store_exits_2(tmp_path):
    (tmp_path / "something.txt").write_text("not a store")
    res = _cli("status", tmp_path)
    assert res.exit_code == 2
    assert res.output.strip() == f"error: {tmp_path}: not a pantowind campaign store " \
                                 "(no campaign.json)"
    assert "Traceback" not in res.output


def test_scheduler_without_dask_backend_is_a_usage_error_that_runs_nothing(write_campaign,
                                                                          tmp_path):
    path = write_campaign()
    for backend in ((), ("--backend", "local"), ("--backend", "serial")):
        res = _cli("run", path, "--out", tmp_path / "s", "--scheduler", "tcp://127.0.0.1:1",
                   *backend)
        assert res.exit_code == 2
        assert "Error: --scheduler needs --backend dask" in res.output
    assert not (tmp_path / "s").exists()


@pytest.mark.filterwarnings("ignore:the record has no contact-wire profile")
@pytest.mark.filterwarnings("ignore:no contact-wire profile")
def test_report_recompute_takes_the_statistics_from_the_histories(write_campaign, tmp_path,
                                                                  monkeypatch):
    """The stored statistics are made to differ from the assessment of the histories (std_N
    + 1 N): the report shows the stored ones, with --recompute those of the histories."""
    from pantowind.assessment import AssessmentSettings, run_statistics

    def offset(self, config, result):
        return [dict(s, std_N=s["std_N"] + 1.0)
                for s in run_statistics(result, AssessmentSettings())]

    monkeypatch.setattr(toy.ToyExecutor, "statistics", offset)
    path = write_campaign(speeds=(20.0,), intensities=(0.2,))
    assert _cli("run", path, "--out", tmp_path / "s", *SERIAL).exit_code == 0
    store = open_store(tmp_path / "s")
    stored = _cli("report", tmp_path / "s", "--csv", tmp_path / "stored.csv")
    fresh = _cli("report", tmp_path / "s", "--recompute", "--csv", tmp_path / "fresh.csv")
    for res, name in ((stored, "stored.csv"), (fresh, "fresh.csv")):
        assert res.exit_code == 0, res.output
        assert res.output.splitlines() == ["2 jobs: 2 done, 0 failed, 0 missing",
                                           f"wrote {tmp_path / name}"]
    a = pd.read_csv(tmp_path / "stored.csv").set_index("job_id")
    b = pd.read_csv(tmp_path / "fresh.csv").set_index("job_id")
    assert len(a) == len(b) == 2
    for job_id in a.index:
        real = run_statistics(store.load_result(job_id), AssessmentSettings())[0]
        assert a.loc[job_id, "std_N"] == pytest.approx(real["std_N"] + 1.0, rel=1e-9)
        assert b.loc[job_id, "std_N"] == pytest.approx(real["std_N"], rel=1e-9)
        assert b.loc[job_id, "mean_N"] == pytest.approx(real["mean_N"], rel=1e-9)
