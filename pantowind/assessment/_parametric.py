"""Parametric verdict: one-sided tolerance bounds and exceedance probabilities under a fitted
family (docs/report.md, "The parametric verdict").

Every family is a location-scale family on some scale of the statistic, fitted by the sample mean
``m`` and standard deviation ``s`` (ddof = 1) on that scale. The criterion is first turned into an
upper-tail one: a "min" criterion (violated when ``value <= limit``) is negated. With
``T = (limit - m) / s`` on that scale and ``W_p = (q_{1-p} - m*) / s*`` the same pivot of a sample
of n from the standard family (``q_{1-p}`` its ``1 - p`` quantile):

- the one-sided (1 - a, 1 - alpha) upper tolerance bound is ``m + k s`` with ``k`` the
  ``1 - alpha`` quantile of ``W_a``; "acceptable" when ``T >= k`` (the bound is at most the limit);
- the lower confidence bound of the exceedance probability is above ``a`` when ``T < k_low``,
  the ``alpha`` quantile of ``W_a``: "not acceptable";
- normal: ``sqrt(n) W_p`` is noncentral t with n - 1 degrees of freedom and noncentrality
  ``sqrt(n) z_{1-p}`` (ISO 16269-6:2014, 5.2 and annex); lognormal: the normal family on
  ``log(value)``; Gumbel (largest extreme value, or smallest for a "min" criterion): the
  quantiles of ``W_p`` from a seeded Monte Carlo sample of standard Gumbel samples (the pivot is
  parameter free for location-scale families, Lawless 2003, Sec. 6.1).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy import optimize
from scipy import stats as sps

#: Families the parametric verdict can fit.
FAMILIES = ("normal", "lognormal", "gumbel")
#: Monte Carlo sample size for the Gumbel pivot and the probability-plot correlation null.
GUMBEL_DRAWS = 200_000
PPCC_DRAWS = 20_000
_EULER = 0.5772156649015329


def upper_tail(values: np.ndarray, limit: float, kind: str, family: str
               ) -> tuple[np.ndarray, float, str]:
    """``(y, limit_y, why)``: the values and the limit on the family's scale, oriented so that a
    violation is ``y > limit_y``; ``why`` is non-empty when the family does not apply."""
    v = np.asarray(values, dtype=float)
    lim = float(limit)
    if family == "lognormal":
        if np.any(v <= 0) or not lim > 0:
            return v, lim, "lognormal needs positive values and a positive limit"
        v, lim = np.log(v), math.log(lim)
    if kind == "min":
        v, lim = -v, -lim
    return v, lim, ""


# ---------------------------------------------------------------- pivots of the standard family
@lru_cache(maxsize=512)
def _gumbel_moments(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(m*, s*) of GUMBEL_DRAWS standard Gumbel samples of size n (seeded by n)."""
    rng = np.random.default_rng([16269, n])
    m = np.empty(GUMBEL_DRAWS)
    s = np.empty(GUMBEL_DRAWS)
    chunk = max(1, 2_000_000 // n)
    for a in range(0, GUMBEL_DRAWS, chunk):
        b = min(GUMBEL_DRAWS, a + chunk)
        x = rng.gumbel(size=(b - a, n))
        m[a:b] = x.mean(1)
        s[a:b] = x.std(1, ddof=1)
    return m, s


def _standard_quantile(family: str, p: float) -> float:
    """The 1 - p quantile of the standard family (on its scale, upper tail)."""
    if family == "gumbel":
        return -math.log(-math.log1p(-p))
    return float(sps.norm.isf(p))


@lru_cache(maxsize=4096)
def tolerance_factor(family: str, n: int, allowed_share: float, alpha: float) -> float:
    """The ``1 - alpha`` quantile of ``W_a`` (a = allowed_share): the k of the one-sided
    (1 - a content, 1 - alpha confidence) upper tolerance bound ``m + k s``. A ``alpha`` above 0.5
    gives the lower quantile used for "not acceptable" (pass ``1 - alpha``)."""
    if n < 2:
        return math.inf
    if family in ("normal", "lognormal"):
        z = float(sps.norm.isf(allowed_share))
        return float(sps.nct.ppf(1.0 - alpha, n - 1, math.sqrt(n) * z)) / math.sqrt(n)
    m, s = _gumbel_moments(n)
    return float(np.quantile((_standard_quantile(family, allowed_share) - m) / s, 1.0 - alpha))


def exceedance_bounds(family: str, n: int, t: float, alpha: float) -> tuple[float, float]:
    """One-sided ``1 - alpha`` confidence bounds ``(low, high)`` of the exceedance probability
    from the observed ``t = (limit - m) / s`` of ``n`` values (inverting the pivot)."""
    if n < 2 or not math.isfinite(t):
        return 0.0, 1.0
    if family == "gumbel":
        m, s = _gumbel_moments(n)
        c_lo, c_hi = np.quantile(m + t * s, [alpha, 1.0 - alpha])
        return (float(-np.expm1(-np.exp(-c_hi))), float(-np.expm1(-np.exp(-c_lo))))
    rn = math.sqrt(n)

    def ncp(beta: float) -> float:
        f = lambda lam: sps.nct.cdf(rn * t, n - 1, lam) - beta  # noqa: E731
        lo, hi = rn * t - 10.0 - abs(rn * t), rn * t + 10.0 + abs(rn * t)
        while f(lo) < 0:
            lo -= 10.0 + abs(lo)
        while f(hi) > 0:
            hi += 10.0 + abs(hi)
        return float(optimize.brentq(f, lo, hi, xtol=1e-10))

    return float(sps.norm.sf(ncp(alpha) / rn)), float(sps.norm.sf(ncp(1.0 - alpha) / rn))


def point_exceedance(family: str, t: float) -> float:
    """Exceedance probability of the fitted family (moment fit) at ``t = (limit - m) / s``."""
    if family == "gumbel":
        scale = math.sqrt(6.0) / math.pi
        z = (t + _EULER * scale) / scale
        return float(-np.expm1(-np.exp(-z)))
    return float(sps.norm.sf(t))


# ---------------------------------------------------------------- distribution checks
def gringorten_quantiles(n: int) -> np.ndarray:
    """Standard Gumbel quantiles at the Gringorten plotting positions (i - 0.44) / (n + 0.12)."""
    pp = (np.arange(1, n + 1) - 0.44) / (n + 0.12)
    return -np.log(-np.log(pp))


@lru_cache(maxsize=512)
def _ppcc_null(n: int) -> np.ndarray:
    """Sorted null sample of the Gumbel probability-plot correlation at sample size n."""
    rng = np.random.default_rng([1975, n])
    x = np.sort(rng.gumbel(size=(PPCC_DRAWS, n)), axis=1)
    return np.sort(_rows_corr(x, gringorten_quantiles(n)))


def _rows_corr(x: np.ndarray, q: np.ndarray) -> np.ndarray:
    xc = x - x.mean(axis=-1, keepdims=True)
    qc = q - q.mean()
    return (xc @ qc) / np.sqrt((xc**2).sum(-1) * (qc**2).sum())


def distribution_check(y: np.ndarray, family: str) -> float:
    """p-value of the check of ``family`` on ``y`` (already on the family's upper-tail scale):
    Shapiro-Wilk (1965) for normal/lognormal, the Gumbel probability-plot correlation test
    (Filliben 1975; Gringorten positions, Monte Carlo null) for Gumbel. NaN for n < 3."""
    y = np.asarray(y, dtype=float)
    if y.size < 3 or not np.ptp(y) > 0:
        return float("nan")
    if family == "gumbel":
        r = float(_rows_corr(np.sort(y)[None, :], gringorten_quantiles(y.size))[0])
        null = _ppcc_null(y.size)
        return float((np.searchsorted(null, r, side="right") + 1) / (null.size + 1))
    return float(sps.shapiro(y).pvalue)


def parametric_assessment(values: np.ndarray, limit: float, kind: str, family: str,
                          allowed_share: float, alpha: float) -> dict:
    """The parametric verdict inputs of one criterion at one look.

    Returns ``why`` (non-empty: the family cannot be used, e.g. too few values, no spread,
    non-positive values for lognormal), ``t``, ``k_high`` (acceptable when t >= k_high),
    ``k_low`` (not acceptable when t < k_low), the tolerance bound on the value scale,
    ``p_fit`` and its one-sided ``1 - alpha`` bounds ``p_low``, ``p_high``, ``check_p``.
    """
    y, lim, why = upper_tail(values, limit, kind, family)
    n = int(y.size)
    nan = float("nan")
    out = dict(why=why, t=nan, k_high=nan, k_low=nan, tolerance_bound=nan, p_fit=nan,
               p_low=nan, p_high=nan, check_p=nan)
    if why:
        return out
    if n < 3 or not np.ptp(y) > 0:
        out["why"] = "fewer than 3 values" if n < 3 else "no spread"
        return out
    m, s = float(y.mean()), float(y.std(ddof=1))
    t = (lim - m) / s
    k_high = tolerance_factor(family, n, allowed_share, alpha)
    k_low = tolerance_factor(family, n, allowed_share, 1.0 - alpha)
    bound = m + k_high * s
    if kind == "min":
        bound = -bound
    if family == "lognormal":
        bound = math.exp(bound)
    p_low, p_high = exceedance_bounds(family, n, t, alpha)
    out.update(t=t, k_high=k_high, k_low=k_low, tolerance_bound=bound,
               p_fit=point_exceedance(family, t), p_low=p_low, p_high=p_high,
               check_p=distribution_check(y, family))
    return out
