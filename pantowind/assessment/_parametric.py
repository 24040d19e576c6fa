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

The distribution check is the probability-plot correlation test (Filliben 1975) on the family's
scale, with its null distribution from a seeded Monte Carlo sample.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy import optimize, special
from scipy import stats as sps

from ._settings import FAMILIES

#: Families the parametric verdict can fit.
#: Monte Carlo sample size for the Gumbel pivot and the probability-plot correlation null.
GUMBEL_DRAWS = 100_000
PPCC_DRAWS = 20_000
_EULER = 0.5772156649015329
#: Exceedance bounds are searched for z = Phi^-1(1 - p) in [-Z_MAX, Z_MAX] (p within 1e-23 of
#: 0 or 1 is reported as that end).
Z_MAX = 10.0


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
    x = rn * t

    def cdf(lam: float) -> float:
        v = float(sps.nct.cdf(x, n - 1, lam))
        return v if math.isfinite(v) else (1.0 if x > lam else 0.0)  # far tails: 0 or 1

    def z_at(beta: float) -> float:
        """z with cdf(sqrt(n) z) = beta, clamped to [-Z_MAX, Z_MAX] (cdf falls with z)."""
        lo, hi = -Z_MAX, Z_MAX
        if cdf(rn * lo) <= beta:
            return lo
        if cdf(rn * hi) >= beta:
            return hi
        return float(optimize.brentq(lambda z: cdf(rn * z) - beta, lo, hi, xtol=1e-10))

    return float(sps.norm.sf(z_at(alpha))), float(sps.norm.sf(z_at(1.0 - alpha)))


def point_exceedance(family: str, t: float) -> float:
    """Exceedance probability of the fitted family (moment fit) at ``t = (limit - m) / s``."""
    if family == "gumbel":
        scale = math.sqrt(6.0) / math.pi
        z = (t + _EULER * scale) / scale
        return float(-np.expm1(-np.exp(-z)))
    return float(special.ndtr(-t))


# ---------------------------------------------------------------- distribution checks
def filliben_positions(n: int) -> np.ndarray:
    """Filliben's (1975) estimates of the uniform order-statistic medians of a sample of n."""
    v = np.empty(n)
    v[-1] = 0.5 ** (1.0 / n)
    v[0] = 1.0 - v[-1]
    v[1:-1] = (np.arange(2, n) - 0.3175) / (n + 0.365)
    return v


def plot_quantiles(family: str, n: int) -> np.ndarray:
    """The family's standard quantiles at :func:`filliben_positions` (its probability plot)."""
    u = filliben_positions(n)
    return -np.log(-np.log(u)) if family == "gumbel" else sps.norm.ppf(u)


def ppcc(y: np.ndarray, family: str) -> np.ndarray:
    """Probability-plot correlation coefficient of each row of ``y`` (reps, n) with the family's
    quantiles (the ``r`` of ``scipy.stats.probplot``)."""
    x = np.sort(np.asarray(y, dtype=float), axis=-1)
    q = plot_quantiles(family, x.shape[-1])
    xc = x - x.mean(axis=-1, keepdims=True)
    qc = q - q.mean()
    with np.errstate(invalid="ignore", divide="ignore"):
        return (xc @ qc) / np.sqrt((xc**2).sum(-1) * (qc**2).sum())


@lru_cache(maxsize=1024)
def _ppcc_null(family: str, n: int) -> np.ndarray:
    """Sorted null sample (PPCC_DRAWS) of the correlation at sample size n (seeded by n)."""
    rng = np.random.default_rng([1975, n, FAMILIES.index(family)])
    x = rng.gumbel(size=(PPCC_DRAWS, n)) if family == "gumbel" else rng.standard_normal(
        (PPCC_DRAWS, n))
    return np.sort(ppcc(x, family))


def distribution_check(y: np.ndarray, family: str) -> np.ndarray | float:
    """p-value of the probability-plot correlation test of ``family`` (Filliben 1975; normal and
    lognormal: the normal plot on the family's scale; Gumbel: the Gumbel plot) on each row of
    ``y`` (already on the family's upper-tail scale), the null distribution by a seeded Monte
    Carlo sample. A 1-d ``y`` gives a float; NaN for n < 3 or no spread."""
    y = np.asarray(y, dtype=float)
    one = y.ndim == 1
    y = np.atleast_2d(y)
    n = y.shape[1]
    if n < 3:
        out = np.full(y.shape[0], np.nan)
    else:
        fam = "gumbel" if family == "gumbel" else "normal"
        r = ppcc(y, fam)
        null = _ppcc_null(fam, n)
        out = (np.searchsorted(null, r, side="right") + 1.0) / (null.size + 1.0)
        out[~(np.ptp(y, axis=1) > 0)] = np.nan
    return float(out[0]) if one else out


