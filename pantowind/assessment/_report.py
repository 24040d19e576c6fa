"""The campaign report: per-job and summary CSV files and a PDF (the paper's Sec. 5).

Figures are plain :class:`matplotlib.figure.Figure` objects (no pyplot, no GUI backend), written
one per page with :class:`matplotlib.backends.backend_pdf.PdfPages`.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import textwrap
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .. import __version__
from ._ensemble import Criterion, criteria, density
from ._settings import AssessmentSettings
from ._statistics import filtered_contact_force
from ._tables import DEFAULT_VARIANT, STATISTIC_LABELS, CampaignTables, collect, store_campaign
from ._verdict import ACCEPTABLE, NO_DATA, NOT_ACCEPTABLE, UNDECIDED

#: How the report names each head-uplift reference (docs/report.md, "Head uplift").
HEAD_UPLIFT_REFERENCE_TEXT: dict[str, str] = {
    "start": "the head's static contact position at the run's start (head_uplift_reference = "
             "'start')",
    "contact_wire_at_rest": "the contact-wire height at the head's x of the catenary without "
                            "pantograph and without wind (head_uplift_reference = "
                            "'contact_wire_at_rest')",
    "contact_wire_mean_wind": "the contact-wire height at the head's x of the catenary without "
                              "pantograph under the mean wind (head_uplift_reference = "
                              "'contact_wire_mean_wind')",
}

A4_LANDSCAPE = (11.69, 8.27)  # inch

#: Boxplot pages in order; the paper's figure for those it shows.
BOXPLOT_STATISTICS = (
    ("std_N", "17"),
    ("stat_max_N", "18"),
    ("stat_min_N", "19"),
    ("max_lateral_deviation_m", "21"),
    ("max_head_uplift_m", "22"),
    ("mean_N", None),
    ("actual_max_N", None),
    ("actual_min_N", None),
    ("contact_loss_pct", None),
    ("max_support_uplift_m", None),
    ("head_range_m", None),
)
TABLE_ROWS_PER_PAGE = 24
_SHORT = {
    "stat_max_N": "stat max",
    "stat_min_N": "stat min",
    "max_lateral_deviation_m": "lateral",
    "max_head_uplift_m": "uplift",
}


@dataclass
class Report:
    """What :func:`write_report` produced: the tables, the PDF's page titles and the files."""

    jobs: pd.DataFrame
    summary: pd.DataFrame
    pages: list[str] = field(default_factory=list)
    files: dict[str, Path] = field(default_factory=dict)


def write_report(
    store: Any,
    pdf: str | Path | None = "report.pdf",
    csv: str | Path | None = "jobs.csv",
    summary_csv: str | Path | None = "summary.csv",
    *,
    settings: AssessmentSettings | None = None,
    recompute: bool | None = None,
) -> Report:
    """Write the per-job CSV, the summary CSV and the PDF report of a campaign store.

    Any of ``pdf``, ``csv``, ``summary_csv`` may be None to skip that file. ``settings`` and
    ``recompute`` as :func:`campaign_tables`. Jobs that are failed, missing or cannot be read are
    listed on the cover page and appear in the per-job CSV with their status and no statistics.
    """
    tables = collect(store, settings, recompute=recompute)
    return write_outputs(store, tables, pdf=pdf, csv=csv, summary_csv=summary_csv)


def write_outputs(
    store: Any,
    tables: CampaignTables,
    pdf: str | Path | None = None,
    csv: str | Path | None = None,
    summary_csv: str | Path | None = None,
) -> Report:
    """The writing half of :func:`write_report`, for tables already gathered by ``collect``."""
    report = Report(tables.jobs, tables.summary)
    if csv is not None:
        report.files["csv"] = _write_csv(tables.jobs, csv)
    if summary_csv is not None:
        report.files["summary_csv"] = _write_csv(tables.summary, summary_csv)
    if pdf is not None:
        from matplotlib.backends.backend_pdf import PdfPages

        path = Path(pdf)
        path.parent.mkdir(parents=True, exist_ok=True)
        with PdfPages(path) as out:
            for title, fig in report_figures(store, tables):
                out.savefig(fig)
                report.pages.append(title)
            info = out.infodict()
            info["Title"] = f"pantowind report: {campaign_name(store)}"
            info["Subject"] = f"crosswind campaign assessment, {len(report.pages)} pages"
            info["Keywords"] = " | ".join(report.pages)
            info["Creator"] = f"pantowind {__version__}"
        report.files["pdf"] = path
    return report


