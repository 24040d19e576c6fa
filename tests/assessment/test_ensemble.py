"""Across-realisation statistics: spread, exceedance, confidence intervals, densities."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps

from pantowind.assessment import (
    AssessmentSettings,
    clopper_pearson_interval,
    criteria,
    density,
    exceedance,
    spread,
    wilson_interval,
)

# Newcombe, R.G. (1998), "Two-sided confidence intervals for the single proportion: comparison of
# seven methods", Statistics in Medicine 17:857-872, Table I: method 3 (Wilson score, no continuity
# correction) and method 5 (Clopper-Pearson "exact"), 95 %.
NEWCOMBE_TABLE_I = [
    # k, n, Wilson (lo, hi), Clopper-Pearson (lo, hi)
    (81, 263, (0.2553, 0.3662), (0.2527, 0.3676)),
    (15, 148, (0.0624, 0.1605), (0.0578, 0.1617)),
    (0, 20, (0.0000, 0.1611), (0.0000, 0.1684)),
    (1, 29, (0.0061, 0.1718), (0.0009, 0.1776)),
    (29, 29, (0.8830, 1.0000), (0.8806, 1.0000)),
    (0, 10, (0.0000, 0.2775), (0.0000, 0.3085)),
]


@pytest.mark.parametrize("k,n,wilson,cp", NEWCOMBE_TABLE_I)
def test_intervals_against_newcombe_1998(k, n, wilson, cp):
    np.testing.assert_allclose(wilson_interval(k, n), wilson, atol=5e-5)  # 4 decimals published
    np.testing.assert_allclose(clopper_pearson_interval(k, n), cp, atol=5e-5)


@pytest.mark.parametrize("k,n", [(0, 7), (3, 7), (7, 7), (12, 200), (57, 200), (1, 2000)])
def test_wilson_against_textbook_form(k, n):
    # the other textbook form: (2 n p + z^2 -+ z sqrt(z^2 + 4 n p (1-p))) / (2 (n + z^2))
    z = 1.959963984540054
    p = k / n
    root = z * np.sqrt(z * z + 4 * n * p * (1 - p))
    expected = (
        (2 * n * p + z * z - root) / (2 * (n + z * z)),
        (2 * n * p + z * z + root) / (2 * (n + z * z)),
    )
    np.testing.assert_allclose(wilson_interval(k, n), expected, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("k,n", [(0, 20), (3, 20), (20, 20), (57, 200)])
def test_clopper_pearson_inverts_the_binomial_tails(k, n):
    lo, hi = clopper_pearson_interval(k, n)
    if k < n:  # P(X <= k | hi) = alpha/2
        assert sps.binom.cdf(k, n, hi) == pytest.approx(0.025, rel=1e-8)
    else:
        assert hi == 1.0
    if k > 0:  # P(X >= k | lo) = alpha/2
        assert sps.binom.sf(k - 1, n, lo) == pytest.approx(0.025, rel=1e-8)
    else:
        assert lo == 0.0 and hi == pytest.approx(1 - 0.025 ** (1 / n), rel=1e-12)


def test_spread_quartiles_and_nan_left_out():
    s = spread(np.array([9, 1, 5, 3, np.nan, 7, 2, 8, 4, 6], dtype=float))
    assert s == dict(n=9, min=1.0, q1=3.0, median=5.0, q3=7.0, max=9.0, mean=5.0)
    assert spread(np.array([np.nan]))["n"] == 0


def test_exceedance_on_ensemble_at_exact_quantiles_of_a_normal():
    """n values at the (i + 1/2)/n quantiles of N(300, 40): the empirical share above 350 N is
    within 1/n of 1 - Phi(1.25); the KDE (a normal smoothed by a normal kernel) gives the tail of
    N(300, 40^2 (1 + h^2)) with Scott's factor h = n^(-1/5)."""
    settings = AssessmentSettings()
    crit = {c.statistic: c for c in criteria(settings)}
    n = 400
    u = (np.arange(n) + 0.5) / n
    e = exceedance(sps.norm.ppf(u, 300.0, 40.0), crit["stat_max_N"])
    p_true = sps.norm.sf(1.25)  # 0.10565
    assert e["n"] == n
    assert e["n_exceed"] == np.count_nonzero(u > sps.norm.cdf(1.25))
    assert abs(e["probability"] - p_true) <= 1 / n
    assert e["ci_low"] < p_true < e["ci_high"]
    h = n ** (-1 / 5)
    # the quantile ensemble's sample std is slightly below 40: 1e-3 covers that
    assert e["kde_probability"] == pytest.approx(sps.norm.sf(1.25 / np.sqrt(1 + h * h)), abs=1e-3)
    # statistical minimum: violated when <= 0 N; N(20, 15): P = Phi(-4/3)
    e = exceedance(sps.norm.ppf(u, 20.0, 15.0), crit["stat_min_N"])
    assert abs(e["probability"] - sps.norm.cdf(-4 / 3)) <= 1 / n
    # ties: exactly at the limit counts as violating the minimum, not the maximum
    assert exceedance(np.array([0.0, 1.0]), crit["stat_min_N"])["n_exceed"] == 1
    assert exceedance(np.array([350.0, 351.0]), crit["stat_max_N"])["n_exceed"] == 1


