"""The campaign files shipped in campaigns/ validate with the real (dynamics) executor."""

from __future__ import annotations

import pytest

from pantowind.campaign import expand_jobs, load_campaign

from .conftest import REPO

FILES = sorted((REPO / "campaigns").glob("*.toml"))


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_shipped_campaign_validates(path, monkeypatch):
    monkeypatch.delenv("PANTOWIND_CAMPAIGN_EXECUTOR")
    campaign = load_campaign(path)
    jobs = expand_jobs(campaign)
    axes = campaign.axes
    assert len(jobs) == (len(axes.mean_speeds) * len(axes.turbulence_intensities)
                         * axes.realisations * len(campaign.variant_names))
    assert campaign.executor_spec.endswith("DynamicsExecutor")


def test_smoke_campaign_is_the_ci_size():
    import tomllib

    data = tomllib.loads((REPO / "campaigns" / "smoke.toml").read_text())
    wind = data["wind"]
    assert (len(wind["mean_speeds"]), len(wind["turbulence_intensities"]),
            wind["realisations"]) == (2, 2, 2)


def _shipped(monkeypatch, *names: str) -> list:
    """The shipped campaigns ``campaigns/chengdu-chongqing-crosswind<name>.toml``, loaded with
    the real executor."""
    monkeypatch.delenv("PANTOWIND_CAMPAIGN_EXECUTOR")
    return [load_campaign(REPO / "campaigns" / f"chengdu-chongqing-crosswind{n}.toml")
            for n in names]


def test_readings_campaign_default_reading_is_the_quick_campaign(monkeypatch):
    """The readings campaign's default variant is the quick campaign: the same jobs and ids."""
    q, r = _shipped(monkeypatch, "-quick", "-readings")
    assert len(r.variant_names) >= 2
    assert r.fingerprint == q.fingerprint
    default = [j for j in expand_jobs(r) if j.variant == "default"]
    assert default == expand_jobs(q)


def test_quick_crosswind_campaign_is_the_start_of_the_full_one(monkeypatch):
    q, f = _shipped(monkeypatch, "-quick", "")
    assert q.fingerprint == f.fingerprint
    full_jobs = {j.job_id: j for j in expand_jobs(f)}
    assert all(full_jobs[j.job_id] == j for j in expand_jobs(q))


def test_attribution_campaign_shares_the_readings_jobs(monkeypatch):
    """The attribution campaign's default, paper-reading and sigma-isotropic jobs are the readings
    campaign's jobs at its one point (30 m/s, 25 %): same ids and seeds, so ``--reuse`` of a
    readings store copies them; its other variants are new jobs under the same seeds."""
    r, a = _shipped(monkeypatch, "-readings", "-attribution")
    assert a.fingerprint == r.fingerprint
    readings_jobs = {j.job_id: j for j in expand_jobs(r)}
    mine = expand_jobs(a)
    readings = ("default", "paper-reading", "sigma-isotropic")
    assert r.variant_names == readings
    shared = [j for j in mine if j.variant in readings]
    assert len(shared) == 30 and all(readings_jobs[j.job_id] == j for j in shared)
    others = [j for j in mine if j.variant not in readings]
    assert len(others) == 20 and not any(j.job_id in readings_jobs for j in others)
    seeds = {(j.realisation, j.seed) for j in mine}
    assert len(seeds) == a.axes.realisations  # one seed per realisation under every variant


def test_sequential_paper_campaign_has_the_paper_axes_and_the_jobs_of_its_fixed_form(
        monkeypatch, tmp_path):
    """The sequential study: the full campaign's axes (maximum 200), the parametric rule, and
    the job ids, seeds and fingerprint of the same file without its [stopping] table, which are
    those of the fixed full campaign."""
    s, f = _shipped(monkeypatch, "-sequential", "")
    assert (s.axes.mean_speeds, s.axes.turbulence_intensities, s.axes.realisations,
            s.axes.base_seed) == (f.axes.mean_speeds, f.axes.turbulence_intensities, 200,
                                  f.axes.base_seed)
    assert (s.stopping.rule, s.stopping.min_realisations) == ("verdict", 10)
    assert s.assessment.verdict_method == "parametric"
    text = s.text[:s.text.index("\n[stopping]\n")]
    fixed = tmp_path / "fixed.toml"
    fixed.write_text(text)
    plain = load_campaign(fixed)
    assert plain.stopping.rule == "none"
    assert plain.fingerprint == s.fingerprint
    assert [(j.job_id, j.seed) for j in expand_jobs(plain)] == [
        (j.job_id, j.seed) for j in expand_jobs(s)]
    # the verdict rule is no part of a job: the fixed campaign (binomial) has the same jobs, so
    # its store, the quick campaign's and the readings campaign's default reading serve the study
    assert f.assessment.verdict_method == "binomial" and f.fingerprint == s.fingerprint
    assert {j.job_id: j.seed for j in expand_jobs(f)} == {
        j.job_id: j.seed for j in expand_jobs(s)}


def test_smoke_sequential_campaign_is_sequential_and_small(monkeypatch):
    """CI size: 2 cells of at most 10 realisations, looks from 5 on."""
    monkeypatch.delenv("PANTOWIND_CAMPAIGN_EXECUTOR")
    c = load_campaign(REPO / "campaigns" / "smoke-sequential.toml")
    assert (c.stopping.rule, c.stopping.min_realisations, c.axes.realisations) == (
        "verdict", 5, 10)
    assert len(c.axes.mean_speeds) * len(c.axes.turbulence_intensities) == 2
