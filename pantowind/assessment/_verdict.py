"""The verdict per (U, I, variant) and criterion: the share of realisations that violate the
criterion, its one-sided Clopper-Pearson bounds, a plain verdict and its robustness across the
campaign's variants. The rule is written out in ``docs/report.md`` ("The verdict").
"""

from __future__ import annotations

from typing import Any

import pandas as pd
from scipy import stats as sps

from ._settings import AssessmentSettings

ACCEPTABLE = "acceptable"
NOT_ACCEPTABLE = "not acceptable"
UNDECIDED = "undecided"
NO_DATA = "no data"
#: Every verdict, in the order of the report's legend.
VERDICTS = (ACCEPTABLE, NOT_ACCEPTABLE, UNDECIDED, NO_DATA)

#: Columns the verdict adds to the summary (criterion rows; empty for the other statistics).
VERDICT_COLUMNS = (
    "verdict_allowed_share",
    "verdict_confidence_level",
    "verdict_share_low",
    "verdict_share_high",
    "verdict",
    "verdict_robustness",
    "verdict_method",
    "n_used",
    "stop_reason",
    "verdict_fallback",
    "parametric_family",
    "parametric_exceedance_probability",
    "parametric_p_low",
    "parametric_p_high",
    "parametric_alpha",
    "tolerance_bound",
)
#: Numeric verdict columns (the others hold text).
_NUMERIC = ("verdict_allowed_share", "verdict_confidence_level", "verdict_share_low",
            "verdict_share_high", "n_used", "parametric_exceedance_probability",
            "parametric_p_low", "parametric_p_high", "parametric_alpha", "tolerance_bound")
#: Summary column <- key of a :class:`pantowind.assessment.CellDecision` row.
_FROM_ROW = {
    "verdict_share_low": "share_low",
    "verdict_share_high": "share_high",
    "verdict": "verdict",
    "verdict_method": "verdict_method",
    "verdict_fallback": "fallback",
    "parametric_family": "family",
    "parametric_exceedance_probability": "p_fit",
    "parametric_p_low": "p_low",
    "parametric_p_high": "p_high",
    "parametric_alpha": "alpha_parametric",
    "tolerance_bound": "tolerance_bound",
}


