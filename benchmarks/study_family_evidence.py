"""Shape of the per-run statistics on the stored real cells, and the family each supports
(docs/report.md, "Family per statistic").

Cells: docs/data/case-study/readings-jobs.csv (full line, 2 U x 5 I x 2 readings, 10 realisations
each) and the four non-default variants of attribution-jobs.csv (U = 30 m/s, I = 25 %, 10 each).
Per statistic: the within-cell skewness (bias-corrected G1: median and range over the cells), the
share of cells where Shapiro-Wilk (normal scale, log scale) and the probability-plot correlation
tests (normal, lognormal, Gumbel) reject at 5 %, and Fisher's combination of each test's cell
p-values (independent cells). A family is supported when its Fisher p is >= 0.05; the choice is
the first supported one of normal, lognormal, Gumbel (the simplest that the data do not reject).

    .venv/bin/python benchmarks/study_family_evidence.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats as sps

from pantowind.assessment import distribution_check

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "case-study"
#: statistic -> which tail a criterion looks at ("max": upper, "min": lower)
STATISTICS = {"stat_max_N": "max", "stat_min_N": "min", "max_lateral_deviation_m": "max",
              "max_head_uplift_m": "max", "std_N": "max", "actual_max_N": "max"}
FAMILIES = ("normal", "lognormal", "gumbel")


def cells() -> list[np.ndarray]:
    """Per cell, a (realisations, statistics) table as a DataFrame."""
    readings = pd.read_csv(DATA / "readings-jobs.csv")
    # the two readings these figures were taken on (sigma-isotropic's 30/0.25 cell is also in
    # the attribution file)
    readings = readings[readings["variant"].isin(["default", "paper-reading"])]
    attribution = pd.read_csv(DATA / "attribution-jobs.csv")
    attribution = attribution[attribution["variant"] != "default"]  # default: in readings
    out = []
    for df in (readings, attribution):
        df = df[df["status"] == "done"]
        for _, g in df.groupby(["wind_speed_mps", "turbulence_intensity", "variant"]):
            out.append(g.sort_values("realisation"))
    return out


def family_p(values: np.ndarray, kind: str, family: str) -> float:
    y = np.asarray(values, dtype=float)
    if family == "lognormal":
        if np.any(y <= 0):
            return float("nan")
        y = np.log(y)
    if kind == "min":
        y = -y
    return distribution_check(y, family)


def fisher(p: list[float]) -> float:
    p = np.asarray([x for x in p if np.isfinite(x)])
    if p.size == 0:
        return float("nan")
    return float(sps.chi2.sf(-2.0 * np.log(np.clip(p, 1e-300, 1)).sum(), 2 * p.size))


def main() -> None:
    groups = cells()
    print(f"{len(groups)} cells, {sorted({len(g) for g in groups})} realisations each\n")
    print("| statistic | skew: median (range) | SW normal rej. | SW log rej. | "
          "PPCC normal: rej. / Fisher p | lognormal | Gumbel | choice |")
    print("|---|---|---|---|---|---|---|---|")
    for stat, kind in STATISTICS.items():
        vals = [g[stat].to_numpy(dtype=float) for g in groups]
        vals = [v[np.isfinite(v)] for v in vals if np.ptp(v[np.isfinite(v)]) > 0]
        skew = np.array([sps.skew(v, bias=False) for v in vals])
        sw = np.array([sps.shapiro(v).pvalue for v in vals])
        swl = np.array([sps.shapiro(np.log(v)).pvalue if np.all(v > 0) else np.nan
                        for v in vals])
        cols, fish = [], {}
        for fam in FAMILIES:
            p = [family_p(v, kind, fam) for v in vals]
            fish[fam] = fisher(p)
            rej = np.nanmean(np.asarray(p) < 0.05) if np.isfinite(p).any() else np.nan
            cols.append(f"{rej:.2f} / {fish[fam]:.3g}")
        supported = {f: v for f, v in fish.items() if np.isfinite(v) and v >= 0.05}
        choice = next(iter(supported), "none (binomial)")
        print(f"| {stat} | {np.median(skew):+.2f} ({skew.min():+.2f} to {skew.max():+.2f}) | "
              f"{np.mean(sw < 0.05):.2f} | {np.nanmean(swl < 0.05):.2f} | {' | '.join(cols)} | "
              f"{choice} |")
    print("\nrej. = share of cells rejected at 5 % (5 % expected under the family); "
          "n = 10 per cell gives these tests little power.")
    decided_at_ten()


def decided_at_ten() -> None:
    """(cell, criterion) pairs of the readings campaign decided by its 10 realisations: the fixed
    rules and the first look of a sequential campaign (min 10, max 200), 450 N."""
    from pantowind.assessment import AssessmentSettings, cell_decision
    from pantowind.assessment._sequential import prefix_rows

    df = pd.read_csv(DATA / "readings-jobs.csv")
    df = df[df["variant"].isin(["default", "paper-reading"])]  # the 20 cells of the table
    keys = ["stat_max_N", "stat_min_N", "max_lateral_deviation_m", "max_head_uplift_m"]
    stats = [[[{k: float(r[k]) for k in keys}] for _, r in g.sort_values("realisation").iterrows()]
             for _, g in df.groupby(["wind_speed_mps", "turbulence_intensity", "variant"])]
    default = AssessmentSettings(stat_max_limit_N=450.0, verdict_method="parametric")
    gumbel = AssessmentSettings(stat_max_limit_N=450.0, verdict_method="parametric",
                                parametric_families=(("max_head_uplift_m", "gumbel"),
                                                     ("max_lateral_deviation_m", "gumbel")))
    print(f"\nreadings campaign, {len(stats)} cells x 4 criteria: pairs decided at n = 10")
    print("| rule | families | decided pairs | parametric fallbacks |")
    print("|---|---|---|---|")
    for label, s in (("default families", default), ("Gumbel for lateral and uplift", gumbel)):
        for rule in ("fixed n = 10", "sequential, first look"):
            if rule.startswith("fixed"):
                rows = [r for c in stats for r in prefix_rows(c, 10, s, 0.05, sequential=False)]
            else:
                rows = [r for c in stats for r in cell_decision(
                    c, s, min_realisations=10, max_realisations=200).rows]
            dec = sum(r["verdict"] in ("acceptable", "not acceptable") for r in rows)
            fb = sum(bool(r["fallback"]) and r["family"] != "" for r in rows)
            print(f"| {rule} | {label} | {dec}/{len(rows)} | {fb} |")


if __name__ == "__main__":
    main()
