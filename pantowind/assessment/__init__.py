"""pantowind.assessment: EN 50317/50318 statistics, exceedance probabilities, PDF/CSV reports.

Public API (docs/interfaces.md, docs/report.md)::

    stats = run_statistics(result, settings=AssessmentSettings())   # list[dict], one per pantograph
    jobs_df, summary_df = campaign_tables(store)                      # DataFrames (CSV columns)
    verdicts(summary_df)        # per (U, I, variant, pantograph, criterion): share, bounds, verdict
    write_report(store, pdf="report.pdf", csv="jobs.csv", summary_csv="summary.csv")
"""

import importlib

#: Public name -> (submodule, name there); imported on first use (PEP 562), so that
#: reading an input file does not load the numerical kernels (numba, scipy) behind it.
_SOURCES = {
    "Criterion": ("._ensemble", "Criterion"),
    "binomial_interval": ("._ensemble", "binomial_interval"),
    "clopper_pearson_interval": ("._ensemble", "clopper_pearson_interval"),
    "criteria": ("._ensemble", "criteria"),
    "density": ("._ensemble", "density"),
    "exceedance": ("._ensemble", "exceedance"),
    "spread": ("._ensemble", "spread"),
    "wilson_interval": ("._ensemble", "wilson_interval"),
    "FAMILIES": ("._parametric", "FAMILIES"),
    "distribution_check": ("._parametric", "distribution_check"),
    "exceedance_bounds": ("._parametric", "exceedance_bounds"),
    "parametric_assessment": ("._parametric", "parametric_assessment"),
    "tolerance_factor": ("._parametric", "tolerance_factor"),
    "MIN_DENSITY_N": ("._report", "MIN_DENSITY_N"),
    "NoCompletedJob": ("._report", "NoCompletedJob"),
    "Report": ("._report", "Report"),
    "report_figures": ("._report", "report_figures"),
    "write_report": ("._report", "write_report"),
    "CellDecision": ("._sequential", "CellDecision"),
    "cell_decision": ("._sequential", "cell_decision"),
    "look_alphas": ("._sequential", "look_alphas"),
    "look_schedule": ("._sequential", "look_schedule"),
    "sequence_bounds": ("._sequential", "sequence_bounds"),
    "sequential_binomial_verdict": ("._sequential", "sequential_binomial_verdict"),
    "AssessmentSettings": ("._settings", "AssessmentSettings"),
    "DEFAULT_FAMILIES": ("._settings", "DEFAULT_FAMILIES"),
    "HEAD_UPLIFT_REFERENCES": ("._settings", "HEAD_UPLIFT_REFERENCES"),
    "VERDICT_METHODS": ("._settings", "VERDICT_METHODS"),
    "fingerprint_form": ("._settings", "fingerprint_form"),
    "read_assessment_settings": ("._settings", "read_assessment_settings"),
    "RUN_STATISTICS_KEYS": ("._statistics", "RUN_STATISTICS_KEYS"),
    "STATISTIC_KEYS": ("._statistics", "STATISTIC_KEYS"),
    "filter_gain": ("._statistics", "filter_gain"),
    "filtered_contact_force": ("._statistics", "filtered_contact_force"),
    "head_uplift": ("._statistics", "head_uplift"),
    "lowpass_filter": ("._statistics", "lowpass_filter"),
    "run_statistics": ("._statistics", "run_statistics"),
    "JOB_COLUMNS": ("._tables", "JOB_COLUMNS"),
    "SUMMARY_COLUMNS": ("._tables", "SUMMARY_COLUMNS"),
    "campaign_tables": ("._tables", "campaign_tables"),
    "collect": ("._tables", "collect"),
    "VERDICTS": ("._verdict", "VERDICTS"),
    "VERDICT_COLUMNS": ("._verdict", "VERDICT_COLUMNS"),
    "add_verdicts": ("._verdict", "add_verdicts"),
    "realisations_to_accept": ("._verdict", "realisations_to_accept"),
    "robustness": ("._verdict", "robustness"),
    "share_bounds": ("._verdict", "share_bounds"),
    "verdict": ("._verdict", "verdict"),
    "verdicts": ("._verdict", "verdicts"),
}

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


def __getattr__(name: str):
    source = _SOURCES.get(name)
    if source is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(source[0], __name__), source[1])
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
