"""Campaign tables: one row per job (and pantograph), and the summary per (U, I, pantograph,
statistic). Works on any object with the campaign store's read API (docs/interfaces.md):
``.campaign``, ``.fingerprint``, ``.jobs()``, ``.load_result(id)``, ``.load_statistics(id)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..errors import ConfigError
from ._ensemble import criteria, exceedance, spread
from ._sequential import CellDecision, cell_decision, prefix_rows
from ._settings import AssessmentSettings
from ._statistics import STATISTIC_KEYS, run_statistics
from ._verdict import VERDICT_COLUMNS, add_verdicts

#: ``stop_reason`` of a sequential cell whose prefix of done realisations ends at a failed one
#: (the campaign runner says the same).
FAILED_REALISATION = "failed realisation"

#: The variant made of the campaign file's own tables (pantowind.campaign.DEFAULT_VARIANT).
DEFAULT_VARIANT = "default"

#: Per-job CSV columns (docs/report.md); ``variant`` is ``default`` where the campaign has none.
JOB_COLUMNS = (
    "job_id",
    "wind_speed_mps",
    "turbulence_intensity",
    "variant",
    "realisation",
    "seed",
    "pantograph",
    "status",
    *STATISTIC_KEYS,
)

#: Summary CSV columns (one row per wind speed, intensity, variant, pantograph and statistic).
SUMMARY_COLUMNS = (
    "wind_speed_mps",
    "turbulence_intensity",
    "variant",
    "pantograph",
    "statistic",
    "n_jobs",
    "n_done",
    "n_failed",
    "n_missing",
    "n",
    "min",
    "q1",
    "median",
    "q3",
    "max",
    "mean",
    "limit",
    "violated_when",
    "n_exceed",
    "exceedance_probability",
    "ci_low",
    "ci_high",
    "ci_level",
    "ci_method",
    "kde_exceedance_probability",
    "reference",
    *VERDICT_COLUMNS,
)

STATISTIC_LABELS = {
    "mean_N": ("mean contact force", "N"),
    "std_N": ("standard deviation of contact force", "N"),
    "stat_max_N": ("statistical maximum (mean + 3 std)", "N"),
    "stat_min_N": ("statistical minimum (mean - 3 std)", "N"),
    "actual_max_N": ("actual maximum contact force", "N"),
    "actual_min_N": ("actual minimum contact force", "N"),
    "contact_loss_pct": ("contact loss", "%"),
    "max_support_uplift_m": ("maximum uplift at the steady arms", "m"),
    "head_range_m": ("range of head vertical motion", "m"),
    "max_lateral_deviation_m": ("maximum lateral deviation of the contact point", "m"),
    "max_head_uplift_m": ("maximum vertical uplift of the head", "m"),
}

#: Job statuses. The store gives done / failed / missing; a done job whose record cannot be read
#: becomes "unreadable", one whose record cannot be assessed (e.g. no sample inside the evaluation
#: window) "unassessable". Only "done" rows carry statistics.
NOT_DONE = ("failed", "missing", "unreadable", "unassessable")


@dataclass
class CampaignTables:
    """What :func:`collect` gathers: the two tables plus what the report needs besides."""

    jobs: pd.DataFrame
    summary: pd.DataFrame
    settings: AssessmentSettings
    problems: dict[str, str] = field(default_factory=dict)  # job_id -> why it has no statistics
    train_speed_mps: float | None = None
    #: (min, max) realisations of a sequential campaign (``[stopping] rule = "verdict"``), else None
    sequential: tuple[int, int] | None = None
    #: per (U, I, variant): the verdict rows and the prefix they use (see :func:`cell_decisions`)
    decisions: dict[tuple, CellDecision] = field(default_factory=dict)


def store_campaign(store: Any) -> tuple[Any, str]:
    """``(store.campaign, "")``, or ``(None, why)`` when the store's campaign file cannot be
    reloaded with this version of the code (the report still works, with default settings)."""
    try:
        return getattr(store, "campaign", None), ""
    except ConfigError as exc:
        return None, str(exc)


def store_settings(store: Any) -> AssessmentSettings:
    """The campaign's ``[assessment]`` settings if the store carries them, else the defaults."""
    s = getattr(store_campaign(store)[0], "assessment", None)
    return s if isinstance(s, AssessmentSettings) else AssessmentSettings()


