"""The readings campaign beside the paper: per (U, I, reading) table and the paper's findings.

Usage: .venv/bin/python benchmarks/study_readings_table.py JOBS.csv SUMMARY.csv

JOBS.csv and SUMMARY.csv are the per-job and summary CSVs of ``pantowind report`` on a store of
campaigns/chengdu-chongqing-crosswind-readings.toml (``--csv``, ``--summary-csv``). Prints two
Markdown tables for docs/case-study.md:

1. per (U, I, reading): jobs, medians (extremes) of std, stat. max, stat. min and head uplift, the
   number of jobs beyond each limit with the report's 95 % interval of that share, and the paper's
   figure for the same cell (Sec. 5.2, Figs. 17-22);
2. each of the paper's findings and, per reading, whether it is reproduced, with the numbers that
   decide it;
3. at 30 m/s and 25 % (the attribution point), per reading: the mean and the spread over the
   realisations of each statistic, against the 75 N std that both of the paper's findings there
   need (6 std > 450 N with a mean of about 225 N).

The same tables work for any store of campaigns with a ``variant`` axis at those points (the
attribution campaign, chengdu-chongqing-crosswind-attribution.toml, fills table 3 alone).

The paper's figures are transcribed from ../shared/seed/crosswind-paper.txt (Sec. 5.2 and 5.3).
"""

from __future__ import annotations

import sys

import pandas as pd

#: paper Sec. 5.2: P(stat. max > 450 N) at 30 m/s ("0%, 2.65%, 47.53% and 89.85% ... 13%, 17%, 21%
#: and 25%"); at 20 m/s "all the results ... are within the safety limit"; 9 % at 30 m/s not stated
PAPER_P_STAT_MAX = {(30.0, 0.13): 0.0, (30.0, 0.17): 2.65, (30.0, 0.21): 47.53,
                    (30.0, 0.25): 89.85}
#: paper Sec. 5.2: "some negative results can be seen when the turbulence intensity is more than
#: 17% at 30 m/s"; Sec. 5.3: "some maximum vertical uplifts can reach the ultimate limit of 0.2 m
#: with the turbulence intensity of 21% and 25%" (30 m/s); at 20 m/s both always within limits
PAPER_STAT_MIN_NEGATIVE = {(30.0, 0.21), (30.0, 0.25)}
PAPER_HEAD_UPLIFT_REACHES = {(30.0, 0.21), (30.0, 0.25)}


def _interval(summary: pd.DataFrame, u: float, i: float, v: str, stat: str) -> str:
    row = summary[(summary.wind_speed_mps == u) & (summary.turbulence_intensity == i)
                  & (summary.variant == v) & (summary.statistic == stat)]
    if row.empty or pd.isna(row.ci_low.iloc[0]):
        return ""
    r = row.iloc[0]
    return f" [{100 * r.ci_low:.0f}-{100 * r.ci_high:.0f} %]"


def _verdict(summary: pd.DataFrame, u: float, i: float, v: str, stat: str) -> str:
    row = summary[(summary.wind_speed_mps == u) & (summary.turbulence_intensity == i)
                  & (summary.variant == v) & (summary.statistic == stat)]
    return "" if row.empty or pd.isna(row.verdict.iloc[0]) else str(row.verdict.iloc[0])