def _prepare(values: np.ndarray, limit: float, kind: str, family: str, allowed_share: float,
             alpha: float) -> dict:
    """Vectorised core over the rows of ``values`` (reps, n): ``usable`` (the family applies,
    n >= 3, spread), ``m``, ``s``, ``t``, the k factors, ``check_p``."""
    v = np.atleast_2d(np.asarray(values, dtype=float))
    n = v.shape[1]
    if family == "lognormal":
        positive = np.all(v > 0, axis=1) & (limit > 0)
        with np.errstate(invalid="ignore", divide="ignore"):
            y, lim = np.log(np.where(v > 0, v, np.nan)), math.log(limit) if limit > 0 else np.nan
    else:
        positive = np.ones(v.shape[0], bool)
        y, lim = v, float(limit)
    if kind == "min":
        y, lim = -y, -lim
    m = y.mean(axis=1)
    s = y.std(axis=1, ddof=1) if n > 1 else np.zeros(v.shape[0])
    usable = positive & (n >= 3) & (s > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(usable, (lim - m) / np.where(s > 0, s, 1.0), np.nan)
    return dict(y=y, m=m, s=s, t=t, usable=usable, positive=positive, n=n,
                k_high=tolerance_factor(family, n, allowed_share, alpha),
                k_low=tolerance_factor(family, n, allowed_share, 1.0 - alpha),
                check_p=distribution_check(np.where(usable[:, None], y, 0.0), family))


def parametric_verdicts(values: np.ndarray, limit: float, kind: str, family: str,
                        allowed_share: float, alpha: float, check_level: float
                        ) -> tuple[np.ndarray, dict]:
    """Parametric verdict codes of each row of ``values`` (reps, n): 1 acceptable
    (``t >= k_high``), -1 not acceptable (``t < k_low``), 0 undecided, 2 where the family cannot
    be used or its check rejects (p < check_level: the binomial rule decides). Also returns the
    core quantities (``t``, ``k_high``, ``k_low``, ``check_p``, ...)."""
    c = _prepare(values, limit, kind, family, allowed_share, alpha)
    code = np.where(c["t"] >= c["k_high"], 1, np.where(c["t"] < c["k_low"], -1, 0))
    code[~c["usable"] | ~(c["check_p"] >= check_level)] = 2
    return code, c


def parametric_assessment(values: np.ndarray, limit: float, kind: str, family: str,
                          allowed_share: float, alpha: float, bounds: bool = True) -> dict:
    """The parametric verdict inputs of one criterion at one look (1-d ``values``).

    Returns ``why`` (non-empty: the family cannot be used: fewer than 3 values, no spread,
    non-positive values for lognormal), ``t``, ``k_high`` (acceptable when t >= k_high),
    ``k_low`` (not acceptable when t < k_low), the tolerance bound on the value scale,
    ``p_fit`` and its one-sided ``1 - alpha`` bounds ``p_low``, ``p_high`` (NaN with
    ``bounds=False``), ``check_p``.
    """
    v = np.asarray(values, dtype=float)
    nan = float("nan")
    out = dict(why="", t=nan, k_high=nan, k_low=nan, tolerance_bound=nan, p_fit=nan,
               p_low=nan, p_high=nan, check_p=nan)
    if v.size < 3:
        out["why"] = "fewer than 3 values"
        return out
    c = _prepare(v[None, :], limit, kind, family, allowed_share, alpha)
    if not c["positive"][0]:
        out["why"] = "lognormal needs positive values and a positive limit"
        return out
    if not c["usable"][0]:
        out["why"] = "no spread"
        return out
    n, t, m, s = v.size, float(c["t"][0]), float(c["m"][0]), float(c["s"][0])
    bound = m + c["k_high"] * s
    if kind == "min":
        bound = -bound
    if family == "lognormal":
        bound = math.exp(bound)
    p_low, p_high = exceedance_bounds(family, n, t, alpha) if bounds else (nan, nan)
    out.update(t=t, k_high=c["k_high"], k_low=c["k_low"], tolerance_bound=bound,
               p_fit=point_exceedance(family, t), p_low=p_low, p_high=p_high,
               check_p=float(c["check_p"][0]))
    return out
