"""The coverage estimator of benchmarks/study_shape_coverage.py (docs/report.md, "Family per
statistic") against closed forms.

For n independent normal values the one-sided (1 - a, 1 - alpha) upper tolerance bound
``m + k s``, ``k = t'_{n-1, 1-alpha}(sqrt(n) z_{1-a}) / sqrt(n)``, lies above the population's
p-quantile ``mu + z_p sigma`` with probability ``P(T <= sqrt(n) k)``, T noncentral t with n - 1
degrees of freedom and noncentrality ``sqrt(n) z_p``: exactly 1 - alpha at p = 1 - a, more below,
less above. The estimator (the verdict's ``parametric_assessment`` bound, counted against a
reference quantile) must give these numbers within its Monte Carlo error.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as sps

from pantowind.assessment import AssessmentSettings

PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "study_shape_coverage.py"
_spec = importlib.util.spec_from_file_location("study_shape_coverage", PATH)
study = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = study  # dataclasses look their module up
_spec.loader.exec_module(study)

SETTINGS = AssessmentSettings()  # 5 % allowed share, 95 % confidence, check at 0.05
REPS = 4000
MU, SIGMA = 370.0, 8.0


def exact_normal_coverage(n: int, p: float, kind: str) -> float:
    """P(bound on the safe side of the p-quantile) for n normal values (independent of the
    package: k from scipy's noncentral t)."""
    a, alpha = SETTINGS.verdict_allowed_share, 1.0 - SETTINGS.verdict_confidence_level
    k = sps.nct.ppf(1.0 - alpha, n - 1, math.sqrt(n) * sps.norm.isf(a)) / math.sqrt(n)
    z = sps.norm.ppf(p) if kind == "max" else sps.norm.isf(p)  # lower tail: mirror image
    return float(sps.nct.cdf(math.sqrt(n) * k, n - 1, math.sqrt(n) * z))


def tolerance(c: float, m: int) -> float:
    """Four Monte Carlo standard errors of a share c estimated from m trials."""
    return 4.0 * math.sqrt(c * (1.0 - c) / m)


@pytest.mark.parametrize("kind,p,n", [("max", 0.95, 10), ("max", 0.90, 10), ("max", 0.975, 10),
                                      ("max", 0.95, 40), ("min", 0.05, 10), ("min", 0.10, 20)])
def test_normal_bound_coverage_is_the_noncentral_t_probability(kind, p, n):
    rng = np.random.default_rng([21, n, int(1000 * p)])
    draws = MU + SIGMA * rng.standard_normal((REPS, n))
    bound, _ = study.bounds_and_checks(draws, kind, "normal", SETTINGS)
    quantile = MU + SIGMA * sps.norm.ppf(p)
    got, m = study.coverage(bound, quantile, kind)
    want = exact_normal_coverage(n, p, kind)
    assert m == REPS
    assert abs(got - want) <= tolerance(want, m), (got, want)


def test_lognormal_bound_on_lognormal_values_covers_at_the_nominal_level():
    rng = np.random.default_rng(2113)
    n, p = 20, 0.95
    draws = np.exp(0.5 + 0.6 * rng.standard_normal((REPS, n)))  # skew 2.3 on the value scale
    bound, _ = study.bounds_and_checks(draws, "max", "lognormal", SETTINGS)
    got, m = study.coverage(bound, math.exp(0.5 + 0.6 * sps.norm.ppf(p)), "max")
    want = exact_normal_coverage(n, p, "max")
    assert abs(got - want) <= tolerance(want, m), (got, want)


@pytest.mark.parametrize("kind,n", [("max", 10), ("min", 10), ("max", 40)])
def test_cell_coverage_of_a_large_normal_cell_is_nominal(kind, n):
    """A cell so large that the finite population and the quantile's error vanish: both schemes
    give 1 - alpha, also counting only subsamples that pass the check (the probability-plot
    correlation is location-scale invariant, hence independent of the normal mean and sd), and
    the check passes in 1 - level of them."""
    rng = np.random.default_rng([7, n])
    cell = MU + SIGMA * rng.standard_normal(20_000)
    c = study.cell_coverage(cell, kind, "normal", n, REPS // 2, SETTINGS, rng)
    want = SETTINGS.verdict_confidence_level
    for got, m in ((c.finite, c.n_finite), (c.smoothed, c.n_smoothed),
                   (c.finite_used, c.n_finite_used), (c.smoothed_used, c.n_smoothed_used)):
        assert abs(got - want) <= tolerance(want, m), (got, want, c)
    rate = 1.0 - SETTINGS.distribution_check_level
    assert abs(c.pass_rate - rate) <= tolerance(rate, c.n_finite)


def test_quantile_interval_covers_at_its_level():
    """The order-statistic interval of the 95 % quantile from 200 values covers it in at least
    90 % of samples (and not much more: equal tails of at most 5 % each)."""
    rng = np.random.default_rng(16269)
    reps = 4000
    hits = 0
    for _ in range(reps):
        lo, hi = study.quantile_interval(rng.random(200), 0.95)
        hits += lo <= 0.95 <= hi
    share = hits / reps
    assert 0.90 - tolerance(0.9, reps) <= share <= 0.94, share


def test_smoothed_population_keeps_the_variance_and_knows_its_quantile():
    rng = np.random.default_rng(1975)
    cell = rng.gumbel(size=200)
    pop = study.Smoothed.of(cell)
    draws = pop.draw(200_000, 1, rng)[0]
    assert draws.var() == pytest.approx(cell.var(ddof=1), rel=0.02)
    for p in (0.05, 0.95):
        share = np.mean(draws <= pop.quantile(p))
        assert abs(share - p) <= tolerance(p, draws.size)


@pytest.mark.parametrize("finite,smoothed,want", [
    ((0.90, 0.97), (0.91, 0.96), "meets"),
    ((0.80, 0.94), (0.82, 0.94), "meets"),      # 0.94 + 2 sqrt(0.94 0.06 / 2000) = 0.9506
    ((0.80, 0.935), (0.82, 0.935), "below"),    # 0.935 + 0.0110 = 0.946
    ((0.80, 0.90), (0.90, 0.96), "mixed"),
])
def test_coverage_verdict(finite, smoothed, want):
    """``below`` only when the favourable end of both ranges is 2 standard errors short."""
    assert study.coverage_verdict(finite, smoothed, 2000, 2000, 0.95) == want


@pytest.mark.parametrize("skewness", [0.4, 2.0, -0.8])
def test_skewed_population_has_the_skewness_and_the_quantile(skewness):
    rng = np.random.default_rng(95)
    draws, q = study.skewed_draws(skewness, 400_000, 1, rng, 0.95)
    assert sps.skew(draws[0]) == pytest.approx(skewness, abs=0.04 + 0.05 * abs(skewness))
    assert abs(np.mean(draws[0] <= q) - 0.95) <= tolerance(0.95, draws.size)


def test_implied_coverage_without_skew_is_the_noncentral_t_probability():
    rng = np.random.default_rng(5)
    got = study.implied_coverage(0.0, "max", 10, REPS, SETTINGS, rng)
    want = exact_normal_coverage(10, 0.95, "max")
    assert abs(got - want) <= tolerance(want, REPS)