def cell_table(jobs: pd.DataFrame, summary: pd.DataFrame) -> list[str]:
    out = ["| U [m/s] | I | reading | jobs | std median (max) [N] | stat. max median (max) [N] "
           "| > 450 N [95 % CI] | paper: P(> 450 N) | stat. min median (min) [N] | < 0 N "
           "| paper: stat. min < 0 | head uplift median (max) [m] | > 0.2 m | paper: reaches 0.2 m "
           "| verdicts: stat. max / stat. min / head uplift |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (u, i, v), g in jobs.groupby(["wind_speed_mps", "turbulence_intensity", "variant"]):
        n = len(g)
        paper_p = PAPER_P_STAT_MAX.get((u, i), 0.0 if u == 20.0 else None)
        paper_p_text = "not stated" if paper_p is None else f"{paper_p:g} %"
        neg = "yes" if (u, i) in PAPER_STAT_MIN_NEGATIVE else "no"
        reach = "yes" if (u, i) in PAPER_HEAD_UPLIFT_REACHES else "no"
        verdicts = " / ".join(_verdict(summary, u, i, v, s) for s in
                              ("stat_max_N", "stat_min_N", "max_head_uplift_m"))
        out.append(
            f"| {u:g} | {100 * i:.0f} % | {v} | {n} "
            f"| {g.std_N.median():.1f} ({g.std_N.max():.1f}) "
            f"| {g.stat_max_N.median():.0f} ({g.stat_max_N.max():.0f}) "
            f"| {(g.stat_max_N > 450).sum()}/{n}{_interval(summary, u, i, v, 'stat_max_N')} "
            f"| {paper_p_text} "
            f"| {g.stat_min_N.median():.0f} ({g.stat_min_N.min():.0f}) "
            f"| {(g.stat_min_N <= 0).sum()}/{n} | {neg} "
            f"| {g.max_head_uplift_m.median():.3f} ({g.max_head_uplift_m.max():.3f}) "
            f"| {(g.max_head_uplift_m > 0.2).sum()}/{n} | {reach} | {verdicts} |")
    return out


def _p_inside(summary: pd.DataFrame, v: str) -> tuple[bool, str]:
    parts, ok = [], True
    for (u, i), p in PAPER_P_STAT_MAX.items():
        row = summary[(summary.wind_speed_mps == u) & (summary.turbulence_intensity == i)
                      & (summary.variant == v) & (summary.statistic == "stat_max_N")]
        if row.empty:
            return False, "no jobs"
        r = row.iloc[0]
        inside = 100 * r.ci_low <= p <= 100 * r.ci_high
        ok &= bool(inside)
        parts.append(f"{100 * i:.0f} %: {int(r.n_exceed)}/{int(r.n)} "
                     f"[{100 * r.ci_low:.0f}-{100 * r.ci_high:.0f} %]{'' if inside else ' (x)'}")
    return ok, "; ".join(parts)


def findings(jobs: pd.DataFrame, summary: pd.DataFrame) -> list[str]:
    variants = sorted(jobs.variant.unique(), key=lambda v: (v != "default", v))
    out = ["| the paper's finding | " + " | ".join(variants) + " |",
           "|---|" + "---|" * len(variants)]
    rows: dict[str, list[str]] = {}
    for v in variants:
        g = jobs[jobs.variant == v]
        slow, fast = g[g.wind_speed_mps == 20.0], g[g.wind_speed_mps == 30.0]
        bad20 = ((slow.stat_max_N > 450) | (slow.stat_min_N <= 0)
                 | (slow.max_head_uplift_m > 0.2) | (slow.max_lateral_deviation_m > 0.45)).sum()
        rows.setdefault("20 m/s acceptable at every I (no job beyond any limit)", []).append(
            f"{'**yes**' if bad20 == 0 else 'no'}: {bad20} of {len(slow)} jobs beyond a limit")
        trend = []
        for u, h in g.groupby("wind_speed_mps"):
            med = h.groupby("turbulence_intensity")[["std_N", "stat_max_N"]].median()
            rising = bool((med.diff().dropna() > 0).all().all())
            trend.append(f"{u:g} m/s {'rising' if rising else 'not monotone'} "
                         f"(std {med.std_N.iloc[0]:.1f} -> {med.std_N.iloc[-1]:.1f} N)")
        rows.setdefault("std and stat. max medians rise with I", []).append("; ".join(trend))
        ok, text = _p_inside(summary, v)
        rows.setdefault("30 m/s: P(stat. max > 450 N) = 0 / 2.65 / 47.53 / 89.85 % at 13 / 17 / "
                        "21 / 25 % (inside our 95 % interval?)", []).append(
            f"{'**yes**' if ok else 'no'}: {text}")
        neg = {i: int((h.stat_min_N <= 0).sum()) for i, h in fast.groupby("turbulence_intensity")}
        seen = all(neg.get(i, 0) > 0 for (_, i) in PAPER_STAT_MIN_NEGATIVE)
        rows.setdefault("30 m/s: stat. min < 0 N at 21 and 25 %", []).append(
            f"{'**yes**' if seen else 'no'}: min {fast.stat_min_N.min():.0f} N; "
            + ", ".join(f"{100 * i:.0f} %: {k}" for i, k in neg.items() if i >= 0.17))
        reach = {i: int((h.max_head_uplift_m > 0.2).sum())
                 for i, h in fast.groupby("turbulence_intensity")}
        seen = all(reach.get(i, 0) > 0 for (_, i) in PAPER_HEAD_UPLIFT_REACHES)
        below20 = bool((slow.max_head_uplift_m <= 0.2).all())
        rows.setdefault("30 m/s: head uplift reaches 0.2 m at 21 and 25 %; 20 m/s within 0.2 m",
                        []).append(
            f"{'**yes**' if seen and below20 else 'no'}: jobs > 0.2 m "
            + ", ".join(f"{100 * i:.0f} %: {k}/{len(fast[fast.turbulence_intensity == i])}"
                        for i, k in reach.items() if i >= 0.17)
            + f"; 20 m/s max {slow.max_head_uplift_m.max():.3f} m")
        lat = g.max_lateral_deviation_m.max()
        rows.setdefault("lateral deviation always within 0.45 m", []).append(
            f"{'**yes**' if lat <= 0.45 else 'no'}: max {lat:.3f} m")
    for finding, cells in rows.items():
        out.append(f"| {finding} | " + " | ".join(cells) + " |")
    return out


def point_table(jobs: pd.DataFrame, u: float = 30.0, i: float = 0.25) -> list[str]:
    at = jobs[(jobs.wind_speed_mps == u) & (jobs.turbulence_intensity == i)]
    out = [f"U = {u:g} m/s, I = {100 * i:.0f} %: mean +- standard deviation over the realisations "
           "(min-max)",
           "",
           "| reading | jobs | mean [N] | std [N] | stat. max [N] | stat. min [N] "
           "| actual min [N] | contact loss [%] | head uplift [m] | std >= 75 N |",
           "|---|---|---|---|---|---|---|---|---|---|"]

    def cell(v: pd.Series, digits: int) -> str:
        return (f"{v.mean():.{digits}f} +- {v.std(ddof=1) if len(v) > 1 else 0.0:.{digits}f} "
                f"({v.min():.{digits}f}-{v.max():.{digits}f})")

    for v, g in sorted(at.groupby("variant"), key=lambda kv: (kv[0] != "default", kv[0])):
        out.append(f"| {v} | {len(g)} | {cell(g.mean_N, 1)} | {cell(g.std_N, 1)} "
                   f"| {cell(g.stat_max_N, 0)} | {cell(g.stat_min_N, 0)} "
                   f"| {cell(g.actual_min_N, 0)} | {cell(g.contact_loss_pct, 3)} "
                   f"| {cell(g.max_head_uplift_m, 3)} | {(g.std_N >= 75).sum()}/{len(g)} |")
    return out


def main() -> None:
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    jobs = pd.read_csv(sys.argv[1])
    jobs = jobs[jobs.status == "done"]
    summary = pd.read_csv(sys.argv[2])
    print("\n".join(cell_table(jobs, summary)))
    print()
    print("\n".join(findings(jobs, summary)))
    print()
    print("\n".join(point_table(jobs)))


if __name__ == "__main__":
    main()