def share_bounds(k: int, n: int, level: float) -> tuple[float, float]:
    """One-sided Clopper-Pearson bounds of a binomial proportion at confidence ``level`` each:
    ``P(p >= low) >= level`` and ``P(p <= high) >= level`` (beta quantiles; k = 0 gives low = 0,
    k = n gives high = 1; n = 0 gives (0, 1))."""
    if not (0 <= k <= n):
        raise ValueError(f"expected 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return 0.0, 1.0
    a = 1.0 - level
    low = 0.0 if k == 0 else float(sps.beta.ppf(a, k, n - k + 1))
    high = 1.0 if k == n else float(sps.beta.ppf(1.0 - a, k + 1, n - k))
    return low, high


def verdict(k: int, n: int, allowed_share: float = 0.05, level: float = 0.95) -> dict[str, Any]:
    """The verdict on one criterion from ``k`` violating realisations out of ``n``.

    ``acceptable`` when the upper bound of the violating share is at most ``allowed_share``,
    ``not acceptable`` when its lower bound exceeds ``allowed_share``, ``undecided`` otherwise
    (more realisations would decide), ``no data`` when n = 0. Bounds: :func:`share_bounds` at
    ``level``. Returns ``share`` (k/n, NaN for n = 0), ``low``, ``high``, ``verdict``.
    """
    low, high = share_bounds(k, n, level)
    if n == 0:
        v = NO_DATA
    elif high <= allowed_share:
        v = ACCEPTABLE
    elif low > allowed_share:
        v = NOT_ACCEPTABLE
    else:
        v = UNDECIDED
    return {"share": k / n if n else float("nan"), "low": low, "high": high, "verdict": v}


def realisations_to_accept(allowed_share: float = 0.05, level: float = 0.95) -> int:
    """Fewest realisations with no violation that give ``acceptable``: the smallest n with
    ``(1 - allowed_share)^n <= 1 - level`` (59 for 5 % at 95 %)."""
    import math

    return int(math.ceil(math.log(1.0 - level) / math.log(1.0 - allowed_share) - 1e-12))


def robustness(verdicts: dict[str, str], default: str = "default") -> str:
    """``"robust"`` when every variant has the default's verdict, else ``"depends on: NAME
    (verdict), ..."`` listing the variants that differ; ``"single variant"`` with one."""
    if len(verdicts) < 2:
        return "single variant"
    base = verdicts.get(default, next(iter(verdicts.values())))
    differ = [f"{name} ({v})" for name, v in verdicts.items() if v != base]
    return "robust" if not differ else "depends on: " + ", ".join(differ)


def add_verdicts(summary: pd.DataFrame, settings: AssessmentSettings,
                 default: str = "default", decisions: dict | None = None) -> pd.DataFrame:
    """``summary`` (the campaign summary table) with :data:`VERDICT_COLUMNS` filled for every
    criterion row (those with a ``limit``); returned as a new frame.

    ``decisions`` maps ``(U, I, variant)`` to the cell's
    :class:`pantowind.assessment.CellDecision` (:func:`pantowind.assessment.collect` makes them:
    the sequential or the fixed rule, binomial or parametric); a cell not in it gets the fixed
    binomial rule from its ``n`` and ``n_exceed``."""
    out = summary.copy()
    for col in VERDICT_COLUMNS:
        out[col] = (float("nan") if col in _NUMERIC
                    else pd.Series([pd.NA] * len(out), dtype="object", index=out.index))
    crit = out["limit"].notna()
    share, level = settings.verdict_allowed_share, settings.verdict_confidence_level
    rows = _decision_rows(decisions or {})
    for idx in out.index[crit]:
        n = int(out.at[idx, "n"])
        k = int(out.at[idx, "n_exceed"]) if n else 0
        out.at[idx, "verdict_allowed_share"] = share
        out.at[idx, "verdict_confidence_level"] = level
        cell = tuple(out.loc[idx, ["wind_speed_mps", "turbulence_intensity", "variant"]])
        got = rows.get((*cell, out.at[idx, "pantograph"], out.at[idx, "statistic"]))
        if got is None and cell in (decisions or {}):  # a cell without any done realisation
            d = decisions[cell]
            out.at[idx, "verdict"] = NO_DATA if n == 0 else UNDECIDED
            out.at[idx, "verdict_share_low"], out.at[idx, "verdict_share_high"] = 0.0, 1.0
            out.at[idx, "verdict_method"] = "binomial"
            out.at[idx, "n_used"] = d.n_used
            out.at[idx, "stop_reason"] = d.stop_reason
            continue
        if got is None:
            v = verdict(k, n, share, level)
            out.at[idx, "verdict_share_low"] = v["low"]
            out.at[idx, "verdict_share_high"] = v["high"]
            out.at[idx, "verdict"] = v["verdict"]
            out.at[idx, "verdict_method"] = "binomial"
            out.at[idx, "n_used"] = n
            out.at[idx, "stop_reason"] = "fixed"
            continue
        row, decision = got
        for col, key in _FROM_ROW.items():
            out.at[idx, col] = row[key]
        out.at[idx, "n_used"] = decision.n_used
        out.at[idx, "stop_reason"] = decision.stop_reason
    keys = ["wind_speed_mps", "turbulence_intensity", "pantograph", "statistic"]
    rows = out[crit]
    for _, g in rows.groupby(keys, sort=False, dropna=False):
        r = robustness(dict(zip(g["variant"], g["verdict"], strict=True)), default)
        out.loc[g.index, "verdict_robustness"] = r
    return out


def _decision_rows(decisions: dict) -> dict:
    """(U, I, variant, pantograph, statistic) -> (row, decision)."""
    return {(*cell, row["pantograph"], row["statistic"]): (row, d)
            for cell, d in decisions.items() for row in d.rows}


def verdicts(summary: pd.DataFrame, settings: AssessmentSettings | None = None) -> pd.DataFrame:
    """The verdict table: one row per (U, I, variant, pantograph, criterion) with ``n``,
    ``n_exceed``, ``share``, the bounds, ``verdict`` and ``verdict_robustness``.

    ``summary`` is the summary table of :func:`pantowind.assessment.campaign_tables`; if it has
    no verdict columns yet they are computed with ``settings`` (default: the defaults)."""
    if "verdict" not in summary:
        summary = add_verdicts(summary, settings or AssessmentSettings())
    rows = summary[summary["limit"].notna()]
    cols = ["wind_speed_mps", "turbulence_intensity", "variant", "pantograph", "statistic",
            "limit", "violated_when", "n", "n_exceed", "exceedance_probability",
            *VERDICT_COLUMNS]
    return rows[cols].rename(columns={"exceedance_probability": "share"}).reset_index(drop=True)
