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
from ._parametric import (
    FAMILIES,
    distribution_check,
    exceedance_bounds,
    parametric_assessment,
    tolerance_factor,
)
from ._report import Report, report_figures, write_report
from ._sequential import (
    CellDecision,
    cell_decision,
    look_alphas,
    look_schedule,
    sequence_bounds,
    sequential_binomial_verdict,
)
from ._settings import (
    DEFAULT_FAMILIES,
    HEAD_UPLIFT_REFERENCES,
    VERDICT_METHODS,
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
    "CellDecision",
    "DEFAULT_FAMILIES",
    "FAMILIES",
    "VERDICT_METHODS",
    "cell_decision",
    "distribution_check",
    "exceedance_bounds",
    "look_alphas",
    "look_schedule",
    "parametric_assessment",
    "sequence_bounds",
    "sequential_binomial_verdict",
    "tolerance_factor",
    "AssessmentSettings",
    "Criterion",
    "JOB_COLUMNS",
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