def exact_coverage(interval, n: int, p: float) -> float:
    """sum_k Binomial(k; n, p) [p in interval(k, n)]: the exact coverage at p."""
    return sum(sps.binom.pmf(k, n, p) for k in range(n + 1)
               if interval(k, n)[0] <= p <= interval(k, n)[1])


def coverage_problems(interval, n: int, conservative: bool, nominal: float = 0.95) -> list[str]:
    """What is wrong with the coverage of a nominal-``nominal`` interval for n trials, over
    p = 0.05 .. 0.95: its mean coverage more than 0.01 below nominal (Brown, Cai & DasGupta 2001,
    Statistical Science 16:101-133, Fig. 5: the Wilson interval's mean coverage sits at the
    nominal level) or, for an interval that claims to be conservative (Clopper-Pearson), a
    coverage below nominal at any p (it holds for every p by construction)."""
    grid = np.linspace(0.05, 0.95, 91)
    cov = np.array([exact_coverage(interval, n, p) for p in grid])
    problems = []
    if cov.mean() < nominal - 0.01:
        problems.append(f"mean coverage {cov.mean():.4f} < {nominal - 0.01}")
    if conservative and cov.min() < nominal - 1e-12:
        problems.append(f"coverage {cov.min():.4f} < {nominal} at p = {grid[cov.argmin()]:.3f}")
    return problems


@pytest.mark.parametrize("method", ["wilson", "clopper-pearson"])
def test_interval_coverage_on_random_ensembles_matches_exact_coverage(method):
    """2000 campaigns of 40 realisations of a N(300, 40) statistical maximum: the number of
    violations is Binomial(40, P(> 350 N)) (the share of campaigns whose interval covers the true
    P equals the exact binomial coverage sum_k pmf(k) [p in CI(k)] within Monte Carlo error, 3
    sigma), and that exact coverage is near nominal, there and over p = 0.05 .. 0.95."""
    crit = criteria(AssessmentSettings())[0]
    p_true, n, n_campaigns = sps.norm.sf(1.25), 40, 2000
    rng = np.random.default_rng(20261212)
    values = rng.normal(300.0, 40.0, (n_campaigns, n))
    k = np.count_nonzero(crit.violated(values), axis=1)
    interval = wilson_interval if method == "wilson" else clopper_pearson_interval
    ci = {kk: interval(kk, n) for kk in range(n + 1)}
    mc = np.mean([ci[kk][0] <= p_true <= ci[kk][1] for kk in k])
    exact = exact_coverage(interval, n, p_true)
    assert 0.92 < exact < 0.99  # near the nominal 95 % (Clopper-Pearson is conservative)
    assert abs(mc - exact) < 3 * np.sqrt(exact * (1 - exact) / n_campaigns)
    assert coverage_problems(interval, n, conservative=method == "clopper-pearson") == []
    # and exceedance() gives these very intervals for one of the campaigns
    e = exceedance(values[0], crit, method=method)
    assert (e["n_exceed"], e["ci_low"], e["ci_high"]) == (k[0], *ci[k[0]])


def _wald(level: float, shift: float = 0.0):
    z = sps.norm.ppf(0.5 + level / 2)

    def interval(k: int, n: int) -> tuple[float, float]:
        p = k / n
        h = z * np.sqrt(p * (1 - p) / n)
        return p - h + shift, p + h + shift

    return interval


@pytest.mark.parametrize("level,shift", [(0.90, 0.02), (0.90, -0.02), (0.90, 0.0), (0.95, 0.0)])
def test_coverage_check_fails_for_wald_intervals(level, shift):
    """The coverage check has power: a 90 % Wald interval, shifted or not, and even the 95 % Wald
    interval (mean coverage about 0.925 at n = 40) are refused."""
    assert coverage_problems(_wald(level, shift), 40, conservative=False) != []
    assert coverage_problems(_wald(level, shift), 40, conservative=True) != []


def test_density_integrates_to_one_and_matches_kde_formula():
    rng = np.random.default_rng(5)
    v = rng.normal(250.0, 30.0, 300)
    grid = np.linspace(50, 450, 4001)
    d = density(v, grid)
    assert np.trapezoid(d, grid) == pytest.approx(1.0, abs=1e-6)
    h = 300 ** (-1 / 5) * v.std(ddof=1)  # Scott's rule, Gaussian kernel
    manual = sps.norm.pdf((grid[:, None] - v[None, :]) / h).sum(1) / (300 * h)
    np.testing.assert_allclose(d, manual, rtol=1e-10, atol=1e-14)
    assert density(np.array([1.0]), grid) is None
    assert density(np.array([2.0, 2.0]), grid) is None
