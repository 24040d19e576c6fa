"""The verdict: one-sided Clopper-Pearson bounds against the binomial law they invert, the rule,
robustness across variants, and the verdict columns of the campaign summary."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from pantowind.assessment import (
    VERDICT_COLUMNS,
    AssessmentSettings,
    campaign_tables,
    realisations_to_accept,
    robustness,
    share_bounds,
    verdict,
    verdicts,
)

from .synthetic import make_store


@pytest.mark.parametrize("k,n", [(0, 10), (1, 10), (3, 10), (10, 10), (7, 200), (0, 59)])
def test_bounds_invert_the_binomial_tails(k, n):
    """low: P(X >= k | p = low) = 1 - level; high: P(X <= k | p = high) = 1 - level."""
    level = 0.95
    low, high = share_bounds(k, n, level)
    if k == 0:
        assert low == 0.0 and high == pytest.approx(1 - 0.05 ** (1 / n), rel=1e-9)
    else:
        assert stats.binom.sf(k - 1, n, low) == pytest.approx(0.05, rel=1e-7)
    if k == n:
        assert high == 1.0 and low == pytest.approx(0.05 ** (1 / n), rel=1e-9)
    else:
        assert stats.binom.cdf(k, n, high) == pytest.approx(0.05, rel=1e-7)


def add_variant(store, name: str, spread: float = 1.0) -> None:
    """Give the synthetic ``store`` a second variant ``name``: a copy of every job whose contact
    force deviates from its mean ``spread`` times as much (the file's jobs become ``default``)."""
    jobs = store.jobs_df
    twin = jobs.assign(job_id=jobs.job_id + f"-{name}", variant=name)
    store.jobs_df = pd.concat([jobs.assign(variant="default"), twin], ignore_index=True)
    for jid in jobs.job_id:
        r = store.results[jid]
        mean = r.contact_force.mean(axis=1, keepdims=True)
        store.results[jid + f"-{name}"] = dataclasses.replace(
            r, contact_force=mean + spread * (r.contact_force - mean))


def test_rule():
    assert realisations_to_accept(0.05, 0.95) == 59  # 0.95^59 = 0.0485 <= 0.05 < 0.95^58
    assert 0.95**59 <= 0.05 < 0.95**58
    assert verdict(0, 59)["verdict"] == "acceptable"
    assert verdict(0, 58)["verdict"] == "undecided"
    assert verdict(0, 10)["verdict"] == "undecided"
    assert verdict(3, 10)["verdict"] == "not acceptable"  # low = 0.087 > 0.05
    assert verdict(1, 10)["verdict"] == "undecided"  # low = 0.0051
    assert verdict(0, 0)["verdict"] == "no data"
    assert verdict(1, 100, allowed_share=0.1)["verdict"] == "acceptable"


def test_robustness_text():
    assert robustness({"default": "undecided"}) == "single variant"
    assert robustness({"default": "acceptable", "iso": "acceptable"}) == "robust"
    assert robustness({"default": "acceptable", "iso": "not acceptable", "b": "acceptable"}) == (
        "depends on: iso (not acceptable)")


def test_summary_verdict_columns_per_variant():
    """Two variants of the same synthetic store, the second with a doubled force spread: its
    stat max exceeds the limit far more often, so the verdicts differ and robustness names it."""
    store = make_store(speeds=(30.0,), intensities=(0.25,), n_realisations=30, seed=3)
    add_variant(store, "wide", spread=2.0)
    settings = AssessmentSettings(stat_max_limit_N=600.0)
    _, summary = campaign_tables(store, settings)
    assert list(summary.columns[-len(VERDICT_COLUMNS):]) == list(VERDICT_COLUMNS)
    assert set(summary["variant"]) == {"default", "wide"}
    table = verdicts(summary)
    row = table[(table.statistic == "stat_max_N")].set_index("variant")
    for variant in ("default", "wide"):
        r = row.loc[variant]
        expected = verdict(int(r["n_exceed"]), int(r["n"]), 0.05, 0.95)
        assert r["verdict"] == expected["verdict"]
        assert r["verdict_share_high"] == expected["high"]
    # sigma 70-130 N: stat max <= 580 N < 600 N in every default realisation; doubled: > 600 N
    assert row.loc["default", "n_exceed"] == 0 and row.loc["wide", "n_exceed"] == 30
    assert row.loc["default", "verdict"] == "undecided"  # 0 of 30 < 59 realisations
    assert row.loc["wide", "verdict"] == "not acceptable"
    assert (row["verdict_robustness"] == "depends on: wide (not acceptable)").all()
    lateral = table[(table.statistic == "max_lateral_deviation_m")]
    assert (lateral["verdict_robustness"] == "robust").all()  # the spread does not move y
    # non-criterion rows carry no verdict
    assert summary.loc[summary.statistic == "std_N", "verdict"].isna().all()
    assert np.isnan(summary.loc[summary.statistic == "std_N", "verdict_share_low"]).all()


def test_verdict_settings_never_enter_the_fingerprint():
    from pantowind.assessment import fingerprint_form

    base = fingerprint_form(AssessmentSettings())
    assert "verdict_allowed_share" not in base and "verdict_confidence_level" not in base
    assert base["stat_max_limit_N"] == 350.0 and base["__type__"] == "AssessmentSettings"
    set_ = fingerprint_form(AssessmentSettings(verdict_allowed_share=0.1,
                                               verdict_confidence_level=0.99,
                                               head_uplift_reference="start"))
    assert set_ == base
    # a limit changes the verdict's question, and does enter
    assert fingerprint_form(AssessmentSettings(stat_max_limit_N=400.0)) != base


def test_boxplot_and_exceedance_pages_show_every_variant():
    """The boxplot page draws one box per (I, variant) from that variant's own jobs (quartiles
    checked against numpy), and the exceedance page one line per (U, variant)."""
    from pantowind.assessment import collect
    from pantowind.assessment._report import _boxplots, _exceedance

    store = make_store(speeds=(30.0,), intensities=(0.15, 0.25), n_realisations=12, seed=5)
    add_variant(store, "wide", spread=2.0)
    tables = collect(store)
    _, fig = _boxplots(tables, "std_N", None, None)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["default", "wide"]
    boxes = list(ax.patches)
    assert len(boxes) == 4  # per variant, one box per intensity
    for k, variant in enumerate(("default", "wide")):
        for n, i in enumerate((0.15, 0.25)):
            v = tables.jobs[(tables.jobs.variant == variant)
                            & (tables.jobs.turbulence_intensity == i)].std_N
            y = boxes[2 * k + n].get_path().vertices[:, 1]
            q1, q3 = np.percentile(v, [25, 75])
            assert min(y) == pytest.approx(q1) and max(y) == pytest.approx(q3)
    wide = tables.jobs[tables.jobs.variant == "wide"].std_N.median()
    assert wide > 1.5 * tables.jobs[tables.jobs.variant == "default"].std_N.median()
    _, fig = _exceedance(tables)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["U = 30 m/s, default", "U = 30 m/s, wide"]


def test_verdict_pages_keep_blocks_whole_and_end_above_the_rule_text():
    """A (U, I) block (its variants and the 'every variant' row) never splits across pages, no
    page holds more than VERDICT_ROWS_PER_PAGE rows, and every table ends above the rule text."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from pantowind.assessment import collect
    from pantowind.assessment._report import VERDICT_ROWS_PER_PAGE, verdict_pages

    store = make_store(speeds=(20.0, 30.0), intensities=(0.09, 0.13, 0.17, 0.21, 0.25),
                       n_realisations=3, seed=7)
    add_variant(store, "b")
    pages = list(verdict_pages(collect(store)))
    assert len(pages) == 2  # 10 blocks of 3 rows, 6 blocks a page
    seen = []
    for _, fig in pages:
        FigureCanvasAgg(fig).draw()
        table = fig.axes[0].tables[0]
        texts = [[cell.get_text().get_text() for (r, c), cell in sorted(table.get_celld().items())
                  if r == row and c == 2] for row in range(1, 1 + VERDICT_ROWS_PER_PAGE)]
        variants = [t[0] for t in texts if t]
        assert len(variants) <= VERDICT_ROWS_PER_PAGE and len(variants) % 3 == 0
        assert variants[2::3] == ["every variant"] * (len(variants) // 3)
        seen += variants
        renderer = fig.canvas.get_renderer()
        table_bottom = fig.transFigure.inverted().transform(
            table.get_window_extent(renderer).get_points())[0, 1]
        rule = fig.texts[-1]
        rule_top = fig.transFigure.inverted().transform(
            rule.get_window_extent(renderer).get_points())[1, 1]
        assert table_bottom > rule_top
    assert seen.count("every variant") == 10


def test_verdict_page_cells_hold_their_text():
    """A long variant name and the long robustness text naming it (the variant's verdict
    differs: 3 lines at the page's wrap width) stay inside their cells: names are wrapped and
    rows are as tall as their text."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from pantowind.assessment import collect
    from pantowind.assessment._report import verdict_pages

    store = make_store(speeds=(30.0,), intensities=(0.25,), n_realisations=30, seed=3)
    name = "isotropic-en1991-turbulence-with-along-track-decay-8"
    add_variant(store, name, spread=2.0)
    tables = collect(store, AssessmentSettings(stat_max_limit_N=600.0))
    (_, fig), = verdict_pages(tables)
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    cells = fig.axes[0].tables[0].get_celld()
    texts = [cell.get_text().get_text() for cell in cells.values()]
    assert any(t.startswith("depends on: isotropic") and t.count("\n") >= 2 for t in texts)
    for cell in cells.values():
        if not cell.get_text().get_text():
            continue
        box = cell.get_window_extent(renderer)
        text = cell.get_text().get_window_extent(renderer)
        assert box.y0 <= text.y0 + 0.5 and text.y1 <= box.y1 + 0.5, cell.get_text().get_text()
        assert box.x0 <= text.x0 + 0.5 and text.x1 <= box.x1 + 0.5, cell.get_text().get_text()
