"""The Chengdu-Chongqing case study beside the paper: findings of its Sec. 5 as data, a comparison
table of a crosswind campaign store with them, PNG copies of the report's pages and a plot of the
validation run.

Command line (writes PNGs and prints the Markdown tables used in docs/case-study.md)::

    python -m pantowind.validation.casestudy runs/cc-quick --figures docs/figures/case-study \\
        [--validation-run runs/cc-validation.h5] [--dpi 70]
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path
from typing import Any

import pandas as pd

__all__ = [
    "PAPER_STAT_MAX_EXCEEDANCE_30",
    "comparison_table",
    "export_report_figures",
    "markdown",
    "plot_validation_run",
    "trend_figure",
]

#: Paper Sec. 5.2: probability that the statistical maximum exceeds 450 N at U = 30 m/s, by
#: turbulence intensity (fraction). 9 % is not given in the text (Fig. 20 shows no exceedance).
PAPER_STAT_MAX_EXCEEDANCE_30 = {0.13: 0.0, 0.17: 0.0265, 0.21: 0.4753, 0.25: 0.8985}

#: Paper Sec. 5 findings per (U, I), as short text for the comparison table.
PAPER_FINDINGS = {
    20.0: "acceptable at every I (stat. max < 450 N, stat. min > 0, uplift < 0.2 m)",
    30.0: "stat. min < 0 above ~17-18 %; stat. max > 450 N above ~21 %; uplift reaches 0.2 m at "
          "21-25 %",
}


def _stat(summary: pd.DataFrame, u: float, i: float, statistic: str) -> pd.Series | None:
    sel = summary[(summary.wind_speed_mps == u) & (summary.turbulence_intensity == i)
                  & (summary.statistic == statistic)]
    if "pantograph" in sel:
        sel = sel[sel.pantograph.astype(str).isin(["0", "0.0"])] if len(sel) > 1 else sel
    return None if sel.empty else sel.iloc[0]


def comparison_table(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per (U, I) of a campaign summary (``campaign_tables(store)[1]``): jobs done,
    median std, median and largest statistical maximum, P(stat. max > limit) with its confidence
    interval beside the paper's value, P(stat. min < limit), largest lateral deviation and head
    uplift. Probabilities as fractions, forces in N, lengths in m."""
    rows = []
    keys = summary[["wind_speed_mps", "turbulence_intensity"]].drop_duplicates()
    for u, i in sorted(keys.itertuples(index=False, name=None)):
        smax = _stat(summary, u, i, "stat_max_N")
        smin = _stat(summary, u, i, "stat_min_N")
        std = _stat(summary, u, i, "std_N")
        lat = _stat(summary, u, i, "max_lateral_deviation_m")
        up = _stat(summary, u, i, "max_head_uplift_m")

        def g(row: pd.Series | None, col: str) -> float:
            return float(row[col]) if row is not None and pd.notna(row[col]) else math.nan

        paper = (PAPER_STAT_MAX_EXCEEDANCE_30.get(round(float(i), 4), math.nan)
                 if float(u) == 30.0 else (0.0 if float(u) == 20.0 else math.nan))
        rows.append({
            "U_mps": float(u), "I": float(i),
            "n_done": 0 if not math.isfinite(g(std, "n")) else int(g(std, "n")),
            "std_median_N": g(std, "median"), "std_max_N": g(std, "max"),
            "stat_max_median_N": g(smax, "median"), "stat_max_max_N": g(smax, "max"),
            "p_stat_max_exceed": g(smax, "exceedance_probability"),
            "p_stat_max_ci": (g(smax, "ci_low"), g(smax, "ci_high")),
            "paper_p_stat_max_exceed": paper,
            "stat_min_median_N": g(smin, "median"), "stat_min_min_N": g(smin, "min"),
            "p_stat_min_below": g(smin, "exceedance_probability"),
            "lateral_deviation_max_m": g(lat, "max"),
            "head_uplift_median_m": g(up, "median"), "head_uplift_max_m": g(up, "max"),
        })
    return pd.DataFrame(rows)


