"""Shape of the per-run statistics of one real cell of many realisations, and the coverage of the
parametric verdict's tolerance bound on it (docs/report.md, "Family per statistic").

Input: the per-job CSV of a campaign (``pantowind report DIR --csv FILE``) or a store directory,
one cell (U, I, variant, pantograph). Output (markdown on stdout, a Q-Q figure as PNG):

1. **Shape**, per statistic: n, mean, sd, bias-corrected skewness G1 with its standard error under
   normality, Shapiro-Wilk p on the value and the log scale, and the p of the distribution check
   the verdict uses (``parametric_assessment(...)["check_p"]``: the probability-plot correlation
   test) under each family.
2. **Coverage** of the one-sided (1 - a content, 1 - alpha confidence) upper tolerance bound
   (lower for a "min" criterion), ``tolerance_bound`` of ``parametric_assessment`` (the code the
   verdict uses), under each family, at n = 10, 20, 40: the share of subsamples whose bound is on
   the safe side of the cell's 1 - a (a for "min") quantile. Two ways to draw the subsamples:

   - ``finite``: without replacement from the cell's realisations, against their quantile
     (Hyndman-Fan type 8), and against the ends of its 90 % order-statistic confidence interval
     (the quantile's own uncertainty);
   - ``smoothed``: independent draws from a Gaussian-kernel smoothing of the cell's realisations
     (Silverman's bandwidth, shrunk to keep the sample variance), against that population's exact
     quantile: no finite-population effect (the subsamples of ``finite`` share realisations with
     each other and with the quantile estimate, and a mean of n of N varies by sqrt(1 - n/N)
     less).

   Also "as used": only the subsamples whose distribution check passes at
   ``distribution_check_level`` (a rejected cell falls back to the binomial rule), and the pass
   rate. The uncertainty of a coverage is dominated by that of the reference quantile (a cell of
   200 from a population where the bound covers at exactly 1 - alpha gives 0.95 +- 0.02 to 0.04,
   ``--synthetic``): each scheme's coverage is also given with the reference at the ends of the
   quantile's 90 % interval (``smoothed``: shifted by the same amounts). Verdict per (statistic,
   family, n): ``below`` when, for both schemes, even the coverage at the favourable end is more
   than 2 Monte Carlo standard errors below 1 - alpha; ``meets`` when for neither it is (1 - alpha
   lies within the uncertainty, or below it); ``mixed`` otherwise.
3. **Skew-implied coverage** of the normal bound: its coverage on a three-parameter lognormal
   population with the cell's G1 (and the ends of G1's 90 % interval), a model-based reading with
   more power than the subsampling when the cell is small.
4. **Run length**: the skewness of the cell against that of the stored full-line cells of 10
   realisations (docs/data/case-study), compared like for like (the mean G1 of subsamples of 10).

``--synthetic`` instead measures the two coverage estimators where the answer is known: cells of
N draws from a normal (Gumbel) population, the normal (Gumbel) bound, true coverage 1 - alpha.

    .venv/bin/pantowind report runs/cc-shape-600m --csv shape-600m-jobs.csv --pdf /tmp/r.pdf
    nice .venv/bin/python benchmarks/study_shape_coverage.py --jobs shape-600m-jobs.csv
    nice .venv/bin/python benchmarks/study_shape_coverage.py --store runs/cc-shape-600m
    nice .venv/bin/python benchmarks/study_shape_coverage.py --synthetic
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import optimize, special
from scipy import stats as sps

from pantowind.assessment import FAMILIES, AssessmentSettings, parametric_assessment

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data" / "case-study"
FIGURE = ROOT / "docs" / "figures" / "report" / "shape-600m-qq.png"
#: Criterion statistics and the tail each criterion looks at.
CRITERIA = {"stat_max_N": "max", "stat_min_N": "min", "max_lateral_deviation_m": "max",
            "max_head_uplift_m": "max"}
#: Statistics shown for the shape (criteria first).
SHAPE = {**CRITERIA, "std_N": "max", "actual_max_N": "max", "actual_min_N": "min"}
SIZES = (10, 20, 40)
#: The tolerance bound and the check do not depend on the limit; any positive one will do (the
#: lognormal family needs a positive limit).
ANY_LIMIT = 1.0
#: Confidence of the order-statistic interval of the reference quantile.
QUANTILE_CI = 0.90


# ----------------------------------------------------------------------------- the bound, checked
def bounds_and_checks(subsamples: np.ndarray, kind: str, family: str,
                      settings: AssessmentSettings) -> tuple[np.ndarray, np.ndarray]:
    """The verdict's tolerance bound [unit of the statistic] and distribution-check p of each row
    of ``subsamples`` (reps, n); NaN where the family cannot be used on that row."""
    alpha = 1.0 - settings.verdict_confidence_level
    bound = np.full(len(subsamples), np.nan)
    check = np.full(len(subsamples), np.nan)
    for i, row in enumerate(subsamples):
        r = parametric_assessment(row, ANY_LIMIT, kind, family, settings.verdict_allowed_share,
                                  alpha, bounds=False)
        if not r["why"]:
            bound[i], check[i] = r["tolerance_bound"], r["check_p"]
    return bound, check


def reference_level(kind: str, settings: AssessmentSettings) -> float:
    """Probability level of the quantile the bound should cover: 1 - a ("max"), a ("min")."""
    a = settings.verdict_allowed_share
    return 1.0 - a if kind == "max" else a


def coverage(bound: np.ndarray, reference: float, kind: str,
             mask: np.ndarray | None = None) -> tuple[float, int]:
    """(share of the usable bounds on the safe side of ``reference``, their number)."""
    ok = np.isfinite(bound) if mask is None else np.isfinite(bound) & mask
    if not ok.any():
        return float("nan"), 0
    b = bound[ok]
    safe = b >= reference if kind == "max" else b <= reference
    return float(safe.mean()), int(ok.sum())


# ----------------------------------------------------------------------------- populations
def without_replacement(values: np.ndarray, n: int, reps: int,
                        rng: np.random.Generator) -> np.ndarray:
    """``reps`` uniformly random subsets of size ``n`` of ``values`` (reps, n)."""
    keys = rng.random((reps, values.size))
    if n >= values.size:
        return values[np.argsort(keys, axis=1)]
    return values[np.argpartition(keys, n, axis=1)[:, :n]]  # the n smallest keys: a uniform set


@dataclass(frozen=True)
class Smoothed:
    """A Gaussian-kernel smoothing of a sample, as a population: a mixture of normals of sd
    ``width`` at ``centres`` (Silverman's bandwidth, shrunk so that its variance is the sample's
    variance, ddof 1)."""

    centres: np.ndarray
    width: float

    @classmethod
    def of(cls, values: np.ndarray) -> Smoothed:
        x = np.asarray(values, dtype=float)
        sd = x.std(ddof=1)
        iqr = float(np.subtract(*np.percentile(x, [75, 25])))
        h = 0.9 * min(sd, iqr / 1.34 if iqr > 0 else sd) * x.size ** -0.2
        # variance of the mixture: c^2 (var0 + h^2) = sd^2
        c = sd / math.sqrt(x.var() + h * h)
        m = x.mean()
        return cls(centres=m + c * (x - m), width=c * h)

    def draw(self, n: int, reps: int, rng: np.random.Generator) -> np.ndarray:
        pick = rng.integers(self.centres.size, size=(reps, n))
        return self.centres[pick] + self.width * rng.standard_normal((reps, n))

    def cdf(self, y: float) -> float:
        return float(special.ndtr((y - self.centres) / self.width).mean())

    def quantile(self, p: float) -> float:
        lo = self.centres.min() - 10 * self.width
        hi = self.centres.max() + 10 * self.width
        return float(optimize.brentq(lambda y: self.cdf(y) - p, lo, hi, xtol=1e-12 * (hi - lo)))


def quantile_interval(values: np.ndarray, p: float, level: float = QUANTILE_CI
                      ) -> tuple[float, float]:
    """Distribution-free ``level`` confidence interval ``[x_(l), x_(u)]`` of the p-quantile from
    order statistics (1-based ranks l = binom.ppf((1-level)/2), u = binom.ppf((1+level)/2) + 1 of
    Binomial(N, p); coverage F(u-1) - F(l-1) >= level). Infinite ends where a rank leaves 1..N."""
    x = np.sort(np.asarray(values, dtype=float))
    lo_rank = int(sps.binom.ppf((1.0 - level) / 2.0, x.size, p))
    hi_rank = int(sps.binom.ppf((1.0 + level) / 2.0, x.size, p)) + 1
    lo = x[lo_rank - 1] if lo_rank >= 1 else -math.inf
    hi = x[hi_rank - 1] if hi_rank <= x.size else math.inf
    return float(lo), float(hi)


# ----------------------------------------------------------------------------- coverage study
@dataclass(frozen=True)
class Coverage:
    """Coverage of one (statistic, family, n); ``*_used``: only subsamples whose check passes."""

    finite: float
    finite_range: tuple[float, float]
    smoothed: float
    smoothed_range: tuple[float, float]
    n_finite: int
    n_smoothed: int
    pass_rate: float
    finite_used: float
    finite_used_range: tuple[float, float]
    smoothed_used: float
    smoothed_used_range: tuple[float, float]
    n_finite_used: int
    n_smoothed_used: int

    def verdict(self, nominal: float, used: bool = False) -> str:
        """:func:`coverage_verdict` of all subsamples, or of those that pass the check."""
        if used:
            return coverage_verdict(self.finite_used_range, self.smoothed_used_range,
                                    self.n_finite_used, self.n_smoothed_used, nominal)
        return coverage_verdict(self.finite_range, self.smoothed_range, self.n_finite,
                                self.n_smoothed, nominal)


def _range(bound: np.ndarray, ends: tuple[float, float], kind: str,
           mask: np.ndarray | None) -> tuple[float, float]:
    c = [coverage(bound, e, kind, mask)[0] for e in ends]
    return (min(c), max(c))


def cell_coverage(values: np.ndarray, kind: str, family: str, n: int, reps: int,
                  settings: AssessmentSettings, rng: np.random.Generator) -> Coverage:
    """Coverage of the family's tolerance bound at subsample size n on one cell (see module)."""
    p = reference_level(kind, settings)
    q = float(np.quantile(values, p, method="median_unbiased"))
    ends = quantile_interval(values, p)
    smooth = Smoothed.of(values)
    q_smooth = smooth.quantile(p)
    ends_smooth = tuple(q_smooth + (e - q) for e in ends)
    level = settings.distribution_check_level
    b_fin, p_fin = bounds_and_checks(without_replacement(values, n, reps, rng), kind, family,
                                     settings)
    b_sm, p_sm = bounds_and_checks(smooth.draw(n, reps, rng), kind, family, settings)
    used_fin, used_sm = p_fin >= level, p_sm >= level
    fin, n_fin = coverage(b_fin, q, kind)
    sm, n_sm = coverage(b_sm, q_smooth, kind)
    fin_u, n_fin_u = coverage(b_fin, q, kind, used_fin)
    sm_u, n_sm_u = coverage(b_sm, q_smooth, kind, used_sm)
    usable = np.isfinite(p_fin)
    return Coverage(
        finite=fin, finite_range=_range(b_fin, ends, kind, None), smoothed=sm,
        smoothed_range=_range(b_sm, ends_smooth, kind, None), n_finite=n_fin, n_smoothed=n_sm,
        pass_rate=float(used_fin[usable].mean()) if usable.any() else math.nan,
        finite_used=fin_u, finite_used_range=_range(b_fin, ends, kind, used_fin),
        smoothed_used=sm_u, smoothed_used_range=_range(b_sm, ends_smooth, kind, used_sm),
        n_finite_used=n_fin_u, n_smoothed_used=n_sm_u)