def _same_filter(a: AssessmentSettings, b: AssessmentSettings) -> bool:
    return (a.filter_cutoff_hz, a.filter_order) == (b.filter_cutoff_hz, b.filter_order)


def _stored_statistics(store: Any, job_id: str, reference: str = "start") -> list[dict] | None:
    """The job's stored statistics with ``max_head_uplift_m`` from ``reference``; None when they
    must be computed from the histories (none stored, or stored before the head uplift was
    stored from every reference and ``reference`` is not ``"start"``)."""
    loader = getattr(store, "load_statistics", None)
    if loader is None:
        return None
    try:
        stats = loader(job_id)
    except (KeyError, FileNotFoundError, LookupError):
        return None
    if not stats or any(any(k not in s for k in STATISTIC_KEYS) for s in stats):
        return None
    key = f"max_head_uplift_{reference}_m"
    out = []
    for s in stats:
        if key in s:
            s = {**s, "max_head_uplift_m": s[key], "head_uplift_reference": reference}
        elif reference != "start" or s.get("head_uplift_reference", "start") != "start":
            return None
        out.append(s)
    return out


def collect(
    store: Any, settings: AssessmentSettings | None = None, *, recompute: bool | None = None
) -> CampaignTables:
    """Gather per-job statistics and build both tables (see :func:`campaign_tables`)."""
    campaign_settings = store_settings(store)
    settings = settings or campaign_settings
    if recompute is None:
        # stored statistics were computed with the campaign's filter; another filter needs the
        # histories
        recompute = not _same_filter(settings, campaign_settings)
    jobs = store.jobs().reset_index(drop=True)
    rows: list[dict] = []
    problems: dict[str, str] = {}
    for job in jobs.itertuples(index=False):
        base = {
            "job_id": job.job_id,
            "wind_speed_mps": float(job.wind_speed_mps),
            "turbulence_intensity": float(job.turbulence_intensity),
            "variant": str(getattr(job, "variant", DEFAULT_VARIANT)),
            "realisation": int(job.realisation),
            "seed": int(job.seed),
        }
        status = str(job.status)
        stats = None
        if status == "done":
            stats = None if recompute else _stored_statistics(
                store, job.job_id, settings.head_uplift_reference)
            if stats is None:
                try:
                    result = store.load_result(job.job_id)
                except (OSError, KeyError, ValueError) as exc:
                    status = "unreadable"
                    problems[job.job_id] = f"record cannot be read: {exc}"
                else:
                    try:
                        stats = run_statistics(result, settings)
                    except ConfigError:
                        raise  # a settings mistake (cut-off above Nyquist), not a job problem
                    except ValueError as exc:
                        status = "unassessable"
                        problems[job.job_id] = str(exc)
        elif status == "failed":
            error = getattr(job, "error", "")
            problems[job.job_id] = str(error) if isinstance(error, str) and error else "failed"
        if stats is not None and any(not np.isfinite(s["max_head_uplift_m"]) for s in stats):
            problems[job.job_id] = (
                "no contact-wire profile for head_uplift_reference = "
                f"{settings.head_uplift_reference!r} in the record: head uplift not assessed "
                "(NaN); use 'start' or run the job again")
        if stats is None:
            rows.append({**base, "pantograph": pd.NA, "status": status})
        else:
            for p, s in enumerate(stats):
                # the list is in pantograph order; the position is the index whatever the
                # stored "pantograph" value is
                rows.append(
                    {**base, "pantograph": p, "status": "done", **{k: s[k] for k in STATISTIC_KEYS}}
                )
    jobs_df = pd.DataFrame(rows, columns=list(JOB_COLUMNS))
    for col in ("realisation", "seed", "pantograph"):
        jobs_df[col] = jobs_df[col].astype("Int64")
    for col in STATISTIC_KEYS:
        jobs_df[col] = jobs_df[col].astype(float)
    order = {name: k for k, name in enumerate(variant_names(store, jobs_df))}
    jobs_df = jobs_df.assign(_v=jobs_df["variant"].map(order)).sort_values(
        ["wind_speed_mps", "turbulence_intensity", "_v", "realisation", "pantograph"],
        kind="stable",
        na_position="first",
    ).drop(columns="_v").reset_index(drop=True)
    sequential = sequential_limits(store)
    decisions = cell_decisions(jobs_df, settings, sequential)
    if sequential is not None:
        jobs_df[USED_COLUMN] = _used(jobs_df, decisions)
    summary = _summary(jobs_df, settings, list(order), decisions)
    speed = train_speed_of(store, jobs_df)
    if speed is not None:
        add_mean_reference(summary, settings, 3.6 * speed)
    return CampaignTables(jobs_df, summary, settings, problems, speed, sequential, decisions)