def _pct(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{100 * v:.1f} %"


def markdown(table: pd.DataFrame) -> str:
    """The comparison table as Markdown (docs/case-study.md)."""
    head = ("| U [m/s] | I | jobs | std median (max) [N] | stat. max median (max) [N] | "
            "P(stat. max > 450 N) [95 % CI] | paper | stat. min median (min) [N] | "
            "P(stat. min < 0) | lat. dev. max [m] | head uplift median (max) [m] |")
    lines = [head, "|" + "---|" * 11]
    for r in table.itertuples(index=False):
        lo, hi = r.p_stat_max_ci
        ci = f"[{_pct(lo)}, {_pct(hi)}]" if math.isfinite(lo) else ""
        lines.append(
            f"| {r.U_mps:g} | {100 * r.I:g} % | {r.n_done} | {r.std_median_N:.1f} "
            f"({r.std_max_N:.1f}) | {r.stat_max_median_N:.0f} ({r.stat_max_max_N:.0f}) | "
            f"{_pct(r.p_stat_max_exceed)} {ci} | {_pct(r.paper_p_stat_max_exceed)} | "
            f"{r.stat_min_median_N:.0f} ({r.stat_min_min_N:.0f}) | {_pct(r.p_stat_min_below)} | "
            f"{r.lateral_deviation_max_m:.3f} | {r.head_uplift_median_m:.3f} "
            f"({r.head_uplift_max_m:.3f}) |")
    return "\n".join(lines)


def _save(fig: Any, path: str | Path, dpi: int) -> Path:
    """Lay out, write (creating the folder) and close a matplotlib figure; returns the path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _slug(title: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")[:60] or "page"


def export_report_figures(store: Any, out_dir: str | Path, dpi: int = 70,
                          tables: Any = None) -> list[Path]:
    """Save every page of the campaign report (``pantowind report``) as a PNG in ``out_dir``
    (``NN-<title>.png``); returns the paths."""
    import matplotlib.pyplot as plt

    from ..assessment import collect, report_figures

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tables = tables if tables is not None else collect(store)
    paths = []
    for k, (title, fig) in enumerate(report_figures(store, tables)):
        path = out / f"{k:02d}-{_slug(title)}.png"
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        paths.append(path)
    return paths


def plot_validation_run(result: Any, path: str | Path, measured: dict[str, float] | None = None,
                        dpi: int = 90) -> Path:
    """Filtered contact force (20 Hz) against position over the evaluation window, with the
    measured mean and statistical max/min of Table 1 (``measured``: quantity -> value), and the
    uplift of the steady arms."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..assessment import filtered_contact_force

    f = filtered_contact_force(result)[0]
    x = result.pantograph_x[0]
    w = result.window_mask(0)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
    ax1.plot(x[w], f[w], lw=0.6, color="C0", label="simulated, 0-20 Hz")
    mean, std = float(f[w].mean()), float(f[w].std())
    for v, ls, lab in [(mean, "-", "mean"), (mean + 3 * std, "--", "mean +- 3 std"),
                       (mean - 3 * std, "--", None)]:
        ax1.axhline(v, color="C0", ls=ls, lw=1.0, label=lab and f"simulated {lab}")
    if measured:
        for key, ls, lab in [("mean_N", "-", "measured mean"),
                             ("stat_max_N", ":", "measured stat. max / min"),
                             ("stat_min_N", ":", None)]:
            if key in measured:
                ax1.axhline(measured[key], color="C3", ls=ls, lw=1.2, label=lab)
    ax1.set_ylabel("contact force [N]")
    ax1.legend(loc="upper right", fontsize=7, ncol=3)
    inside = (result.support_x >= result.evaluation_window[0]) & (
        result.support_x <= result.evaluation_window[1])
    for j in np.flatnonzero(inside):
        ax2.plot(x[w], 1000 * result.support_uplift[j, w], lw=0.5, color="0.4")
    if measured and "max_support_uplift_m" in measured:
        ax2.axhline(1000 * measured["max_support_uplift_m"], color="C3", ls=":",
                    label="measured support uplift")
        ax2.legend(loc="upper right", fontsize=7)
    ax2.set_xlabel("pantograph position x [m]")
    ax2.set_ylabel("uplift at steady arms [mm]")
    return _save(fig, path, dpi)


#: (column of the job table, axis label, limit of the assessment or None) for :func:`trend_figure`
TREND_PANELS = (
    ("std_N", "standard deviation [N]", None),
    ("stat_max_N", "statistical max [N]", 450.0),
    ("stat_min_N", "statistical min [N]", 0.0),
    ("max_lateral_deviation_m", "max lateral deviation [m]", 0.45),
    ("max_head_uplift_m", "max head uplift [m]", 0.2),
)


def trend_figure(jobs: pd.DataFrame, path: str | Path, baseline: dict[str, float] | None = None,
                 dpi: int = 80) -> Path:
    """The statistics of every finished job against turbulence intensity, one colour per mean
    wind speed, one thin line per realisation (seed) and the median thick; ``baseline`` (the
    no-wind run's :func:`pantowind.assessment.run_statistics`) as a dashed line at U = 0, the
    assessment limits dotted. ``jobs``: ``collect(store).jobs``. Returns the PNG path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = jobs[jobs.status == "done"]
    if "pantograph" in done:
        done = done[done.pantograph.astype(str).isin(["0", "0.0"])]
    speeds = sorted(done.wind_speed_mps.unique())
    colours = dict(zip(speeds, ("tab:blue", "tab:red", "tab:green", "tab:purple"), strict=False))
    fig, axes = plt.subplots(1, len(TREND_PANELS), figsize=(3.3 * len(TREND_PANELS), 3.2))
    for ax, (col, label, limit) in zip(axes, TREND_PANELS, strict=True):
        for u in speeds:
            sel = done[done.wind_speed_mps == u]
            for _r, g in sel.groupby("realisation"):
                g = g.sort_values("turbulence_intensity")
                ax.plot(100 * g.turbulence_intensity, g[col], color=colours[u], lw=0.6,
                        alpha=0.45, marker=".", ms=3)
            med = sel.groupby("turbulence_intensity")[col].median()
            n = sel.groupby("turbulence_intensity")[col].size()
            ax.plot(100 * med.index, med.values, color=colours[u], lw=2.2, marker="o", ms=4,
                    label=f"U = {u:g} m/s (median of {n.min()}-{n.max()})")
        if baseline is not None and col in baseline:
            ax.axhline(baseline[col], color="k", ls="--", lw=1.2, label="no wind (U = 0)")
        if limit is not None:
            ax.axhline(limit, color="0.4", ls=":", lw=1.0, label="limit")
        ax.set_xlabel("turbulence intensity [%]")
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle("chengdu-chongqing, 378 km/h: statistics per realisation against I", fontsize=10)
    return _save(fig, path, dpi)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description="case-study figures and tables from a store")
    ap.add_argument("store", nargs="?", default=None)
    ap.add_argument("--figures", default=None, help="directory for the report's PNG pages")
    ap.add_argument("--dpi", type=int, default=70)
    ap.add_argument("--validation-run", default=None, help="HDF5 run of the validation case")
    args = ap.parse_args(argv)
    if args.validation_run:
        from ..dynamics import load_run
        from . import load_reference

        _case, _src, rows = load_reference("chengdu-chongqing")
        measured = {r.quantity: r.measured for r in rows}
        out = Path(args.figures or ".") / "validation-contact-force.png"
        print(plot_validation_run(load_run(args.validation_run), out, measured, dpi=args.dpi))
    if args.store:
        from ..assessment import collect
        from ..campaign import open_store

        store = open_store(args.store)
        tables = collect(store)
        print(markdown(comparison_table(tables.summary)))
        if args.figures:
            baseline = None
            if args.validation_run:
                from ..assessment import run_statistics

                baseline = run_statistics(load_run(args.validation_run))[0]
            print(trend_figure(tables.jobs, Path(args.figures) / "trend-full-model.png",
                               baseline))
            for p in export_report_figures(store, args.figures, dpi=args.dpi, tables=tables):
                print(p)


if __name__ == "__main__":
    main()
