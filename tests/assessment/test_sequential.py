"""Sequential and parametric verdicts: the confidence sequence, the tolerance bounds, the
distribution check, the look schedule, cell_decision, the error rates on synthetic streams, the
settings, and the report of a sequential campaign."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate
from scipy import stats as sps

from pantowind.assessment import (
    AssessmentSettings,
    cell_decision,
    collect,
    distribution_check,
    exceedance_bounds,
    look_alphas,
    look_schedule,
    parametric_assessment,
    read_assessment_settings,
    sequence_bounds,
    sequential_binomial_verdict,
    tolerance_factor,
    write_report,
)
from pantowind.assessment._parametric import ppcc
from pantowind.assessment._report import verdict_rule_text
from pantowind.assessment._sequential import log_mixture_above, log_mixture_below
from pantowind.assessment._validity import bernoulli_study, parametric_study
from pantowind.config import TableReader
from pantowind.errors import ConfigError

from .synthetic import FakeAxes, FakeCampaign, FakeStopping, statistics_store

ALPHA = 0.05


def _upper(reps: int, alpha: float = ALPHA) -> float:
    """alpha plus three binomial standard errors of a share measured on ``reps`` replications."""
    return alpha + 3.0 * math.sqrt(alpha * (1 - alpha) / reps)


# ---------------------------------------------------------------- the confidence sequence
@pytest.mark.parametrize("k,n,share", [(0, 10, 0.05), (3, 40, 0.05), (12, 50, 0.1), (0, 90, 0.05)])
def test_robbins_mixture_is_the_integral_of_the_likelihood_ratio(k, n, share):
    # "below": half the mass at q = 0 (a ratio of (1 - a)^-n without a violation, 0 with one),
    # half uniform on [0, a]; "above": uniform on [a, 1]
    def ratio(q):
        return (q / share) ** k * ((1 - q) / (1 - share)) ** (n - k)

    uniform = integrate.quad(ratio, 0, share, epsabs=0, epsrel=1e-10)[0] / share
    below = 0.5 * ratio(0.0) + 0.5 * uniform
    above = integrate.quad(ratio, share, 1, epsabs=0, epsrel=1e-10)[0] / (1 - share)
    assert math.exp(log_mixture_below(k, n, share)) == pytest.approx(below, rel=1e-7)
    assert math.exp(log_mixture_above(k, n, share)) == pytest.approx(above, rel=1e-7)


def test_below_mixture_is_a_martingale_at_the_allowed_share():
    # its mean over every path of n Bernoulli(a) outcomes is exactly 1 (Ville's inequality then
    # bounds the chance it ever reaches 1/alpha by alpha)
    a, n = 0.05, 30
    k = np.arange(n + 1)
    paths = sps.binom.pmf(k, n, a)
    mean = float(np.sum(paths * np.exp(log_mixture_below(k, n, a))))
    assert mean == pytest.approx(1.0, rel=1e-9)


def test_zero_violations_accept_at_the_closed_form_count():
    # k = 0: the "below" mixture is (1-a)^-n / 2 + (1 - (1-a)^(n+1)) / (2 (n+1) a (1-a)^n);
    # acceptable from the first n where it reaches 1/alpha
    a = 0.05
    closed = next(n for n in range(1, 500)
                  if 0.5 * (1 - a) ** -n
                  + 0.5 * (1 - (1 - a) ** (n + 1)) / ((n + 1) * a * (1 - a) ** n) >= 1 / ALPHA)
    verdicts = [sequential_binomial_verdict(0, n, a, ALPHA) for n in range(1, closed + 1)]
    assert verdicts[-1] == "acceptable" and set(verdicts[:-1]) == {"undecided"}
    assert closed == 68


@pytest.mark.parametrize("k,n", [(0, 30), (0, 120), (2, 60), (10, 40), (30, 60)])
def test_sequence_bounds_agree_with_the_verdict(k, n):
    low, high = sequence_bounds(k, n, ALPHA)
    assert 0 <= low < k / n + 1e-12 <= high + 1e-12 <= 1 + 1e-12
    for a in np.linspace(0.02, 0.9, 45):
        v = sequential_binomial_verdict(k, n, a, ALPHA)
        assert (v == "acceptable") == (a >= high - 1e-9) or abs(a - high) < 1e-6
        assert (v == "not acceptable") == (a <= low + 1e-9) or abs(a - low) < 1e-6


# ---------------------------------------------------------------- the parametric pieces
@pytest.mark.parametrize("n,k", [(10, 2.911), (20, 2.396), (30, 2.220)])
def test_normal_tolerance_factor_is_iso_16269_6(n, k):
    # ISO 16269-6 table (one-sided, 95 % content, 95 % confidence, sigma unknown)
    assert tolerance_factor("normal", n, 0.05, 0.05) == pytest.approx(k, abs=6e-4)


@pytest.mark.parametrize("family,dist", [("gumbel", sps.gumbel_r(3.0, 2.0)),
                                         ("normal", sps.norm(3.0, 2.0))])
def test_tolerance_bound_covers_the_quantile_at_nominal_rate(family, dist):
    n, reps = 12, 20000
    x = dist.rvs(size=(reps, n), random_state=np.random.default_rng(42))
    k = tolerance_factor(family, n, 0.05, 0.05)
    covered = x.mean(1) + k * x.std(1, ddof=1) >= dist.isf(0.05)
    se = math.sqrt(0.95 * 0.05 / reps)
    assert abs(covered.mean() - 0.95) < 3.5 * se


@pytest.mark.parametrize("family", ["normal", "gumbel"])
def test_exceedance_bounds_invert_the_tolerance_rule(family):
    n, a, alpha = 15, 0.05, 0.02
    k_high = tolerance_factor(family, n, a, alpha)
    k_low = tolerance_factor(family, n, a, 1 - alpha)
    for t in (k_low - 0.3, k_low + 0.05, 0.5 * (k_low + k_high), k_high - 0.05, k_high + 0.3):
        low, high = exceedance_bounds(family, n, t, alpha)
        assert low <= high
        assert (high <= a) == (t >= k_high)
        assert (low > a) == (t < k_low)


def test_probability_plot_correlation_is_that_of_probplot():
    rng = np.random.default_rng(3)
    x = rng.gumbel(size=25)
    assert ppcc(x[None, :], "gumbel")[0] == pytest.approx(
        sps.probplot(x, dist=sps.gumbel_r)[1][2], rel=1e-12)
    assert ppcc(x[None, :], "normal")[0] == pytest.approx(sps.probplot(x)[1][2], rel=1e-12)


def test_distribution_check_holds_its_level_and_rejects_the_wrong_family():
    rng = np.random.default_rng(11)
    reps, n = 4000, 30
    p_normal = distribution_check(rng.standard_normal((reps, n)), "normal")
    p_gumbel = distribution_check(rng.gumbel(size=(reps, n)), "gumbel")
    for p in (p_normal, p_gumbel):
        assert abs((p < 0.05).mean() - 0.05) < 3 * math.sqrt(0.05 * 0.95 / reps)
    # exponential values are not normal, a smallest-extreme-value sample is no Gumbel of maxima:
    # rejected far more often than 5 %
    expo = rng.exponential(size=(reps, n))
    assert (distribution_check(expo, "normal") < 0.05).mean() > 0.8
    assert (distribution_check(-rng.gumbel(size=(reps, n)), "gumbel") < 0.05).mean() > 0.8


def test_lognormal_is_the_normal_rule_on_the_log_scale():
    x = np.exp(np.random.default_rng(5).normal(5.0, 0.1, 12))
    lg = parametric_assessment(x, 200.0, "max", "lognormal", 0.05, 0.05)
    nm = parametric_assessment(np.log(x), math.log(200.0), "max", "normal", 0.05, 0.05)
    assert lg["t"] == pytest.approx(nm["t"], rel=1e-12)
    assert lg["tolerance_bound"] == pytest.approx(math.exp(nm["tolerance_bound"]), rel=1e-12)
    assert parametric_assessment(-x, 1.0, "max", "lognormal", 0.05, 0.05)["why"]


# ---------------------------------------------------------------- looks
def test_look_schedule_and_spending():
    looks = look_schedule(10, 200)
    assert looks == tuple(range(10, 201, 10))
    assert look_schedule(3, 8) == (3, 6, 8)
    assert look_schedule(5, 5) == (5,)
    alphas = look_alphas(looks, ALPHA)
    assert sum(alphas) == pytest.approx(ALPHA, rel=1e-12)
    # Pocock-type spending alpha ln(1 + (e - 1) t) at t = 10/200
    assert alphas[0] == pytest.approx(ALPHA * math.log(1 + (math.e - 1) / 20), rel=1e-12)
    assert all(x > 0 for x in alphas)


# ---------------------------------------------------------------- cell_decision
def _stream(rng, n, stat_max=(368.0, 7.8), stat_min=(79.5, 6.0)):
    return [[dict(stat_max_N=rng.normal(*stat_max), stat_min_N=rng.normal(*stat_min),
                  max_lateral_deviation_m=0.30 + 0.01 * rng.gumbel(),
                  max_head_uplift_m=0.12 + 0.005 * rng.gumbel())] for _ in range(n)]


GUMBEL_MAXIMA = (("max_head_uplift_m", "gumbel"), ("max_lateral_deviation_m", "gumbel"))
NORMAL_FORCES = (("stat_max_N", "normal"), ("stat_min_N", "normal"))
PARAMETRIC = AssessmentSettings(stat_max_limit_N=450.0, verdict_method="parametric",
                                parametric_families=GUMBEL_MAXIMA)


def test_statistic_without_family_stays_binomial():
    s = AssessmentSettings(stat_max_limit_N=450.0, verdict_method="parametric")
    d = cell_decision(_stream(np.random.default_rng(8), 10), s, min_realisations=10,
                      max_realisations=200)
    uplift = next(r for r in d.rows if r["statistic"] == "max_head_uplift_m")
    assert uplift["verdict_method"] == "binomial" and uplift["fallback"].startswith("no family")
    assert uplift["verdict"] == "undecided" and d.stop_reason == "running"


def test_cell_decision_parametric_stops_at_the_first_look_with_iso_bounds():
    stats = _stream(np.random.default_rng(8), 60)
    iso = AssessmentSettings(stat_max_limit_N=450.0, verdict_method="parametric",
                             parametric_families=GUMBEL_MAXIMA + (("stat_max_N", "normal"),))
    d = cell_decision(stats, iso, min_realisations=10, max_realisations=200)
    assert (d.n_used, d.stop_reason, d.decided) == (10, "decided", True)
    row = next(r for r in d.rows if r["statistic"] == "stat_max_N")
    x = np.array([s[0]["stat_max_N"] for s in stats[:10]])
    alpha0 = ALPHA * math.log(1 + (math.e - 1) * 10 / 200)
    k = sps.nct.ppf(1 - alpha0, 9, math.sqrt(10) * sps.norm.isf(0.05)) / math.sqrt(10)
    assert row["tolerance_bound"] == pytest.approx(x.mean() + k * x.std(ddof=1), rel=1e-9)
    assert row["verdict_method"] == "parametric" and row["verdict"] == "acceptable"
    # realisations beyond the prefix do not matter
    later = stats[:10] + _stream(np.random.default_rng(99), 50, stat_max=(600.0, 50.0))
    assert repr(cell_decision(later, iso, min_realisations=10,
                              max_realisations=200)) == repr(d)


def test_cell_decision_binomial_running_decided_and_maximum():
    s = AssessmentSettings(stat_max_limit_N=450.0)
    stats = _stream(np.random.default_rng(8), 200)
    running = cell_decision(stats[:65], s, min_realisations=10, max_realisations=200)
    assert (running.n_used, running.stop_reason, running.decided) == (65, "running", False)
    done = cell_decision(stats, s, min_realisations=10, max_realisations=200)
    # no violation anywhere: every criterion acceptable at the first look >= 68
    assert (done.n_used, done.stop_reason) == (70, "decided")
    assert {r["verdict"] for r in done.rows} == {"acceptable"}
    again = cell_decision(stats, s, min_realisations=10, max_realisations=200)
    assert repr(done) == repr(again)  # deterministic (repr: the rows hold NaN)
    # head uplift right at its limit in 5 % of the realisations: never decided
    rng = np.random.default_rng(1)
    for st in stats:
        st[0]["max_head_uplift_m"] = 0.25 if rng.random() < 0.05 else 0.1
    top = cell_decision(stats, s, min_realisations=10, max_realisations=200)
    assert (top.n_used, top.stop_reason, top.decided) == (200, "maximum reached", True)


def test_distribution_check_rejection_falls_back_to_binomial():
    stats = _stream(np.random.default_rng(8), 10)
    for j, st in enumerate(stats):  # nine equal values and one far off: not normal
        st[0]["stat_max_N"] = 300.0 + (60.0 if j == 0 else 0.1 * j)
    d = cell_decision(stats, PARAMETRIC, min_realisations=10, max_realisations=200)
    row = next(r for r in d.rows if r["statistic"] == "stat_max_N")
    assert row["check_p"] < 0.05
    assert row["verdict_method"] == "binomial" and "rejected" in row["fallback"]
    assert row["verdict"] == "undecided" and d.stop_reason == "running"


# ---------------------------------------------------------------- error rates
@pytest.mark.parametrize("p", [0.03, 0.05, 0.08])
def test_sequential_binomial_error_rate_at_most_alpha(p):
    reps = 4000
    r = bernoulli_study(p, reps, "sequential", AssessmentSettings(), seed=1)
    m = r.summary()
    assert m["wrong"] <= _upper(reps)
    if p == 0.05:  # the error of "acceptable" as p comes down to the allowed share
        assert m["acceptable"] <= _upper(reps)


def test_peeking_at_the_fixed_binomial_rule_inflates_the_error():
    reps = 4000
    r = bernoulli_study(0.05, reps, "peeking", AssessmentSettings(), seed=1)
    assert r.summary()["wrong"] > _upper(reps)


@pytest.mark.parametrize("dist", ["normal", "gumbel", "lognormal"])
def test_sequential_parametric_error_rate_at_most_alpha(dist):
    reps = 2000
    r = parametric_study(dist, 0.05, reps, "sequential", AssessmentSettings(), seed=2)
    m = r.summary()
    assert m["wrong"] <= _upper(reps) and m["acceptable"] <= _upper(reps)


def test_peeking_at_the_fixed_tolerance_rule_inflates_the_error():
    reps = 2000
    r = parametric_study("normal", 0.05, reps, "peeking", AssessmentSettings(), seed=2)
    m = r.summary()
    assert m["wrong"] > _upper(reps) and m["acceptable"] > _upper(reps)


# ---------------------------------------------------------------- settings
def test_verdict_method_settings_from_toml():
    data = {"verdict_method": "parametric",
            "verdict_methods": {"max_lateral_deviation_m": "binomial"},
            "parametric_families": {"stat_max_N": "lognormal"}}
    r = TableReader(data, "c.toml", "assessment")
    s = read_assessment_settings(r)
    r.finish()
    assert s.method_for("stat_max_N") == "parametric"
    assert s.method_for("max_lateral_deviation_m") == "binomial"
    assert s.family_for("stat_max_N") == "lognormal" and s.family_for("stat_min_N") == "gumbel"
    assert s.family_for("max_head_uplift_m") == ""  # no default family: binomial
    for bad, key in [({"verdict_method": "bayes"}, "assessment.verdict_method"),
                     ({"verdict_methods": {"mean_N": "binomial"}}, "assessment.verdict_methods"),
                     ({"parametric_families": {"stat_max_N": "weibull"}},
                      "assessment.parametric_families.stat_max_N")]:
        r = TableReader(bad, "c.toml", "assessment")
        read_assessment_settings(r)
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")) as exc:
            r.finish()
        assert "c.toml" in str(exc.value)


# ---------------------------------------------------------------- the report
def _sequential_store(max_r=40):
    rng = np.random.default_rng(4)
    values = {}
    for u, centre in ((20.0, 300.0), (30.0, 440.0)):
        values[(u, 0.25)] = [dict(stat_max_N=rng.normal(centre, 8.0),
                                  stat_min_N=rng.normal(80.0, 6.0),
                                  max_lateral_deviation_m=0.3 + 0.01 * rng.gumbel(),
                                  max_head_uplift_m=0.1 + 0.005 * rng.gumbel())
                             for _ in range(max_r)]
    # the force statistics are normal by construction: the normal family for them
    settings = AssessmentSettings(stat_max_limit_N=450.0, verdict_method="parametric",
                                  parametric_families=GUMBEL_MAXIMA + NORMAL_FORCES)
    campaign = FakeCampaign(assessment=settings, stopping=FakeStopping("verdict", 10),
                            axes=FakeAxes(max_r))
    return statistics_store(values, campaign=campaign)


def test_sequential_report_uses_the_prefix_and_marks_unused_jobs(tmp_path):
    store = _sequential_store()
    t = collect(store)
    assert t.sequential == (10, 40)
    crit = t.summary[t.summary["limit"].notna()]
    by_u = {u: g for u, g in crit.groupby("wind_speed_mps")}
    n20 = int(by_u[20.0]["n_used"].iloc[0])
    assert by_u[20.0]["stop_reason"].iloc[0] == "decided" and n20 < 40
    assert (by_u[20.0]["n"] == n20).all()
    # the numbers are those of the prefix 0..n_used-1
    jobs = t.jobs[t.jobs["wind_speed_mps"] == 20.0]
    assert (jobs["used_for_verdict"] == (jobs["realisation"] < n20)).all()
    row = by_u[20.0].set_index("statistic").loc["stat_max_N"]
    assert row["mean"] == pytest.approx(jobs.loc[jobs["realisation"] < n20, "stat_max_N"].mean())
    assert row["verdict_method"] == "parametric"
    write_report(store, pdf=None, csv=tmp_path / "jobs.csv", summary_csv=tmp_path / "s.csv")
    header = (tmp_path / "s.csv").read_text().splitlines()[0].split(",")
    i = header.index("verdict_robustness")
    assert header[i + 1:i + 4] == ["verdict_method", "n_used", "stop_reason"]
    assert "used_for_verdict" in (tmp_path / "jobs.csv").read_text().splitlines()[0]
    text = verdict_rule_text(t)
    assert "confidence sequence" in text and "spending" in text and "looks at n = 10, 20" in text


def test_fixed_campaign_keeps_the_fixed_rule():
    store = _sequential_store()
    store.campaign.stopping = FakeStopping("none", 10)
    t = collect(store)
    assert t.sequential is None and "used_for_verdict" not in t.jobs
    crit = t.summary[t.summary["limit"].notna()]
    assert (crit["n_used"] == 40).all() and (crit["stop_reason"] == "fixed").all()
    # the fixed parametric rule: ISO k at alpha = 1 - level on all 40 realisations
    row = crit[(crit["wind_speed_mps"] == 20.0) & (crit["statistic"] == "stat_min_N")].iloc[0]
    jobs = t.jobs[t.jobs["wind_speed_mps"] == 20.0]["stat_min_N"].to_numpy()
    k = sps.nct.ppf(0.95, 39, math.sqrt(40) * sps.norm.isf(0.05)) / math.sqrt(40)
    assert row["tolerance_bound"] == pytest.approx(jobs.mean() - k * jobs.std(ddof=1), rel=1e-9)


def test_verdict_method_settings_never_enter_the_fingerprint():
    from pantowind.assessment import fingerprint_form

    base = fingerprint_form(AssessmentSettings())
    assert not {"verdict_method", "verdict_methods", "parametric_families",
                "distribution_check_level"} & set(base)
    form = fingerprint_form(AssessmentSettings(verdict_method="parametric",
                                               parametric_families=GUMBEL_MAXIMA,
                                               distribution_check_level=0.1))
    assert form == base


def test_sequential_cell_stopped_by_a_failed_realisation_says_so():
    # realisation 3 of the 20 m/s cell failed: its verdict uses realisations 0..2 only and the
    # summary names the reason, as the runner does (the 30 m/s cell is not affected)
    store = _sequential_store()
    failed = (store.jobs_df["wind_speed_mps"] == 20.0) & (store.jobs_df["realisation"] == 3)
    store.jobs_df.loc[failed, "status"] = "failed"
    crit = collect(store).summary
    crit = crit[crit["limit"].notna()]
    by_u = {u: g for u, g in crit.groupby("wind_speed_mps")}
    assert (by_u[20.0]["stop_reason"] == "failed realisation").all()
    assert (by_u[20.0]["n_used"] == 3).all()
    assert (by_u[30.0]["stop_reason"] != "failed realisation").all()


def test_sequential_cell_waits_for_its_first_realisation():
    # realisation 0 of the 20 m/s cell not done yet: its prefix is empty, whatever came after
    store = _sequential_store()
    first = (store.jobs_df["wind_speed_mps"] == 20.0) & (store.jobs_df["realisation"] == 0)
    store.jobs_df.loc[first, "status"] = "missing"
    t = collect(store)
    crit = t.summary[t.summary["limit"].notna() & (t.summary["wind_speed_mps"] == 20.0)]
    assert (crit["stop_reason"] == "running").all() and (crit["n_used"] == 0).all()
    assert (crit["verdict"] == "no data").all()
    assert not t.jobs.loc[t.jobs["wind_speed_mps"] == 20.0, "used_for_verdict"].any()
    other = t.summary[t.summary["limit"].notna() & (t.summary["wind_speed_mps"] == 30.0)]
    assert (other["stop_reason"] == "decided").all()


def test_study_verdicts_are_those_of_criterion_row():
    # the vectorised study path (and its fallback cache) against criterion_row, row by row
    from dataclasses import replace

    from pantowind.assessment._ensemble import Criterion
    from pantowind.assessment._sequential import criterion_row

    s = replace(AssessmentSettings(), verdict_method="parametric",
                parametric_families=(("stat_max_N", "normal"),))
    r = parametric_study("lognormal", 0.05, 60, "sequential", s, min_realisations=10,
                         max_realisations=40, seed=3, family="normal")
    rng = np.random.default_rng([3, 1])  # the study's stream for "lognormal"
    x = sps.lognorm(0.3, scale=200.0).rvs(size=(60, 40), random_state=rng)
    crit = Criterion("stat_max_N", float(sps.lognorm(0.3, scale=200.0).isf(0.05)), "max", "")
    alphas = dict(zip(look_schedule(10, 40), look_alphas(look_schedule(10, 40), ALPHA),
                      strict=True))
    for j in range(60):
        n = int(r.n_used[j])
        row = criterion_row(x[j, :n], crit, s, ALPHA, alphas[n], True, bounds=False)
        assert row["verdict"] == r.verdicts[j]


def test_cell_decision_reads_the_head_uplift_of_the_settings_reference():
    stats = _stream(np.random.default_rng(8), 90)
    for st in stats:  # stored as run_statistics stores them: every reference
        st[0].update(max_head_uplift_start_m=0.1, max_head_uplift_contact_wire_at_rest_m=0.3,
                     max_head_uplift_contact_wire_mean_wind_m=0.1)
    s = AssessmentSettings(stat_max_limit_N=450.0)
    rows = cell_decision(stats, s, min_realisations=10, max_realisations=200).rows
    uplift = next(r for r in rows if r["statistic"] == "max_head_uplift_m")
    assert uplift["n_exceed"] == uplift["n"]  # 0.3 m > 0.2 m everywhere
    s = AssessmentSettings(stat_max_limit_N=450.0, head_uplift_reference="start")
    rows = cell_decision(stats, s, min_realisations=10, max_realisations=200).rows
    assert next(r for r in rows if r["statistic"] == "max_head_uplift_m")["n_exceed"] == 0