#: Column of the jobs table of a sequential campaign: the job is in its cell's verdict prefix.
USED_COLUMN = "used_for_verdict"
_CELL = ["wind_speed_mps", "turbulence_intensity", "variant"]


def sequential_limits(store: Any) -> tuple[int, int] | None:
    """``(min_realisations, max_realisations)`` when the store's campaign stops its cells on the
    verdict (``campaign.stopping.rule == "verdict"``; max = ``campaign.axes.realisations``), else
    None (a fixed campaign)."""
    campaign = store_campaign(store)[0]
    stopping = getattr(campaign, "stopping", None)
    if stopping is None or getattr(stopping, "rule", "none") != "verdict":
        return None
    return int(stopping.min_realisations), int(campaign.axes.realisations)


def cell_statistics(done: pd.DataFrame, contiguous: bool) -> list[list[dict]]:
    """Per realisation (in order), one dict of criterion statistics per pantograph, from the done
    rows of one cell; ``contiguous``: only the prefix 0, 1, ... without a gap."""
    keys = [c.statistic for c in criteria(AssessmentSettings())]
    out: list[list[dict]] = []
    for r, g in done.sort_values(["realisation", "pantograph"]).groupby("realisation", sort=True):
        if contiguous and r != len(out):
            break
        out.append([{k: float(v) for k, v in zip(keys, row, strict=True)}
                    for row in g[keys].itertuples(index=False)])
    return out


def cell_decisions(jobs_df: pd.DataFrame, settings: AssessmentSettings,
                   sequential: tuple[int, int] | None) -> dict[tuple, CellDecision]:
    """The verdict rows of every cell with a done job. Sequential: :func:`cell_decision` over the
    contiguous prefix of done realisations. Fixed: every done realisation at once, the fixed-n
    rules at error ``1 - verdict_confidence_level`` (stop_reason ``"fixed"``)."""
    alpha = 1.0 - settings.verdict_confidence_level
    out = {}
    for key, g in jobs_df.groupby(_CELL, sort=False):
        stats = cell_statistics(g[g["status"] == "done"], contiguous=sequential is not None)
        if sequential is None:
            rows = prefix_rows(stats, len(stats), settings, alpha, sequential=False)
            out[key] = CellDecision(len(stats), "fixed", rows)
        else:
            decision = cell_decision(stats, settings, min_realisations=sequential[0],
                                     max_realisations=sequential[1])
            if not decision.decided and _failed_at(g, len(stats)):
                # the prefix ends at a failed realisation: the cell cannot go on until it is run
                # again (``--retry-failed``)
                decision = dataclasses.replace(decision, stop_reason=FAILED_REALISATION)
            out[key] = decision
    return out


def _failed_at(cell_jobs: pd.DataFrame, realisation: int) -> bool:
    """True when realisation ``realisation`` of the cell's jobs is stored as failed."""
    at = cell_jobs[cell_jobs["realisation"] == realisation]
    return bool((at["status"] == "failed").any())


def _used(jobs_df: pd.DataFrame, decisions: dict[tuple, CellDecision]) -> pd.Series:
    n_used = jobs_df[_CELL].apply(lambda r: decisions[tuple(r)].n_used
                                  if tuple(r) in decisions else 0, axis=1)
    return (jobs_df["status"] == "done") & (jobs_df["realisation"].astype(float) < n_used)