def _write_csv(df: pd.DataFrame, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(path, index=False, float_format="%.10g")
    return path


# ---------------------------------------------------------------------------------- helpers
def campaign_name(store: Any) -> str:
    name = getattr(store_campaign(store)[0], "name", None) or getattr(store, "name", None)
    return str(name) if name else "(unnamed campaign)"


def _figure(title: str) -> Figure:
    fig = Figure(figsize=A4_LANDSCAPE)
    fig.suptitle(title, fontsize=13, fontweight="bold")
    return fig


def _speeds(tables: CampaignTables) -> list[float]:
    return sorted(tables.jobs["wind_speed_mps"].unique().tolist())


def _intensities(tables: CampaignTables) -> list[float]:
    return sorted(tables.jobs["turbulence_intensity"].unique().tolist())


def _pantographs(tables: CampaignTables) -> list[int]:
    return sorted(int(p) for p in tables.jobs["pantograph"].dropna().unique())


def _done(tables: CampaignTables) -> pd.DataFrame:
    return tables.jobs[tables.jobs["status"] == "done"]


def _axes_grid(fig: Figure, n: int) -> list:
    """n axes (at most 3 a row) sharing their y axis."""
    ncols = min(n, 3) if n else 1
    nrows = max(1, -(-n // ncols))
    first = fig.add_subplot(nrows, ncols, 1)
    return [first] + [fig.add_subplot(nrows, ncols, k + 1, sharey=first) for k in range(1, n)]


def _limit_line(ax, crit: Criterion | None, horizontal: bool = True) -> None:
    if crit is None:
        return
    label = f"limit {crit.limit:g} (violated when {crit.violation_text})"
    if horizontal:
        ax.axhline(crit.limit, color="tab:red", ls="--", lw=1.2, label=label)
    else:
        ax.axvline(crit.limit, color="tab:red", ls="--", lw=1.2, label=label)


def _no_data(ax, text: str = "no completed job") -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4")


def _pct(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{100 * x:.1f}"


# ------------------------------------------------------------------------------------ pages
def report_figures(store: Any, tables: CampaignTables) -> Iterator[tuple[str, Figure]]:
    """Every page of the PDF as ``(title, figure)``, in order: cover, verdict, the figures
    (boxplots and exceedance with every variant side by side; densities and histories of the
    ``default`` variant when the campaign has several), and the result tables of every variant."""
    yield _cover(store, tables)
    yield from verdict_pages(tables)
    crits = {c.statistic: c for c in criteria(tables.settings)}
    base = _default_only(tables)
    for stat, paper_fig in BOXPLOT_STATISTICS:
        yield _boxplots(tables, stat, paper_fig, crits.get(stat))
    for u in _speeds(base):
        yield _densities(base, u, crits)
    yield _histories(store, base)
    yield _exceedance(tables)
    yield from _table_pages(tables)


def _variants(tables: CampaignTables) -> list[str]:
    return list(dict.fromkeys(tables.summary["variant"].astype(str))) or [DEFAULT_VARIANT]


def _default_only(tables: CampaignTables) -> CampaignTables:
    """``tables`` restricted to the default variant (the figure pages show one model)."""
    if len(_variants(tables)) < 2:
        return tables
    keep = _variants(tables)[0]
    return dataclasses.replace(
        tables,
        jobs=tables.jobs[tables.jobs["variant"] == keep].reset_index(drop=True),
        summary=tables.summary[tables.summary["variant"] == keep].reset_index(drop=True),
    )


_VERDICT_COLOURS = {
    ACCEPTABLE: "#c8e6c9", NOT_ACCEPTABLE: "#ffcdd2", UNDECIDED: "#fff9c4", NO_DATA: "#eeeeee",
}
VERDICT_ROWS_PER_PAGE = 20


def verdict_pages(tables: CampaignTables) -> Iterator[tuple[str, Figure]]:
    """The verdict per (U, I, variant) and criterion, with its robustness across variants."""
    s = tables.settings
    crits = criteria(s)
    summary = tables.summary
    blocks: list[tuple[list[list[str]], list[list[str]]]] = []  # one per (U, I, pantograph)
    keys = ["wind_speed_mps", "turbulence_intensity", "pantograph"]
    multi_p = len(_pantographs(tables)) > 1
    for (u, i, p), g in summary[summary["limit"].notna()].groupby(keys, sort=True, dropna=False):
        rows, colours = [], []
        for variant in dict.fromkeys(g["variant"]):
            by = g[g["variant"] == variant].set_index("statistic")
            row = [f"{u:g}", f"{100 * i:g}", _variant_cell_text(variant, by)]
            if multi_p:
                row.insert(2, "-" if pd.isna(p) else str(p))
            cols = []
            for c in crits:
                r = by.loc[c.statistic]
                v = str(r["verdict"])
                row.append(_verdict_cell_text(r))
                cols.append(_VERDICT_COLOURS.get(v, "white"))
            rows.append(row)
            colours.append(["white"] * (len(row) - len(crits)) + cols)
        rob = []
        for c in crits:
            r = g[g["statistic"] == c.statistic]["verdict_robustness"].iloc[0]
            rob.append(textwrap.fill(str(r), 34))
        lead = ["", "", "every variant"] + ([""] if multi_p else [])
        rows.append(lead + rob)
        colours.append(["#f5f5f5"] * len(lead) + [
            "#e3f2fd" if str(x).startswith("robust") else "#fce4ec" if
            str(x).startswith("depends") else "white" for x in rob])
        blocks.append((rows, colours))
    header = ["U [m/s]", "I [%]", "variant"] + (["panto"] if multi_p else [])
    header += [f"{_SHORT[c.statistic]} {c.violation_text}" for c in crits]
    widths = [0.06, 0.05, 0.12] + ([0.05] if multi_p else []) + [
        (0.96 - 0.23 - (0.05 if multi_p else 0)) / len(crits)] * len(crits)
    pages = _pack_blocks(blocks, VERDICT_ROWS_PER_PAGE)
    n_pages = len(pages)
    rule = verdict_rule_text(tables)
    for k in range(n_pages):
        title = "Verdict" + (f" ({k + 1}/{n_pages})" if n_pages > 1 else "")
        fig = _figure(title + ": acceptable / not acceptable / undecided, and on what it rests")
        ax = fig.add_axes((0.02, 0.16, 0.96, 0.74))
        ax.axis("off")
        chunk, cchunk = pages[k]
        if chunk:
            # a row of two text lines fills a fixed share of the axes (a taller row a multiple
            # of it), so a full page of such rows ends above the rule text below it
            units = [max(1.0, max(x.count("\n") + 1 for x in row) / 2) for row in chunk]
            height = (sum(units) + 1) / (max(VERDICT_ROWS_PER_PAGE, sum(units)) + 1)
            t = ax.table(cellText=chunk, colLabels=header, colWidths=widths,
                         cellColours=cchunk, bbox=(0.0, 1.0 - height, 1.0, height),
                         cellLoc="center")
            t.auto_set_font_size(False)
            t.set_fontsize(7)
            for (r, _c), cell in t.get_celld().items():
                cell.set_height(units[r - 1] if r > 0 else 1.0)  # the bbox scales them
        else:
            _no_data(ax, "no criteria")
        fig.text(0.03, 0.15, textwrap.fill(rule, 200), va="top", ha="left", fontsize=7)
        yield title, fig


def _verdict_cell_text(r: pd.Series) -> str:
    """Verdict, method, k/n with the binomial bounds, and the parametric exceedance
    probability with its bounds beside it (where a family was fitted)."""
    v, n = str(r["verdict"]), int(r["n"])
    if n == 0:
        return v
    method = str(r.get("verdict_method", "binomial"))
    if isinstance(r.get("verdict_fallback"), str) and r["verdict_fallback"]:
        method += " (fallback)"
    lines = [f"{v} [{method}]",
             f"{int(r['n_exceed'])}/{n} [{_pct(r['verdict_share_low'])}, "
             f"{_pct(r['verdict_share_high'])}] %"]
    fam = r.get("parametric_family")
    if isinstance(fam, str) and fam and np.isfinite(r.get("parametric_exceedance_probability")):
        lines.append(f"{fam} {_pct_small(r['parametric_exceedance_probability'])} "
                     f"[{_pct_small(r['parametric_p_low'])}, "
                     f"{_pct_small(r['parametric_p_high'])}] %")
    return "\n".join(lines)


def _pct_small(x: float) -> str:
    if not np.isfinite(x):
        return "-"
    if 100 * x < 1e-6:
        return "<1e-6"
    return f"{100 * x:.2g}" if 100 * x < 0.1 else f"{100 * x:.1f}"


def _variant_cell_text(variant: Any, by: pd.DataFrame) -> str:
    """The variant's name, and for a sequential cell where it stopped."""
    text = textwrap.fill(str(variant), 24)
    reason = by["stop_reason"].iloc[0] if "stop_reason" in by else None
    if isinstance(reason, str) and reason != "fixed":
        text += f"\nn = {int(by['n_used'].iloc[0])}, {reason}"
    return text


def verdict_rule_text(tables: CampaignTables) -> str:
    """The verdict page's statement of the methods, the rule and the bounds used."""
    from ._sequential import look_alphas, look_schedule
    from ._verdict import realisations_to_accept

    s = tables.settings
    a, c = 100 * s.verdict_allowed_share, 100 * s.verdict_confidence_level
    methods = {x.statistic: s.method_for(x.statistic) for x in criteria(s)}
    par = [f"{_SHORT[k]}: {s.family_for(k) or 'no family, binomial'}"
           for k, m in methods.items() if m == "parametric"]
    if tables.sequential is None:
        n_accept = realisations_to_accept(s.verdict_allowed_share, s.verdict_confidence_level)
        binomial = (f"Binomial rule (fixed n): 'acceptable' when the one-sided {c:g} % "
                    f"Clopper-Pearson upper bound of the violating share k/n is <= {a:g} %, "
                    f"'not acceptable' when its lower bound is > {a:g} %, else 'undecided' "
                    f"(at least {n_accept} realisations without a violation for 'acceptable')")
        parametric = (f"Parametric rule (fixed n): 'acceptable' when the one-sided "
                      f"({100 - a:g} %, {c:g} %) tolerance bound of the fitted family is on the "
                      f"safe side of the limit, 'not acceptable' when the {c:g} % lower bound of "
                      f"its exceedance probability is > {a:g} %")
    else:
        lo, hi = tables.sequential
        looks = look_schedule(lo, hi)
        first = look_alphas(looks, 1.0 - s.verdict_confidence_level)[0]
        binomial = (f"Sequential campaign, looks at n = {', '.join(map(str, looks))}; cells stop "
                    f"at the first look where every criterion is decided. Binomial rule: a "
                    f"{c:g} % one-sided confidence sequence (Robbins' mixture, uniform prior) "
                    f"for the violating share, 'acceptable' when its upper bound is below "
                    f"{a:g} %, 'not acceptable' when its lower bound is above")
        parametric = (f"Parametric rule: the tolerance bound and exceedance bounds at each "
                      f"look's spent error (Pocock-type spending of {100 - c:g} %, "
                      f"{100 * first:.2g} % at n = {looks[0]})")
    text = f"Verdict per (U, I, variant) and criterion. {binomial}."
    if par:
        text += (f" {parametric}; families: {', '.join(par)}; a cell whose realisations the "
                 f"distribution check rejects (probability-plot correlation test, p < "
                 f"{s.distribution_check_level:g}) falls back to the binomial rule, marked "
                 f"'(fallback)'.")
    return text + (
        " Cells: verdict [method], k/n [lower, upper binomial bound] %, and the fitted "
        "family's exceedance probability [lower, upper bound] %. 'every variant': robust = the "
        "same verdict under every variant, else the variants whose verdict differs from the "
        f"default's. Head uplift measured from: {_uplift_reference_text(s)}.")


def _pack_blocks(blocks: list[tuple[list, list]], per_page: int) -> list[tuple[list, list]]:
    """Rows (and their colours) of whole blocks per page, at most ``per_page`` rows a page unless
    one block alone is longer; at least one (empty) page."""
    pages: list[tuple[list, list]] = [([], [])]
    for rows, colours in blocks:
        if pages[-1][0] and len(pages[-1][0]) + len(rows) > per_page:
            pages.append(([], []))
        pages[-1][0].extend(rows)
        pages[-1][1].extend(colours)
    return pages


def _uplift_reference_text(s: AssessmentSettings) -> str:
    ref = getattr(s, "head_uplift_reference", None)
    return HEAD_UPLIFT_REFERENCE_TEXT.get(str(ref), str(ref))


def _cover(store: Any, tables: CampaignTables) -> tuple[str, Figure]:
    title = "Cover: campaign, model, jobs"
    fig = _figure(f"pantowind crosswind assessment: {campaign_name(store)}")
    s = tables.settings
    jobs = tables.jobs.drop_duplicates("job_id")
    counts = jobs["status"].value_counts().to_dict()
    n_total = len(jobs)
    n_done = counts.get("done", 0)
    campaign, campaign_problem = store_campaign(store)
    lines = []
    if campaign_problem:
        lines.append(
            "WARNING: the store's campaign file cannot be reloaded with this version; default "
            f"assessment settings are used ({campaign_problem})"
        )
    file_tables = _campaign_file_tables(campaign)
    description = getattr(campaign, "description", None) or file_tables.get("campaign", {}).get(
        "description"
    )
    if description:
        lines.append(f"Description: {description}")
    lines += [
        f"Package: pantowind {__version__}"
        + (
            f" (store written by pantowind {store.package_version})"
            if getattr(store, "package_version", __version__) != __version__
            else ""
        ),
        f"Store fingerprint: {getattr(store, 'fingerprint', '(none)')}",
        f"Model: {_model_text(store, tables)}",
        *_model_table_lines(file_tables),
        f"Wind speeds U: {', '.join(f'{u:g}' for u in _speeds(tables))} m/s;"
        f"  turbulence intensities I: {', '.join(f'{100 * i:g}' for i in _intensities(tables))} %",
        *_variant_lines(tables, file_tables),
        "",
        f"Jobs: {n_total} in total, {n_done} done, {counts.get('failed', 0)} failed, "
        f"{counts.get('missing', 0)} missing"
        + "".join(f", {counts[k]} {k}" for k in ("unreadable", "unassessable") if counts.get(k)),
    ]
    if n_done < n_total:
        lines.append(
            f"INCOMPLETE CAMPAIGN: {n_total - n_done} of {n_total} jobs have no statistics; "
            "the figures use the done jobs only (n per box in the table)."
        )
    shown = list(tables.problems.items())[:8]
    for job_id, why in shown:
        lines.append(f"  {job_id}: {why}")
    if len(tables.problems) > len(shown):
        lines.append(f"  ... and {len(tables.problems) - len(shown)} more (see the per-job CSV)")
    lines += [
        "",
        f"Contact force filter: Butterworth low-pass, order {s.filter_order}, cut-off "
        f"{s.filter_cutoff_hz:g} Hz, applied forwards and backwards (zero phase; gain 0.5 at the "
        "cut-off).",
        "Statistics over the evaluation window of each run; contact loss = share of window "
        "samples with raw contact force <= 0.",
        f"Criteria: statistical minimum > {s.stat_min_limit_N:g} N, statistical maximum <= "
        f"{s.stat_max_limit_N:g} N, lateral deviation <= {s.lateral_deviation_limit_m:g} m, "
        f"head uplift <= {s.head_uplift_limit_m:g} m, measured from "
        f"{_uplift_reference_text(s)}.",
        f"Exceedance probability = share of realisations violating a criterion, with a "
        f"{100 * s.confidence_level:g} % {s.confidence_method} binomial confidence interval.",
    ]
    if tables.train_speed_mps:
        kmh = 3.6 * tables.train_speed_mps
        lines.append(
            f"EN 50367 mean-force reference {s.mean_target_a:g} v^2 + {s.mean_target_b:g} N "
            f"= {s.mean_target_N(kmh):.1f} N at {kmh:.0f} km/h (shown, not a criterion)."
        )
    lines += ["", *findings(tables)]
    lines += ["", f"Generated {_dt.datetime.now(_dt.UTC):%Y-%m-%d %H:%M} UTC."]
    wrapped = []
    for line in lines:
        wrapped += textwrap.wrap(line, 120, subsequent_indent="    ") or [""]
    fig.text(0.06, 0.88, "\n".join(wrapped), va="top", ha="left", fontsize=10, family="monospace")
    return title, fig


def _variant_lines(tables: CampaignTables, file_tables: dict) -> list[str]:
    """One line naming the variants and what each changes (campaigns with variants only)."""
    names = _variants(tables)
    if len(names) < 2:
        return []
    defined = file_tables.get("variants", {}) if isinstance(file_tables, dict) else {}
    parts = ["default (the file's tables)"]
    for name in names[1:]:
        changes = []
        for table, keys in (defined.get(name) or {}).items():
            if isinstance(keys, dict):
                changes += [f"{table}.{k} = {v!r}" for k, v in keys.items()]
        parts.append(f"{name} ({', '.join(changes) or 'as the file'})")
    return [f"Variants (same wind seeds under each): {'; '.join(parts)}. Figure pages: default."]


def _campaign_file_tables(campaign: Any) -> dict:
    """The campaign file's tables parsed from its verbatim text (``Campaign.text``), or {}."""
    text = getattr(campaign, "text", None)
    if not isinstance(text, str):
        return {}
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return {}


def _model_table_lines(file_tables: dict) -> list[str]:
    model = file_tables.get("model")
    if not isinstance(model, dict) or not model:
        return []
    items = ", ".join(f"{k} = {v!r}" for k, v in model.items() if not isinstance(v, dict))
    return [f"[model] of the campaign file: {items}"]


def findings(tables: CampaignTables) -> list[str]:
    """One line per criterion and wind speed: the lowest intensity at which any realisation
    violates it, with the share there and at the highest intensity (with intervals)."""
    out = ["Findings (share of done realisations violating a criterion, 95 % interval):"]
    summary = tables.summary
    for c in criteria(tables.settings):
        rows = summary[(summary["statistic"] == c.statistic) & (summary["n"] > 0)]
        parts = []
        for (u, p), g in rows.groupby(["wind_speed_mps", "pantograph"], sort=True):
            g = g.sort_values("turbulence_intensity")
            where = f"U = {u:g} m/s" + (
                f" (pantograph {p})" if len(_pantographs(tables)) > 1 else ""
            )
            hit = g[g["n_exceed"] > 0]
            if hit.empty:
                n_lo, n_hi = int(g["n"].min()), int(g["n"].max())
                n_text = f"{n_lo}" if n_lo == n_hi else f"{n_lo}-{n_hi}"
                parts.append(f"{where}: none (n = {n_text} per I)")
                continue
            first, last = hit.iloc[0], g.iloc[-1]
            text = f"{where}: from I = {100 * first['turbulence_intensity']:g} % " + _p_ci(first)
            if last["turbulence_intensity"] != first["turbulence_intensity"]:
                text += f", at I = {100 * last['turbulence_intensity']:g} % " + _p_ci(last)
            parts.append(text)
        unit = STATISTIC_LABELS[c.statistic][1]
        out.append(f"  {c.label} {c.violation_text} {unit}: " + ("; ".join(parts) or "no data"))
    return out


def _p_ci(row: pd.Series) -> str:
    return (
        f"{_pct(row['exceedance_probability'])} % [{_pct(row['ci_low'])}, {_pct(row['ci_high'])}]"
        f" of {int(row['n'])}"
    )


def _model_text(store: Any, tables: CampaignTables) -> str:
    parts = []
    attrs: dict = {}
    done = _done(tables)["job_id"].drop_duplicates()
    for job_id in done[:1]:
        try:
            attrs = store.load_result(job_id).attrs
        except (OSError, KeyError, ValueError):
            attrs = {}
    if attrs.get("catenary"):
        parts.append(f"catenary {attrs['catenary']}")
    if attrs.get("pantographs"):
        p = attrs["pantographs"]
        parts.append(f"pantographs {', '.join(p) if isinstance(p, list) else p}")
    if tables.train_speed_mps:
        parts.append(f"train speed {3.6 * tables.train_speed_mps:.0f} km/h")
    return "; ".join(parts) if parts else "(not recorded)"


def _boxplots(
    tables: CampaignTables, stat: str, paper_fig: str | None, crit: Criterion | None
) -> tuple[str, Figure]:
    label, unit = STATISTIC_LABELS[stat]
    ref = f" (paper Fig. {paper_fig})" if paper_fig else ""
    title = f"Boxplots: {label}{ref}"
    fig = _figure(title)
    speeds = _speeds(tables)
    pantographs = _pantographs(tables) or [0]
    intensities = _intensities(tables)
    done = _done(tables)
    variants = _variants(tables)
    groups = [(v, p) for v in variants for p in pantographs]
    step = min(np.diff(intensities)) if len(intensities) > 1 else 0.04
    width = 100 * 0.7 * step / len(groups)
    reference = None
    if stat == "mean_N" and tables.train_speed_mps:
        reference = tables.settings.mean_target_N(3.6 * tables.train_speed_mps)
    for ax, u in zip(_axes_grid(fig, len(speeds)), speeds, strict=False):
        at_u = done[done["wind_speed_mps"] == u]
        if at_u.empty:
            _no_data(ax)
        for k, (variant, p) in enumerate(groups):
            data, pos = [], []
            mine = at_u["pantograph"] == p
            if len(variants) > 1:
                mine &= at_u["variant"].astype(str) == variant
            for i in intensities:
                v = at_u.loc[mine & (at_u["turbulence_intensity"] == i), stat].to_numpy(
                    dtype=float)
                v = v[np.isfinite(v)]
                if v.size:
                    data.append(v)
                    pos.append(100 * i + (k - (len(groups) - 1) / 2) * width)
            if data:
                bp = ax.boxplot(
                    data, positions=pos, widths=0.9 * width, manage_ticks=False, patch_artist=True
                )
                color = f"C{k}"
                for box in bp["boxes"]:
                    box.set_facecolor(color)
                    box.set_alpha(0.5)
                if len(groups) > 1:
                    bp["boxes"][0].set_label(_group_label(variant, p, len(variants) > 1,
                                                          len(pantographs) > 1))
        _limit_line(ax, crit)
        if reference is not None:
            ax.axhline(
                reference, color="tab:green", ls=":", lw=1.2, label=f"EN 50367 {reference:.1f} N"
            )
        ax.set_xticks([100 * i for i in intensities], [f"{100 * i:g}" for i in intensities])
        ax.set_xlim(100 * (intensities[0] - step), 100 * (intensities[-1] + step))
        ax.set_xlabel("turbulence intensity I [%]")
        ax.set_ylabel(f"{stat} [{unit}]")
        ax.set_title(f"U = {u:g} m/s")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best")
    return title, fig


def _group_label(variant: str, pantograph: Any, by_variant: bool, by_pantograph: bool) -> str:
    parts = ([str(variant)] if by_variant else []) + (
        [f"pantograph {pantograph}"] if by_pantograph else [])
    return ", ".join(parts)


def _densities(tables: CampaignTables, u: float, crits: dict) -> tuple[str, Figure]:
    title = f"Densities of statistical maximum and minimum, U = {u:g} m/s (paper Fig. 20)"
    fig = _figure(title)
    done = _done(tables)
    at_u = done[done["wind_speed_mps"] == u]
    for ax, stat in zip(fig.subplots(1, 2), ("stat_max_N", "stat_min_N"), strict=True):
        all_v = at_u[stat].to_numpy(dtype=float)
        all_v = all_v[np.isfinite(all_v)]
        crit = crits.get(stat)
        if all_v.size == 0:
            _no_data(ax)
        else:
            lo, hi = all_v.min(), all_v.max()
            if crit is not None:
                lo, hi = min(lo, crit.limit), max(hi, crit.limit)
            pad = 0.25 * (hi - lo) + 1.0
            grid = np.linspace(lo - pad, hi + pad, 400)
            for k, (i, g) in enumerate(at_u.groupby("turbulence_intensity", sort=True)):
                for p, gp in g.groupby("pantograph", sort=True):
                    v = gp[stat].to_numpy(dtype=float)
                    d = density(v, grid)
                    name = f"I = {100 * i:g} %" + (
                        f", pantograph {p}" if len(_pantographs(tables)) > 1 else ""
                    )
                    if d is None:  # fewer than 2 values or no spread: mark the value(s)
                        ax.plot(v, np.zeros_like(v), "|", ms=20, color=f"C{k}", label=name)
                    else:
                        ax.plot(
                            grid,
                            d,
                            color=f"C{k}",
                            ls=("-", "--", ":", "-.")[int(p) % 4],
                            label=f"{name} (n = {v.size})",
                        )
        _limit_line(ax, crit, horizontal=False)
        ax.set_xlabel(f"{stat} [N]")
        ax.set_ylabel("probability density [1/N]")
        ax.set_title(STATISTIC_LABELS[stat][0])
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.text(0.5, 0.01, "Gaussian kernel density estimates, Scott's rule bandwidth.", ha="center")
    return title, fig


def _histories(store: Any, tables: CampaignTables) -> tuple[str, Figure]:
    title = "Example contact-force histories, lowest and highest intensity (paper Fig. 16)"
    fig = _figure(title)
    speeds = _speeds(tables)
    done = _done(tables)
    axes = fig.subplots(max(len(speeds), 1), 1, squeeze=False)[:, 0]
    for ax, u in zip(axes, speeds, strict=False):
        at_u = done[done["wind_speed_mps"] == u]
        if at_u.empty:
            _no_data(ax)
        picks = sorted(at_u["turbulence_intensity"].unique())
        picks = picks[:1] + picks[-1:] if len(picks) > 1 else picks
        for k, i in enumerate(picks):
            job = at_u[at_u["turbulence_intensity"] == i].sort_values("realisation").iloc[0]
            try:
                result = store.load_result(job["job_id"])
                filtered = filtered_contact_force(result, tables.settings)
            except (OSError, KeyError, ValueError):
                continue
            for p in range(result.n_pantographs):
                w = result.window_mask(p)
                x = result.pantograph_x[p, w]
                ax.plot(x, result.contact_force[p, w], color=f"C{k}", lw=0.4, alpha=0.35)
                ax.plot(
                    x,
                    filtered[p, w],
                    color=f"C{k}",
                    lw=1.0,
                    label=f"I = {100 * i:g} % ({job['job_id']}, pantograph {p})",
                )
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_title(
            f"U = {u:g} m/s (thin: raw, thick: filtered {tables.settings.filter_cutoff_hz:g} Hz)"
        )
        ax.set_xlabel("pantograph position x [m]")
        ax.set_ylabel("contact force [N]")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="upper right")
    fig.subplots_adjust(left=0.07, right=0.97, bottom=0.08, top=0.9, hspace=0.4)
    return title, fig


def _exceedance(tables: CampaignTables) -> tuple[str, Figure]:
    title = "Exceedance probability against turbulence intensity"
    fig = _figure(title)
    s = tables.settings
    summary = tables.summary
    multi = len(_pantographs(tables)) > 1
    variants = _variants(tables)
    axes = fig.subplots(2, 2).ravel()
    for ax, crit in zip(axes, criteria(s), strict=True):
        rows = summary[(summary["statistic"] == crit.statistic) & (summary["n"] > 0)]
        keys = ["wind_speed_mps", "variant", "pantograph"]
        for k, ((u, v, p), g) in enumerate(rows.groupby(keys, sort=False, dropna=False)):
            g = g.sort_values("turbulence_intensity")
            x = 100 * g["turbulence_intensity"].to_numpy(dtype=float)
            label = _group_label(v, p, len(variants) > 1, multi)
            name = f"U = {u:g} m/s" + (f", {label}" if label else "")
            style = ("o-", "s--", "^:", "d-.")[variants.index(str(v)) % 4 if str(v) in variants
                                               else 0]
            ax.plot(x, 100 * g["exceedance_probability"], style, color=f"C{k}", label=name)
            ax.fill_between(
                x, 100 * g["ci_low"], 100 * g["ci_high"], color=f"C{k}", alpha=0.2, lw=0
            )
        if rows.empty:
            _no_data(ax)
        ax.set_ylim(-2, 102)
        ax.set_title(f"P({crit.statistic} {crit.violation_text})", fontsize=10)
        ax.set_xlabel("turbulence intensity I [%]")
        ax.set_ylabel("exceedance probability [%]")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.text(
        0.5,
        0.01,
        f"Bands: {100 * s.confidence_level:g} % {s.confidence_method} binomial confidence "
        "intervals; points: share of realisations.",
        ha="center",
    )
    fig.subplots_adjust(left=0.07, right=0.97, bottom=0.1, top=0.9, hspace=0.35, wspace=0.2)
    return title, fig


def _table_rows(tables: CampaignTables) -> list[list[str]]:
    summary = tables.summary
    crits = criteria(tables.settings)
    rows = []
    order = {v: k for k, v in enumerate(_variants(tables))}
    keys = ["wind_speed_mps", "turbulence_intensity", "pantograph", "variant"]
    groups = sorted(summary.groupby(keys, sort=False, dropna=False),
                    key=lambda kg: (kg[0][0], kg[0][1], -1 if pd.isna(kg[0][2]) else kg[0][2],
                                    order.get(kg[0][3], 0)))
    for (u, i, p, variant), g in groups:
        by = g.set_index("statistic")
        first = by.iloc[0]
        row = [
            f"{u:g}",
            f"{100 * i:g}",
            str(variant),
            "-" if pd.isna(p) else str(p),
            f"{first['n_done']}/{first['n_jobs']}",
        ]
        for stat in ("mean_N", "std_N", "stat_max_N", "stat_min_N"):
            r = by.loc[stat]
            row.append("-" if r["n"] == 0 else f"{r['median']:.1f} [{r['q1']:.1f}, {r['q3']:.1f}]")
        for c in crits:
            r = by.loc[c.statistic]
            p_text = _pct(r["exceedance_probability"])
            ci_text = f"[{_pct(r['ci_low'])}, {_pct(r['ci_high'])}]"
            row.append("-" if r["n"] == 0 else f"{p_text} {ci_text}")
        rows.append(row)
    return rows


def _table_pages(tables: CampaignTables) -> Iterator[tuple[str, Figure]]:
    crits = criteria(tables.settings)
    header = [
        "U [m/s]",
        "I [%]",
        "variant",
        "panto",
        "done/jobs",
        "mean [N]",
        "std [N]",
        "stat max [N]",
        "stat min [N]",
        *[f"P({_SHORT[c.statistic]} {c.violation_text}) %" for c in crits],
    ]
    widths = [0.045, 0.04, 0.07, 0.04, 0.055] + [0.105] * 4 + [0.085] * len(crits)
    rows = _table_rows(tables)
    n_pages = max(1, -(-len(rows) // TABLE_ROWS_PER_PAGE))
    for k in range(n_pages):
        title = f"Table of results ({k + 1}/{n_pages})"
        fig = _figure(title)
        ax = fig.add_axes((0.02, 0.08, 0.96, 0.82))
        ax.axis("off")
        chunk = rows[k * TABLE_ROWS_PER_PAGE : (k + 1) * TABLE_ROWS_PER_PAGE]
        if chunk:
            t = ax.table(
                cellText=chunk,
                colLabels=header,
                colWidths=widths,
                loc="upper center",
                cellLoc="center",
            )
            t.auto_set_font_size(False)
            t.set_fontsize(7)
            t.scale(1.0, 1.25)
        else:
            _no_data(ax, "no jobs")
        level, method = tables.settings.confidence_level, tables.settings.confidence_method
        fig.text(
            0.5,
            0.03,
            "Forces: median [first quartile, third quartile] over the done realisations. "
            f"P: share of realisations violating the criterion [{100 * level:g} % {method} "
            "interval], in %. All numbers in the summary CSV.",
            ha="center",
            fontsize=8,
        )
        yield title, fig
