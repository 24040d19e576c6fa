"""Validity of the verdict rules on synthetic outcome streams (docs/report.md, "Validity of the
verdict rules"): the share of wrong verdicts and the realisations used, for the sequential rules
and for "peeking" at the fixed-n rules at the same looks.

Every replication is one cell with one criterion. A verdict is wrong when it is "acceptable" while
the true exceedance probability p is above the allowed share a, or "not acceptable" while p <= a.
At p = a the share of "acceptable" verdicts is also reported: it is the limit of the error of
"acceptable" as p comes down to a. The verdicts come from
:func:`pantowind.assessment._sequential.criterion_row`, the function :func:`cell_decision` uses.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy import stats as sps

from ._ensemble import Criterion
from ._parametric import parametric_verdicts
from ._sequential import (
    ACCEPTABLE,
    NOT_ACCEPTABLE,
    UNDECIDED,
    criterion_row,
    look_alphas,
    look_schedule,
    sequential_binomial_verdict,
)
from ._settings import AssessmentSettings

#: Rules of the study: the sequential rule; the fixed-n rule applied at every look ("peeking");
#: the fixed-n rule at the maximum only.
RULES = ("sequential", "peeking", "fixed at max")


@dataclass(frozen=True)
class StudyResult:
    """Per replication: the verdict and the realisations it used."""

    verdicts: np.ndarray  # (reps,) str
    n_used: np.ndarray  # (reps,) int
    p_true: float
    allowed_share: float

    @property
    def wrong(self) -> np.ndarray:
        a, p = self.allowed_share, self.p_true
        return ((self.verdicts == ACCEPTABLE) & (p > a)) | (
            (self.verdicts == NOT_ACCEPTABLE) & (p <= a))

    def summary(self) -> dict:
        n = self.n_used
        return dict(wrong=float(self.wrong.mean()),
                    acceptable=float((self.verdicts == ACCEPTABLE).mean()),
                    not_acceptable=float((self.verdicts == NOT_ACCEPTABLE).mean()),
                    mean_n=float(n.mean()),
                    p95_n=float(np.percentile(n, 95)),
                    decided=float(np.isin(self.verdicts, (ACCEPTABLE, NOT_ACCEPTABLE)).mean()))


def bernoulli_study(p: float, reps: int, rule: str, settings: AssessmentSettings,
                    min_realisations: int = 10, max_realisations: int = 200,
                    seed: int = 0) -> StudyResult:
    """The binomial rule on ``reps`` Bernoulli(p) violation streams."""
    rng = np.random.default_rng(seed)
    x = rng.random((reps, max_realisations)) < p
    k = np.cumsum(x, axis=1)
    looks, alphas = _looks(rule, settings, min_realisations, max_realisations)
    a = settings.verdict_allowed_share
    alpha_b = 1.0 - settings.verdict_confidence_level
    crit = Criterion("violation", 0.5, "max", "violation")
    table: dict[tuple[int, int], str] = {}

    def decide(kk: int, n: int, alpha: float) -> str:
        if (kk, n) not in table:
            if rule == "sequential":  # the confidence sequence holds at every n at once
                table[kk, n] = str(sequential_binomial_verdict(kk, n, a, alpha_b))
            else:  # the fixed-n rule, through the same function as the report
                values = np.r_[np.ones(kk), np.zeros(n - kk)]
                table[kk, n] = criterion_row(values, crit, settings, alpha, alpha, False,
                                             bounds=False)["verdict"]
        return table[kk, n]

    return _walk(lambda r, n, alpha: decide(int(k[r, n - 1]), n, alpha), reps, looks, alphas,
                 p, a)


def parametric_study(distribution: str, p: float, reps: int, rule: str,
                     settings: AssessmentSettings, min_realisations: int = 10,
                     max_realisations: int = 200, seed: int = 0,
                     family: str | None = None) -> StudyResult:
    """The parametric rule with ``family`` (default: ``distribution``) on ``reps`` streams from
    ``distribution`` ("normal", "lognormal", "gumbel"), with the limit at the distribution's
    ``1 - p`` quantile."""
    rng = np.random.default_rng([seed, ("normal", "lognormal", "gumbel").index(distribution)])
    dist = {"normal": sps.norm(200.0, 10.0), "lognormal": sps.lognorm(0.3, scale=200.0),
            "gumbel": sps.gumbel_r(200.0, 10.0)}[distribution]
    x = dist.rvs(size=(reps, max_realisations), random_state=rng)
    limit = float(dist.isf(p))
    crit = Criterion("stat_max_N", limit, "max", "statistical maximum")
    settings = replace(settings, verdict_method="parametric",
                       parametric_families=(("stat_max_N", family or distribution),))
    looks, alphas = _looks(rule, settings, min_realisations, max_realisations)
    alpha_b = 1.0 - settings.verdict_confidence_level
    seq = rule == "sequential"

    fam = settings.family_for(crit.statistic)
    binomial = replace(settings, verdict_method="binomial")
    fallback: dict[tuple[int, int], str] = {}

    def binomial_verdict(k: int, n: int) -> str:
        """What criterion_row gives where the check rejects: the binomial rule on k of n."""
        if (k, n) not in fallback:
            values = np.r_[np.full(k, limit + 1.0), np.full(n - k, limit - 1.0)]
            fallback[k, n] = criterion_row(values, crit, binomial, alpha_b, alpha_b, seq,
                                           bounds=False)["verdict"]
        return fallback[k, n]

    def decide(rows: np.ndarray, n: int, alpha: float) -> np.ndarray:
        code, _ = parametric_verdicts(x[rows, :n], limit, crit.kind, fam,
                                      settings.verdict_allowed_share, alpha,
                                      settings.distribution_check_level)
        out = np.array([_CODES.get(c, "") for c in code], dtype=object)
        for j in np.flatnonzero(code == 2):  # fallback to the binomial rule, as in the report
            out[j] = binomial_verdict(int(np.count_nonzero(x[rows[j], :n] > limit)), n)
        return out

    return _walk_rows(decide, reps, looks, alphas, p, settings.verdict_allowed_share)


_CODES = {1: ACCEPTABLE, -1: NOT_ACCEPTABLE, 0: UNDECIDED}


def _walk_rows(decide, reps: int, looks, alphas, p: float, a: float) -> StudyResult:
    verdicts = np.empty(reps, dtype=object)
    n_used = np.full(reps, looks[-1])
    active = np.arange(reps)
    for n, alpha in zip(looks, alphas, strict=True):
        v = decide(active, n, alpha)
        verdicts[active] = v
        done = np.isin(v.astype(str), (ACCEPTABLE, NOT_ACCEPTABLE))
        n_used[active[done]] = n
        active = active[~done]
        if active.size == 0:
            break
    return StudyResult(verdicts.astype(str), n_used, p, a)


def _looks(rule: str, settings: AssessmentSettings, lo: int, hi: int
           ) -> tuple[tuple[int, ...], tuple[float, ...]]:
    alpha = 1.0 - settings.verdict_confidence_level
    if rule == "fixed at max":
        return (hi,), (alpha,)
    looks = look_schedule(lo, hi)
    if rule == "peeking":
        return looks, (alpha,) * len(looks)
    if rule == "sequential":
        return looks, look_alphas(looks, alpha)
    raise ValueError(f"unknown rule {rule!r}, expected one of {RULES}")


def _walk(decide, reps: int, looks, alphas, p: float, a: float) -> StudyResult:
    verdicts = np.empty(reps, dtype=object)
    n_used = np.full(reps, looks[-1])
    active = np.arange(reps)
    for n, alpha in zip(looks, alphas, strict=True):
        still = []
        for r in active:
            v = decide(r, n, alpha)
            verdicts[r] = v
            if v in (ACCEPTABLE, NOT_ACCEPTABLE):
                n_used[r] = n
            else:
                still.append(r)
        active = np.array(still, dtype=int)
        if active.size == 0:
            break
    return StudyResult(verdicts.astype(str), n_used, p, a)