def _se(c: float, m: int) -> float:
    return math.sqrt(max(c * (1.0 - c), 1e-12) / m) if m > 0 else math.nan


def coverage_verdict(finite_range: tuple[float, float], smoothed_range: tuple[float, float],
                     n_finite: int, n_smoothed: int, nominal: float) -> str:
    """``below`` when the upper end of both ranges (coverage with the reference quantile at the
    favourable end of its confidence interval) is more than 2 Monte Carlo standard errors below
    ``nominal``; ``meets`` when neither is; ``mixed`` otherwise; ``n/a`` without usable bounds."""
    if not (n_finite and n_smoothed):
        return "n/a"
    below = [r[1] + 2 * _se(r[1], m) < nominal
             for r, m in ((finite_range, n_finite), (smoothed_range, n_smoothed))]
    return "below" if all(below) else ("mixed" if any(below) else "meets")


# ----------------------------------------------------------------------------- shape
def skewness_se(n: int) -> float:
    """Standard error of the bias-corrected sample skewness G1 of n normal values."""
    return math.sqrt(6.0 * n * (n - 1) / ((n - 2) * (n + 1) * (n + 3)))


def shape_row(values: np.ndarray, kind: str, settings: AssessmentSettings) -> dict:
    """n, mean, sd, G1 and its se, Shapiro-Wilk p (value and log scale), check p per family."""
    v = np.asarray(values, dtype=float)
    alpha = 1.0 - settings.verdict_confidence_level
    row = dict(n=v.size, mean=v.mean(), sd=v.std(ddof=1), g1=sps.skew(v, bias=False),
               g1_se=skewness_se(v.size), sw=sps.shapiro(v).pvalue,
               sw_log=sps.shapiro(np.log(v)).pvalue if np.all(v > 0) else math.nan)
    for fam in FAMILIES:
        r = parametric_assessment(v, ANY_LIMIT, kind, fam, settings.verdict_allowed_share, alpha,
                                  bounds=False)
        row[fam] = r["check_p"]
    return row


