"""Verdicts that may be looked at as realisations come in (docs/report.md, "Sequential verdicts").

- binomial: a one-sided confidence sequence for the violating share from Robbins' mixture
  martingale (Robbins 1970; Howard, Ramdas, McAuliffe & Sekhon 2021, "Time-uniform,
  nonparametric, nonasymptotic confidence sequences", Sec. 3): the likelihood ratio of the
  realisations against the allowed share ``a``, mixed over a prior on the alternative side
  (uniform, and for "below" half of it at a share of zero), is a non-negative supermartingale
  under every share on the null side, so by Ville's inequality it ever reaches ``1 / alpha``
  with probability at most ``alpha``;
- parametric: the tolerance-bound rule at the looks of :func:`look_schedule`, with the error
  ``alpha`` spent over the looks by the Pocock-type spending function
  ``alpha ln(1 + (e - 1) t)``, ``t = n / max`` (Lan & DeMets 1983), each look's increment used
  as that look's error (Bonferroni: valid whatever the correlation between looks).

:func:`cell_decision` applies both to one (U, I, variant) cell and says where the cell stops.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import optimize, special

from ._ensemble import Criterion, criteria
from ._parametric import parametric_assessment
from ._settings import AssessmentSettings

ACCEPTABLE = "acceptable"
NOT_ACCEPTABLE = "not acceptable"
UNDECIDED = "undecided"
NO_DATA = "no data"
DECIDED = "decided"
MAXIMUM_REACHED = "maximum reached"
RUNNING = "running"


# ---------------------------------------------------------------- binomial confidence sequence
#: Share of the "below" mixture's mass on a violating share of exactly zero (the rest uniform on
#: [0, a]): a criterion that no realisation violates is the common case, and this mass lets it be
#: accepted at 68 clean realisations instead of 88 (the fixed-n rule needs 59, a = 5 %, 95 %),
#: for about 20 more once a violation has been seen (acceptable at 153, 194, 231 instead of 134,
#: 174, 210 with 1, 2, 3 violations). Any fixed mixture of supermartingales is one, so the choice
#: moves only when the sequence decides, never its error bound.
ZERO_SHARE_WEIGHT = 0.5


def log_mixture_below(k, n, share):
    """log of the mixture martingale for "the violating share is below ``share``": the
    likelihood of k violations in n under a share q over that under ``share``, mixed over q with
    mass :data:`ZERO_SHARE_WEIGHT` at q = 0 and the rest uniform on [0, share] (Robbins'
    mixture). A supermartingale (mean <= 1) under every true share >= ``share``. Arrays
    broadcast; n = 0 gives 0."""
    k, n, share = np.asarray(k, float), np.asarray(n, float), np.asarray(share, float)
    a, b = k + 1.0, n - k + 1.0
    with np.errstate(divide="ignore"):
        log_int = special.betaln(a, b) + np.log(special.betainc(a, b, share)) - np.log(share)
        log_uniform = log_int - _log_lik(k, n, share)
        # q = 0: likelihood ratio (1 - share)^-n with no violation, 0 after one
        log_zero = np.where(k == 0, -n * np.log1p(-share), -np.inf)
    w = ZERO_SHARE_WEIGHT
    return np.logaddexp(math.log(w) + log_zero, math.log1p(-w) + log_uniform)


def log_mixture_above(k, n, share):
    """The same for "the violating share is above ``share``" (q uniform on [share, 1]); a
    supermartingale under every true share <= ``share``."""
    k, n, share = np.asarray(k, float), np.asarray(n, float), np.asarray(share, float)
    a, b = k + 1.0, n - k + 1.0
    with np.errstate(divide="ignore"):
        log_int = (special.betaln(a, b) + np.log(special.betainc(b, a, 1.0 - share))
                   - np.log1p(-share))
    return log_int - _log_lik(k, n, share)


def _log_lik(k, n, p):
    return k * np.log(p) + (n - k) * np.log1p(-p)


def sequence_bounds(k: int, n: int, alpha: float) -> tuple[float, float]:
    """One-sided ``1 - alpha`` confidence-sequence bounds ``(low, high)`` of the violating share
    from k violations in n: ``high`` the smallest share the "below" mixture rejects, ``low`` the
    largest share the "above" mixture rejects (each by bisection; (0, 1) for n = 0)."""
    if n == 0:
        return 0.0, 1.0
    c = math.log(1.0 / alpha)
    eps = 1e-12
    hi = 1.0
    if log_mixture_below(k, n, 1.0 - eps) >= c:
        hi = optimize.brentq(lambda p: float(log_mixture_below(k, n, p)) - c, eps, 1.0 - eps,
                             xtol=1e-12)
    lo = 0.0
    if log_mixture_above(k, n, eps) >= c:
        lo = optimize.brentq(lambda p: float(log_mixture_above(k, n, p)) - c, eps, 1.0 - eps,
                             xtol=1e-12)
    return float(lo), float(hi)


def sequential_binomial_verdict(k: int, n: int, allowed_share: float, alpha: float) -> str:
    """Verdict from the confidence sequence: acceptable when the "below" mixture at
    ``allowed_share`` has reached ``1 / alpha``, not acceptable when the "above" one has."""
    if n == 0:
        return NO_DATA
    c = math.log(1.0 / alpha)
    if log_mixture_below(k, n, allowed_share) >= c:
        return ACCEPTABLE
    if log_mixture_above(k, n, allowed_share) >= c:
        return NOT_ACCEPTABLE
    return UNDECIDED


# ---------------------------------------------------------------- looks and spending
def look_schedule(min_realisations: int, max_realisations: int) -> tuple[int, ...]:
    """Realisation counts at which a sequential cell is looked at: every ``min_realisations``
    (min, 2 min, ...) and ``max_realisations`` last; ``(max,)`` when min >= max."""
    lo, hi = int(min_realisations), int(max_realisations)
    if lo < 1 or hi < 1:
        raise ValueError(f"expected min and max realisations >= 1, got {lo}, {hi}")
    if lo >= hi:
        return (hi,)
    return (*range(lo, hi, lo), hi)


def spending(t: float, alpha: float) -> float:
    """Pocock-type spending function ``alpha ln(1 + (e - 1) t)`` (Lan & DeMets 1983)."""
    return alpha * math.log1p((math.e - 1.0) * min(max(t, 0.0), 1.0))


def look_alphas(looks: Sequence[int], alpha: float) -> tuple[float, ...]:
    """Error spent at each look: increments of :func:`spending` at ``t = n / looks[-1]``;
    they add up to ``alpha``."""
    total = looks[-1]
    spent = [spending(n / total, alpha) for n in looks]
    return tuple(b - a for a, b in zip([0.0, *spent[:-1]], spent, strict=True))


# ---------------------------------------------------------------- one criterion at one look
def criterion_row(values: np.ndarray, crit: Criterion, settings: AssessmentSettings,
                  alpha_binomial: float, alpha_parametric: float, sequential: bool,
                  bounds: bool = True) -> dict:
    """Verdict and bounds of one criterion on ``values`` (one pantograph, one prefix).

    ``sequential`` picks the confidence sequence for the binomial rule (else the fixed-n
    one-sided Clopper-Pearson rule); ``alpha_parametric`` is the error of the tolerance rule at
    this look. Keys: see :data:`ROW_KEYS`. ``bounds=False`` leaves the confidence(-sequence)
    bounds of the shares NaN (the verdict is the same; the validity study uses it for speed).
    """
    from ._verdict import verdict as fixed_verdict

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n, k = int(v.size), int(np.count_nonzero(crit.violated(v)))
    a = settings.verdict_allowed_share
    nan = float("nan")
    if sequential:
        low, high = sequence_bounds(k, n, alpha_binomial) if bounds else (nan, nan)
        b_verdict = sequential_binomial_verdict(k, n, a, alpha_binomial)
    else:
        fv = fixed_verdict(k, n, a, 1.0 - alpha_binomial)
        low, high, b_verdict = fv["low"], fv["high"], fv["verdict"]
    row = dict(statistic=crit.statistic, limit=crit.limit, n=n, n_exceed=k,
               share=k / n if n else float("nan"), share_low=low, share_high=high,
               alpha_binomial=alpha_binomial, verdict=b_verdict, verdict_method="binomial",
               family="", fallback="", alpha_parametric=float("nan"))
    family = settings.family_for(crit.statistic)
    parametric = settings.method_for(crit.statistic) == "parametric"
    par = None
    if family and (bounds or parametric):  # the binomial rule needs the fit only for the report
        par = parametric_assessment(v, crit.limit, crit.kind, family, a, alpha_parametric,
                                    bounds=bounds)
        row.update(family=family, alpha_parametric=alpha_parametric,
                   **{key: par[key] for key in PARAMETRIC_KEYS})
    else:
        row.update({key: float("nan") for key in PARAMETRIC_KEYS})
    if not parametric or n == 0:
        return row
    if par is None:
        row["fallback"] = "no family for this statistic"
    elif par["why"]:
        row["fallback"] = par["why"]
    elif par["check_p"] < settings.distribution_check_level:
        row["fallback"] = f"{family} rejected by the distribution check (p = {par['check_p']:.3g})"
    else:
        row["verdict_method"] = "parametric"
        row["verdict"] = (ACCEPTABLE if par["t"] >= par["k_high"]
                          else NOT_ACCEPTABLE if par["t"] < par["k_low"] else UNDECIDED)
    return row


PARAMETRIC_KEYS = ("t", "k_high", "k_low", "tolerance_bound", "p_fit", "p_low", "p_high",
                   "check_p")
#: Keys of every row of :class:`CellDecision` (``pantograph`` first).
ROW_KEYS = ("pantograph", "statistic", "limit", "n", "n_exceed", "share", "share_low",
            "share_high", "alpha_binomial", "verdict", "verdict_method", "family", "fallback",
            "alpha_parametric", *PARAMETRIC_KEYS)


# ---------------------------------------------------------------- one cell
@dataclass(frozen=True)
class CellDecision:
    """Where a sequential cell stands.

    n_used : realisations the verdict uses (the prefix 0..n_used-1).
    stop_reason : ``"decided"`` (every criterion of every pantograph decided at a look),
        ``"maximum reached"`` or ``"running"``.
    rows : one dict per (pantograph, criterion), keys :data:`ROW_KEYS`: verdict, verdict_method
        (``"binomial"`` or ``"parametric"``), fallback (why a parametric criterion used the
        binomial rule), the binomial bounds ``share_low``/``share_high`` at ``alpha_binomial`` and
        the parametric ``tolerance_bound``, ``p_fit``, ``p_low``, ``p_high`` at
        ``alpha_parametric``.
    """

    n_used: int
    stop_reason: str
    rows: tuple[dict, ...]

    @property
    def decided(self) -> bool:
        """True once the cell needs no more realisations."""
        return self.stop_reason != RUNNING


def prefix_rows(job_statistics: Sequence[Sequence[dict]], n: int, settings: AssessmentSettings,
                alpha_parametric: float, sequential: bool = True, bounds: bool = True
                ) -> tuple[dict, ...]:
    """Rows of :class:`CellDecision` from realisations 0..n-1 (``bounds``: see
    :func:`criterion_row`)."""
    alpha = 1.0 - settings.verdict_confidence_level
    n_p = max((len(s) for s in job_statistics[:n]), default=0)
    rows = []
    for p in range(n_p):
        for crit in criteria(settings):
            values = [_value(s[p], crit.statistic, settings) for s in job_statistics[:n]
                      if p < len(s)]
            row = criterion_row(np.array(values), crit, settings, alpha, alpha_parametric,
                                sequential, bounds)
            rows.append({"pantograph": p, **row})
    return tuple(rows)


def _value(stats: dict, statistic: str, settings: AssessmentSettings) -> float:
    """``stats[statistic]``; the head uplift from ``settings.head_uplift_reference`` where the
    statistics carry it (as :func:`pantowind.assessment.run_statistics` stores them)."""
    if statistic == "max_head_uplift_m":
        key = f"max_head_uplift_{settings.head_uplift_reference}_m"
        if key in stats:
            return float(stats[key])
    return float(stats[statistic])


def _all_decided(rows: Sequence[dict]) -> bool:
    return bool(rows) and all(r["verdict"] in (ACCEPTABLE, NOT_ACCEPTABLE) for r in rows)


def cell_decision(job_statistics: Sequence[Sequence[dict]], settings: AssessmentSettings, *,
                  min_realisations: int, max_realisations: int) -> CellDecision:
    """Walk the looks of :func:`look_schedule` up to ``len(job_statistics)`` and stop at the first
    where every criterion of every pantograph is decided.

    ``job_statistics[r]`` are the statistics of realisation r (one dict per pantograph, as
    :func:`pantowind.assessment.run_statistics` returns) for the contiguous prefix of done
    realisations of one cell; the head uplift is read from ``settings.head_uplift_reference``
    where the dicts carry it (``max_head_uplift_<reference>_m``), as the report does. The look
    at n uses realisations 0..n-1 only. Without a decided look: ``"maximum reached"`` with
    n_used = max once ``len >= max``, else ``"running"`` with
    n_used = len (rows provisional, at the error of the last look passed). Pure: the same input
    gives the same output.
    """
    looks = look_schedule(min_realisations, max_realisations)
    alphas = look_alphas(looks, 1.0 - settings.verdict_confidence_level)
    have = len(job_statistics)
    passed = [(n, a) for n, a in zip(looks, alphas, strict=True) if n <= have]
    for n, a in passed:  # the verdicts do not need the bounds: those only at the end
        if _all_decided(prefix_rows(job_statistics, n, settings, a, bounds=False)):
            return CellDecision(n, DECIDED, prefix_rows(job_statistics, n, settings, a))
    if have >= looks[-1]:
        return CellDecision(looks[-1], MAXIMUM_REACHED,
                            prefix_rows(job_statistics, looks[-1], settings, alphas[-1]))
    alpha = passed[-1][1] if passed else alphas[0]
    return CellDecision(have, RUNNING, prefix_rows(job_statistics, have, settings, alpha))
