"""pantowind.assessment: EN 50317/50318 statistics, exceedance probabilities, PDF/CSV reports.

Public API (docs/interfaces.md, docs/report.md)::

    stats = run_statistics(result, settings=AssessmentSettings())   # list[dict], one per pantograph
    jobs_df, summary_df = campaign_tables(store)                      # DataFrames (CSV columns)
    verdicts(summary_df)        # per (U, I, variant, pantograph, criterion): share, bounds, verdict
    write_report(store, pdf="report.pdf", csv="jobs.csv", summary_csv="summary.csv")
"""

from ._ensemble import (
    Criterion,
    binomial_interval,
    clopper_pearson_interval,
    criteria,
    density,
    exceedance,
    spread,
    wilson_interval,
)
from ._report import MIN_DENSITY_N, NoCompletedJob, Report, report_figures, write_report
from ._settings import (
    HEAD_UPLIFT_REFERENCES,
    AssessmentSettings,
    fingerprint_form,
    read_assessment_settings,
)
from ._statistics import (
    RUN_STATISTICS_KEYS,
    STATISTIC_KEYS,
    filter_gain,
    filtered_contact_force,
    head_uplift,
    lowpass_filter,
    run_statistics,
)
from ._tables import JOB_COLUMNS, SUMMARY_COLUMNS, campaign_tables, collect
from ._verdict import (
    VERDICT_COLUMNS,
    VERDICTS,
    add_verdicts,
    realisations_to_accept,
    robustness,
    share_bounds,
    verdict,
    verdicts,
)

__all__ = [
    "AssessmentSettings",
    "Criterion",
    "JOB_COLUMNS",
    "MIN_DENSITY_N",
    "NoCompletedJob",
    "Report",
    "SUMMARY_COLUMNS",
    "campaign_tables",
    "collect",
    "report_figures",
    "write_report",
    "binomial_interval",
    "clopper_pearson_interval",
    "criteria",
    "density",
    "exceedance",
    "spread",
    "wilson_interval",
    "RUN_STATISTICS_KEYS",
    "STATISTIC_KEYS",
    "filter_gain",
    "filtered_contact_force",
    "head_uplift",
    "HEAD_UPLIFT_REFERENCES",
    "lowpass_filter",
    "read_assessment_settings",
    "run_statistics",
    "VERDICTS",
    "VERDICT_COLUMNS",
    "add_verdicts",
    "fingerprint_form",
    "realisations_to_accept",
    "robustness",
    "share_bounds",
    "verdict",
    "verdicts",
]