def _p(x: float) -> str:
    return "n/a" if not np.isfinite(x) else (f"{x:.3f}" if x >= 0.001 else f"{x:.1e}")


def print_shape(cell: pd.DataFrame, settings: AssessmentSettings) -> None:
    print("| statistic | n | mean | sd | G1 +- se | SW p | SW p (log) | "
          + " | ".join(f"check p {f}" for f in FAMILIES) + " |")
    print("|---|---|---|---|---|---|---|" + "---|" * len(FAMILIES))
    for stat, kind in SHAPE.items():
        r = shape_row(cell[stat].to_numpy(float), kind, settings)
        print(f"| {stat} | {r['n']} | {r['mean']:.4g} | {r['sd']:.3g} | "
              f"{r['g1']:+.2f} +- {r['g1_se']:.2f} | {_p(r['sw'])} | {_p(r['sw_log'])} | "
              + " | ".join(_p(r[f]) for f in FAMILIES) + " |")


def _cov(c: float, r: tuple[float, float]) -> str:
    return f"{c:.3f} [{r[0]:.2f}, {r[1]:.2f}]"


def print_coverage(cell: pd.DataFrame, settings: AssessmentSettings, reps: int,
                   seed: int) -> None:
    nominal = settings.verdict_confidence_level
    size = len(cell)
    for kind in ("max", "min"):
        p = reference_level(kind, settings)
        lo = int(sps.binom.ppf((1.0 - QUANTILE_CI) / 2.0, size, p))
        hi = int(sps.binom.ppf((1.0 + QUANTILE_CI) / 2.0, size, p)) + 1
        print(f"reference of a '{kind}' criterion: the {p:.0%} quantile of the {size} (type 8), "
              f"its {QUANTILE_CI:.0%} interval the order statistics {lo}..{hi}")
    print()
    print(f"| statistic | family | n | finite [q at its {QUANTILE_CI:.0%} CI ends] | "
          "smoothed [same] | verdict | check pass | as used: finite | as used: smoothed | "
          "verdict as used |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for si, (stat, kind) in enumerate(CRITERIA.items()):
        v = cell[stat].to_numpy(float)
        for fi, fam in enumerate(FAMILIES):
            for n in SIZES:
                rng = np.random.default_rng([seed, si, fi, n])
                c = cell_coverage(v, kind, fam, n, reps, settings, rng)
                print(f"| {stat} | {fam} | {n} | {_cov(c.finite, c.finite_range)} | "
                      f"{_cov(c.smoothed, c.smoothed_range)} | {c.verdict(nominal)} | "
                      f"{c.pass_rate:.2f} | {_cov(c.finite_used, c.finite_used_range)} | "
                      f"{_cov(c.smoothed_used, c.smoothed_used_range)} | "
                      f"{c.verdict(nominal, used=True)} |")


# ----------------------------------------------------------------------------- skew-implied
def lognormal_shape(skewness: float) -> float:
    """The sigma of the lognormal law whose skewness is ``|skewness|``:
    ``(exp(s^2) + 2) sqrt(exp(s^2) - 1) = |skewness|``."""
    g = abs(skewness)
    return float(optimize.brentq(
        lambda s: (math.exp(s * s) + 2.0) * math.sqrt(math.expm1(s * s)) - g, 1e-8, 3.0))


def skewed_draws(skewness: float, n: int, reps: int, rng: np.random.Generator,
                 p: float) -> tuple[np.ndarray, float]:
    """(reps, n) draws of a (mirrored for a negative skewness) lognormal law of the given
    skewness, and its exact p-quantile; normal for ``|skewness| < 1e-3``."""
    z = rng.standard_normal((reps, n))
    if abs(skewness) < 1e-3:
        return z, float(sps.norm.ppf(p))
    s = lognormal_shape(skewness)
    if skewness > 0:
        return np.exp(s * z), math.exp(s * sps.norm.ppf(p))
    return -np.exp(s * z), -math.exp(s * sps.norm.isf(p))


def implied_coverage(skewness: float, kind: str, n: int, reps: int,
                     settings: AssessmentSettings, rng: np.random.Generator) -> float:
    """Coverage of the normal bound on a population of the given skewness (a three-parameter
    lognormal law): what the cell's skewness alone implies for the normal rule."""
    draws, q = skewed_draws(skewness, n, reps, rng, reference_level(kind, settings))
    bound, _ = bounds_and_checks(draws, kind, "normal", settings)
    return coverage(bound, q, kind)[0]


def print_implied(cell: pd.DataFrame, settings: AssessmentSettings, reps: int,
                  seed: int) -> None:
    """The normal bound's coverage implied by each criterion statistic's G1 and the ends of its
    90 % interval (G1 +- 1.645 se)."""
    print("| statistic | G1 [90 % interval] | "
          + " | ".join(f"normal bound, n = {n}: at G1 [at the ends]" for n in SIZES) + " |")
    print("|---|---|" + "---|" * len(SIZES))
    for si, (stat, kind) in enumerate(CRITERIA.items()):
        v = cell[stat].to_numpy(float)
        g, se = float(sps.skew(v, bias=False)), skewness_se(v.size)
        skews = (g, g - 1.645 * se, g + 1.645 * se)
        cols = []
        for n in SIZES:
            c = [implied_coverage(x, kind, n, reps, settings,
                                  np.random.default_rng([seed, 7, si, n, j]))
                 for j, x in enumerate(skews)]
            cols.append(f"{c[0]:.3f} [{min(c[1:]):.2f}, {max(c[1:]):.2f}]")
        print(f"| {stat} | {g:+.2f} [{skews[1]:+.2f}, {skews[2]:+.2f}] | "
              + " | ".join(cols) + " |")


# ----------------------------------------------------------------------------- run length
def full_line_cells() -> list[tuple[str, pd.DataFrame]]:
    """The stored full-line cells of 10 realisations (readings campaign and the non-default
    attribution variants), labelled ``U/I/variant``."""
    readings = pd.read_csv(DATA / "readings-jobs.csv")
    # the two readings these figures were taken on (sigma-isotropic's 30/0.25 cell is also in
    # the attribution file)
    readings = readings[readings["variant"].isin(["default", "paper-reading"])]
    attribution = pd.read_csv(DATA / "attribution-jobs.csv")
    attribution = attribution[attribution["variant"] != "default"]  # same seeds as readings
    out = []
    for df in (readings, attribution):
        df = df[(df["status"] == "done") & (df["pantograph"] == 0)]
        for (u, i, var), g in df.groupby(["wind_speed_mps", "turbulence_intensity", "variant"]):
            out.append((f"{u:g}/{i:g}/{var}", g))
    return out


def print_run_length(cell: pd.DataFrame, reps: int, seed: int) -> None:
    """G1 of the cell, the mean G1 of its subsamples of 10, and the G1 of the full-line cells."""
    full = full_line_cells()
    at_point = [g for label, g in full if label.startswith("30/0.25/")]
    ref = [g for label, g in full if label == "30/0.25/default"][0]
    rng = np.random.default_rng([seed, 10])
    print("| statistic | this cell: G1 +- se | this cell: mean G1 of 10-subsamples (sd) | "
          "full line 30/0.25/default: G1 (n = 10) | full line, 5 cells at 30/0.25: mean G1 +- se "
          "| full line, all 24 cells: mean G1 +- se |")
    print("|---|---|---|---|---|---|")
    for stat in SHAPE:
        v = cell[stat].to_numpy(float)
        sub = sps.skew(without_replacement(v, 10, reps, rng), axis=1, bias=False)
        g_at = np.array([sps.skew(g[stat].to_numpy(float), bias=False) for g in at_point])
        g_all = np.array([sps.skew(g[stat].to_numpy(float), bias=False) for _, g in full])
        g_ref = sps.skew(ref[stat].to_numpy(float), bias=False)
        print(f"| {stat} | {sps.skew(v, bias=False):+.2f} +- {skewness_se(v.size):.2f} | "
              f"{sub.mean():+.2f} ({sub.std():.2f}) | {g_ref:+.2f} | "
              f"{g_at.mean():+.2f} +- {g_at.std(ddof=1) / math.sqrt(g_at.size):.2f} | "
              f"{g_all.mean():+.2f} +- {g_all.std(ddof=1) / math.sqrt(g_all.size):.2f} |")


# ----------------------------------------------------------------------------- figure
def _fitted_quantiles(v: np.ndarray, kind: str, family: str, u: np.ndarray) -> np.ndarray:
    """Moment-fitted quantiles at probabilities u of the family (as the verdict fits it)."""
    sgn = 1.0 if kind == "max" else -1.0
    y = np.log(v) if family == "lognormal" else v
    y = sgn * y
    m, s = y.mean(), y.std(ddof=1)
    uu = u if kind == "max" else 1.0 - u
    if family == "gumbel":
        beta = s * math.sqrt(6.0) / math.pi
        z = m - np.euler_gamma * beta + beta * -np.log(-np.log(uu))
    else:
        z = m + s * sps.norm.ppf(uu)
    z = sgn * z
    return np.exp(z) if family == "lognormal" else z


def qq_figure(cell: pd.DataFrame, path: Path, title: str, settings: AssessmentSettings) -> None:
    """Normal Q-Q plot per statistic with the three fitted families' quantile curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(14, 7), constrained_layout=True)
    colours = {"normal": "C0", "lognormal": "C1", "gumbel": "C3"}
    for ax, (stat, kind) in zip(axes.flat, SHAPE.items(), strict=False):
        v = np.sort(cell[stat].to_numpy(float))
        (osm, osr), _ = sps.probplot(v, dist="norm")
        u = sps.norm.cdf(osm)
        ax.plot(osm, osr, ".", color="k", ms=3, label="realisations")
        for fam in FAMILIES:
            if fam == "lognormal" and np.any(v <= 0):
                continue
            ax.plot(osm, _fitted_quantiles(v, kind, fam, u), color=colours[fam], lw=1,
                    label=f"{fam} fit")
        p = reference_level(kind, settings)
        ax.axvline(sps.norm.ppf(p), color="0.6", ls=":", lw=1,
                   label="quantile the bound covers")
        ax.set_title(f"{stat} ({kind}), G1 = {sps.skew(v, bias=False):+.2f}", fontsize=9)
        ax.set_xlabel("standard normal quantile", fontsize=8)
        ax.tick_params(labelsize=7)
    last = axes.flat[-1]
    last.axis("off")
    last.legend(*axes.flat[0].get_legend_handles_labels(), loc="center", fontsize=9)
    fig.suptitle(title, fontsize=10)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------------------- synthetic
#: (population, family of the bound) of the synthetic check: right families, and the normal
#: bound on a Gumbel population (skew 1.14) for the power to see under-coverage.
SYNTHETIC = (("normal", "normal"), ("gumbel", "gumbel"), ("gumbel", "normal"))


def true_coverage(population: str, family: str, n: int, settings: AssessmentSettings,
                  reps: int = 20_000) -> float:
    """Coverage of the family's bound on independent draws from the standard population, against
    its exact 1 - a quantile (Monte Carlo, ``reps`` samples; 1 - alpha for the right family)."""
    a = settings.verdict_allowed_share
    rng = np.random.default_rng([population == "gumbel", n, 5])
    if population == "gumbel":
        draws, q = rng.gumbel(size=(reps, n)), -math.log(-math.log1p(-a))
    else:
        draws, q = rng.standard_normal((reps, n)), float(sps.norm.isf(a))
    bound, _ = bounds_and_checks(draws, "max", family, settings)
    return coverage(bound, q, "max")[0]


def print_synthetic(populations: int, size: int, reps: int, seed: int,
                    settings: AssessmentSettings) -> None:
    """Both estimators on cells of ``size`` draws from the family's own population, where the
    bound's true coverage is 1 - alpha: mean over ``populations`` cells and the verdicts."""
    nominal = settings.verdict_confidence_level
    print(f"| population (family) | n | true coverage | finite: mean (sd) over {populations} cells "
          "| smoothed: mean (sd) | verdicts meets / mixed / below |")
    print("|---|---|---|---|---|---|")
    for pi, (pop, fam) in enumerate(SYNTHETIC):
        for n in SIZES:
            fin, sm, ver = [], [], []
            for k in range(populations):
                rng = np.random.default_rng([seed, 99, pi, n, k])
                v = rng.gumbel(size=size) if pop == "gumbel" else rng.standard_normal(size)
                c = cell_coverage(v, "max", fam, n, reps, settings, rng)
                fin.append(c.finite)
                sm.append(c.smoothed)
                ver.append(c.verdict(nominal))
            counts = " / ".join(str(ver.count(x)) for x in ("meets", "mixed", "below"))
            print(f"| {pop} ({fam}) | {n} | {true_coverage(pop, fam, n, settings):.3f} | "
                  f"{np.mean(fin):.3f} ({np.std(fin):.3f}) | "
                  f"{np.mean(sm):.3f} ({np.std(sm):.3f}) | {counts} |")


# ----------------------------------------------------------------------------- input
def read_cell(args: argparse.Namespace) -> tuple[pd.DataFrame, AssessmentSettings]:
    """The done rows of the chosen cell, sorted by realisation, and the assessment settings."""
    settings = AssessmentSettings()
    if args.store:
        from pantowind.assessment import campaign_tables
        from pantowind.campaign import open_store

        store = open_store(args.store)
        settings = getattr(store.campaign, "assessment", None) or settings
        jobs, _ = campaign_tables(store)
    else:
        jobs = pd.read_csv(args.jobs)
    sel = ((jobs["status"] == "done") & np.isclose(jobs["wind_speed_mps"].astype(float), args.u)
           & np.isclose(jobs["turbulence_intensity"].astype(float), args.i)
           & (jobs["pantograph"].astype(float) == args.pantograph))
    if "variant" in jobs.columns:
        sel &= jobs["variant"].fillna("default").astype(str) == args.variant
    cell = jobs[sel].sort_values("realisation")
    if len(cell) < max(SIZES) + 1:
        raise SystemExit(f"only {len(cell)} done realisations in the cell; need > {max(SIZES)}")
    return cell, settings


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    src = ap.add_mutually_exclusive_group()
    src.add_argument("--jobs", type=Path, help="per-job CSV (pantowind report DIR --csv FILE)")
    src.add_argument("--store", type=Path, help="campaign store directory (read only)")
    src.add_argument("--synthetic", action="store_true",
                     help="the coverage estimators on synthetic cells with a known answer")
    ap.add_argument("--wind-speed", type=float, default=30.0, dest="u")
    ap.add_argument("--intensity", type=float, default=0.25, dest="i")
    ap.add_argument("--variant", default="default")
    ap.add_argument("--pantograph", type=int, default=0)
    ap.add_argument("--reps", type=int, default=2000, help="subsamples per n and scheme")
    ap.add_argument("--seed", type=int, default=20261219)
    ap.add_argument("--figure", type=Path, default=FIGURE, help="Q-Q figure (PNG)")
    ap.add_argument("--populations", type=int, default=10, help="--synthetic: cells per case")
    ap.add_argument("--size", type=int, default=200, help="--synthetic: realisations per cell")
    args = ap.parse_args()
    t0 = time.perf_counter()
    if args.synthetic:
        settings = AssessmentSettings()
        print_synthetic(args.populations, args.size, args.reps, args.seed, settings)
        print(f"\n({args.reps} subsamples per n and scheme; {time.perf_counter() - t0:.0f} s)")
        return
    if not (args.jobs or args.store):
        ap.error("give --jobs FILE, --store DIR or --synthetic")
    cell, settings = read_cell(args)
    print(f"cell U = {args.u:g} m/s, I = {args.i:g}, variant {args.variant}, pantograph "
          f"{args.pantograph}: {len(cell)} done realisations; content "
          f"{1 - settings.verdict_allowed_share:.0%}, confidence "
          f"{settings.verdict_confidence_level:.0%}, check level "
          f"{settings.distribution_check_level:g}\n")
    print_shape(cell, settings)
    print()
    print_coverage(cell, settings, args.reps, args.seed)
    print()
    print_implied(cell, settings, args.reps // 2, args.seed)
    print()
    print_run_length(cell, args.reps, args.seed)
    title = (f"U = {args.u:g} m/s, I = {args.i:g}, {args.variant}: {len(cell)} realisations "
             "(normal Q-Q; lines: moment-fitted families)")
    qq_figure(cell, args.figure, title, settings)
    print(f"\nfigure: {args.figure}; {args.reps} subsamples per n and scheme; "
          f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