def campaign_tables(
    store: Any, settings: AssessmentSettings | None = None, *, recompute: bool | None = None
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per-job and summary tables of a campaign store.

    Parameters
    ----------
    store : the campaign store (``pantowind.campaign.open_store(dir)``) or anything with its read
        API.
    settings : assessment settings; default: the campaign's ``[assessment]`` table
        (``store.campaign.assessment``) or :class:`AssessmentSettings` defaults.
    recompute : recompute the statistics from the recorded histories instead of using the ones
        stored with each job. Default: only when ``settings`` asks for another filter than the
        campaign's.

    Returns
    -------
    jobs_df : one row per done job and pantograph, one row per job that has no statistics (status
        failed / missing / unreadable / unassessable, pantograph and statistics empty); columns
        :data:`JOB_COLUMNS`.
    summary_df : one row per (wind speed, intensity, pantograph, statistic), columns
        :data:`SUMMARY_COLUMNS` (see docs/report.md); a (U, I) without any done job gets rows with
        empty pantograph and n = 0.
    """
    t = collect(store, settings, recompute=recompute)
    return t.jobs, t.summary


def variant_names(store: Any, jobs_df: pd.DataFrame | None = None) -> list[str]:
    """The campaign's variants in its order (``["default"]`` for a campaign without any)."""
    names = list(getattr(store, "variant_names", ()) or ())
    if jobs_df is not None and "variant" in jobs_df:
        names += [v for v in dict.fromkeys(jobs_df["variant"].astype(str)) if v not in names]
    return names or [DEFAULT_VARIANT]


def _summary(
    jobs_df: pd.DataFrame, settings: AssessmentSettings, variants: list[str] | None = None,
    decisions: dict[tuple, CellDecision] | None = None,
) -> pd.DataFrame:
    crits = {c.statistic: c for c in criteria(settings)}
    level, method = settings.confidence_level, settings.confidence_method
    out: list[dict] = []
    job_status = jobs_df.drop_duplicates("job_id")
    order = {v: k for k, v in enumerate(variants or variant_names(None, jobs_df))}
    groups = sorted(
        job_status.groupby(["wind_speed_mps", "turbulence_intensity", "variant"], sort=False),
        key=lambda g: (g[0][0], g[0][1], order.get(g[0][2], len(order))),
    )
    for (u, i, variant), group in groups:
        counts = {
            "n_jobs": len(group),
            "n_done": int((group["status"] == "done").sum()),
            "n_failed": int((group["status"] == "failed").sum()),
            "n_missing": int((group["status"] == "missing").sum()),
        }
        done = jobs_df[
            (jobs_df["wind_speed_mps"] == u)
            & (jobs_df["turbulence_intensity"] == i)
            & (jobs_df["variant"] == variant)
            & (jobs_df["status"] == "done")
        ]
        if USED_COLUMN in done:
            done = done[done[USED_COLUMN]]
        pantographs = sorted(done["pantograph"].dropna().unique().tolist()) or [pd.NA]
        for p in pantographs:
            sel = done[done["pantograph"] == p] if p is not pd.NA else done.iloc[0:0]
            for stat in STATISTIC_KEYS:
                values = sel[stat].to_numpy(dtype=float)
                row = {
                    "wind_speed_mps": u,
                    "turbulence_intensity": i,
                    "variant": variant,
                    "pantograph": p,
                    "statistic": stat,
                    **counts,
                    **spread(values),
                }
                c = crits.get(stat)
                if c is not None:
                    e = exceedance(values, c, level, method)
                    row.update(
                        limit=c.limit,
                        violated_when=c.violation_text,
                        n_exceed=e["n_exceed"],
                        exceedance_probability=e["probability"],
                        ci_low=e["ci_low"],
                        ci_high=e["ci_high"],
                        ci_level=level,
                        ci_method=method,
                        kde_exceedance_probability=e["kde_probability"],
                    )
                out.append(row)
    base = [c for c in SUMMARY_COLUMNS if c not in VERDICT_COLUMNS]
    summary = pd.DataFrame(out, columns=base)
    summary["pantograph"] = summary["pantograph"].astype("Int64")
    summary["n_exceed"] = summary["n_exceed"].astype("Int64")
    return add_verdicts(summary, settings, DEFAULT_VARIANT, decisions)


def add_mean_reference(
    summary: pd.DataFrame, settings: AssessmentSettings, speed_kmh: float
) -> None:
    """Fill ``reference`` of the mean_N rows with the EN 50367 target at ``speed_kmh``, in place."""
    summary.loc[summary["statistic"] == "mean_N", "reference"] = settings.mean_target_N(speed_kmh)


def train_speed_of(store: Any, jobs_df: pd.DataFrame) -> float | None:
    """Train speed [m/s] from the first readable done job's record (``attrs["train_speed"]``)."""
    for job_id in jobs_df.loc[jobs_df["status"] == "done", "job_id"].drop_duplicates()[:3]:
        try:
            v = store.load_result(job_id).attrs.get("train_speed")
        except (OSError, KeyError, ValueError):
            continue
        if isinstance(v, int | float) and np.isfinite(v) and v > 0:
            return float(v)
    return None
