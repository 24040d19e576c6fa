"""Campaign tables, the PDF report and the CLI, on fake and real (synthetic-executor) stores."""

from __future__ import annotations

import re
import shutil
import subprocess
import warnings

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from matplotlib.backends.backend_agg import FigureCanvasAgg
from scipy import stats as sps

from pantowind.assessment import (
    JOB_COLUMNS,
    SUMMARY_COLUMNS,
    AssessmentSettings,
    campaign_tables,
    collect,
    report_figures,
    run_statistics,
    write_report,
)
from pantowind.assessment._report import findings
from pantowind.cli import main

from .synthetic import make_store

# The per-job CSV header: the columns in their documented order, ``variant`` right after
# ``turbulence_intensity`` (docs/report.md).
ISSUE_7_JOB_HEADER = (
    "job_id, wind_speed_mps, turbulence_intensity, variant, realisation, seed, pantograph, status, "
    "mean_N, "
    "std_N, stat_max_N, stat_min_N, actual_max_N, actual_min_N, contact_loss_pct, "
    "max_support_uplift_m, head_range_m, max_lateral_deviation_m, max_head_uplift_m"
)
STATS = (
    "mean_N std_N stat_max_N stat_min_N actual_max_N actual_min_N contact_loss_pct "
    "max_support_uplift_m head_range_m max_lateral_deviation_m max_head_uplift_m"
).split()


@pytest.fixture(scope="module")
def incomplete_store():
    # 2 speeds x 3 intensities x 6 realisations; jobs 3 and 7 failed, 10 and 11 missing
    return make_store(failed=(3, 7), missing=(10, 11), store_statistics=True)


def test_job_csv_columns_exactly_as_issue(tmp_path, incomplete_store):
    jobs, _ = campaign_tables(incomplete_store)
    assert list(jobs.columns) == [c.strip() for c in ISSUE_7_JOB_HEADER.split(",")]
    assert list(JOB_COLUMNS) == list(jobs.columns)
    write_report(incomplete_store, pdf=None, csv=tmp_path / "jobs.csv", summary_csv=None)
    header = (tmp_path / "jobs.csv").read_text().splitlines()[0]
    assert header == ISSUE_7_JOB_HEADER.replace(", ", ",")
    back = pd.read_csv(tmp_path / "jobs.csv")
    assert len(back) == 36  # one row per job (one pantograph)
    assert back["status"].value_counts().to_dict() == {"done": 32, "failed": 2, "missing": 2}
    not_done = back[back["status"] != "done"]
    assert not_done[STATS + ["pantograph"]].isna().all().all()
    done = back[back["status"] == "done"]
    assert done[STATS].notna().all().all()


def test_stored_statistics_are_used_and_recompute_reads_histories(incomplete_store):
    store = make_store(speeds=(25.0,), intensities=(0.1,), n_realisations=4, store_statistics=True)
    first = store.jobs_df.job_id[0]
    store.statistics[first] = [dict(store.statistics[first][0], mean_N=999.0)]
    store.loads = 0
    jobs, _ = campaign_tables(store)
    assert jobs.loc[jobs.job_id == first, "mean_N"].item() == 999.0
    assert store.loads <= 1  # only the train speed for the EN 50367 reference
    jobs, _ = campaign_tables(store, recompute=True)
    expected = run_statistics(store.results[first])[0]["mean_N"]
    assert jobs.loc[jobs.job_id == first, "mean_N"].item() == pytest.approx(expected, rel=1e-12)
    # another filter than the campaign's: recomputed without being asked
    jobs, _ = campaign_tables(store, AssessmentSettings(filter_cutoff_hz=10.0))
    assert jobs.loc[jobs.job_id == first, "mean_N"].item() != 999.0


def test_summary_rows_spread_and_exceedance(incomplete_store):
    jobs, summary = campaign_tables(incomplete_store)
    assert list(summary.columns) == list(SUMMARY_COLUMNS)
    assert len(summary) == 2 * 3 * 1 * 11  # (U, I, pantograph, statistic)
    assert not summary.duplicated(
        ["wind_speed_mps", "turbulence_intensity", "pantograph", "statistic"]
    ).any()
    # U = 20, I = 0.09 has jobs 0..5 with job 3 failed
    rows = summary[(summary.wind_speed_mps == 20.0) & (summary.turbulence_intensity == 0.09)]
    assert rows[["n_jobs", "n_done", "n_failed", "n_missing"]].iloc[0].tolist() == [6, 5, 1, 0]
    v = jobs[(jobs.wind_speed_mps == 20.0) & (jobs.turbulence_intensity == 0.09)]
    v = v[v.status == "done"]["stat_max_N"].to_numpy()
    r = rows.set_index("statistic").loc["stat_max_N"]
    assert r["n"] == 5
    np.testing.assert_allclose(
        r[["min", "q1", "median", "q3", "max"]].to_numpy(dtype=float),
        [v.min(), *np.percentile(v, [25, 50, 75]), v.max()],
        rtol=1e-12,
    )
    assert r["n_exceed"] == np.count_nonzero(v > 350.0)
    assert r["limit"] == 350.0 and r["violated_when"] == "> 350" and r["ci_method"] == "wilson"
    assert r["exceedance_probability"] == pytest.approx(np.count_nonzero(v > 350.0) / 5)
    assert pd.isna(rows.set_index("statistic").loc["std_N", "limit"])  # no criterion
    # EN 50367 reference at 105 m/s = 378 km/h on the mean rows: 0.00097 * 378^2 + 70
    means = summary[summary.statistic == "mean_N"]["reference"]
    np.testing.assert_allclose(means.to_numpy(dtype=float), 0.00097 * 378.0**2 + 70.0, rtol=1e-9)


def test_summary_exceedance_against_known_ensemble():
    """Stored statistical maxima at the (i + 1/2)/n quantiles of N(300, 40): the summary's
    exceedance of 350 N is within 1/n of 1 - Phi(1.25), its interval covers it."""
    n = 200
    store = make_store(
        speeds=(30.0,), intensities=(0.21,), n_realisations=n, nt=400, store_statistics=True
    )
    u = (np.arange(n) + 0.5) / n
    values = sps.norm.ppf(u, 300.0, 40.0)
    for job_id, value in zip(
        store.jobs_df.job_id, np.random.default_rng(0).permutation(values), strict=True
    ):
        store.statistics[job_id] = [dict(store.statistics[job_id][0], stat_max_N=value)]
    _, summary = campaign_tables(store)
    r = summary.set_index("statistic").loc["stat_max_N"]
    p = sps.norm.sf(1.25)
    assert r["n"] == n and abs(r["exceedance_probability"] - p) <= 1 / n
    assert r["ci_low"] < p < r["ci_high"]
    # the cover's findings quote it
    k = int(r["n_exceed"])
    lines = findings(collect(store))
    line = next(x for x in lines if x.strip().startswith("statistical maximum > 350 N"))
    assert f"U = 30 m/s: violated from I = 21 %, {k} of {n} realisations (" in line


def test_all_failed_intensity_still_has_summary_rows():
    store = make_store(
        speeds=(20.0,), intensities=(0.1, 0.2), n_realisations=3, failed=(3, 4), missing=(5,)
    )
    jobs, summary = campaign_tables(store)
    rows = summary[summary.turbulence_intensity == 0.2]
    assert len(rows) == 11
    assert (rows["n"] == 0).all() and rows["pantograph"].isna().all()
    assert rows[["n_jobs", "n_done", "n_failed", "n_missing"]].iloc[0].tolist() == [3, 0, 2, 1]


def test_two_pantographs_get_rows_of_their_own():
    store = make_store(speeds=(20.0,), intensities=(0.1, 0.2), n_realisations=3, n_p=2, failed=(1,))
    jobs, summary = campaign_tables(store)
    assert len(jobs) == 5 * 2 + 1
    assert sorted(jobs["pantograph"].dropna().unique()) == [0, 1]
    assert len(summary) == 2 * 2 * 11


# ------------------------------------------------------------- a real store, the CLI, the PDF
CAMPAIGN = """\
[campaign]
name = "synthetic-report"
description = "assessment tests"

[model]
samples = 600
fail_speeds = [30.0]

[wind]
mean_speeds = [20.0, 30.0]
turbulence_intensities = [0.1, 0.2]
realisations = 3
base_seed = 11
common_random_numbers = false

[assessment]
stat_max_limit_N = 450
"""
EXECUTOR = "tests.assessment.executor:SyntheticExecutor"


@pytest.fixture(scope="module")
def real_store(tmp_path_factory):
    """A real campaign store written by ``run_campaign`` with the synthetic executor: 12 jobs,
    some of the 30 m/s ones failed; one done record is then removed, so that job is missing."""
    mp = pytest.MonkeyPatch()
    mp.setenv("PANTOWIND_CAMPAIGN_EXECUTOR", EXECUTOR)
    from pantowind.campaign import load_campaign, open_store, run_campaign

    d = tmp_path_factory.mktemp("real")
    (d / "c.toml").write_text(CAMPAIGN)
    run_campaign(load_campaign(d / "c.toml"), d / "store", n_jobs=1, progress=False)
    jobs = open_store(d / "store").jobs()
    removed = jobs[(jobs.status == "done") & (jobs.wind_speed_mps == 20.0)].job_id.iloc[-1]
    (d / "store" / "jobs" / f"{removed}.h5").unlink()
    yield d / "store"
    mp.undo()


@pytest.fixture(scope="module")
def cli_report(real_store):
    """``pantowind report DIR`` with no option: the three files in DIR."""
    r = CliRunner().invoke(main, ["report", str(real_store)])
    assert r.exit_code == 0, r.output
    return r.output


EXPECTED_PAGES = [
    "pantowind crosswind assessment: synthetic-report",  # the cover
    "Verdict: acceptable / not acceptable / undecided, and on what it rests",
    "Boxplots: standard deviation of contact force (paper Fig. 17)",
    "Boxplots: statistical maximum (mean + 3 std) (paper Fig. 18)",
    "Boxplots: statistical minimum (mean - 3 std) (paper Fig. 19)",
    "Boxplots: maximum lateral deviation of the contact point (paper Fig. 21)",
    "Boxplots: maximum vertical uplift of the head (paper Fig. 22)",
    "Boxplots: mean contact force",
    "Boxplots: actual maximum contact force",
    "Boxplots: actual minimum contact force",
    "Boxplots: contact loss",
    "Boxplots: maximum uplift at the steady arms",
    "Boxplots: range of head vertical motion",
    "Densities of statistical maximum and minimum, U = 20 m/s (paper Fig. 20)",
    "Densities of statistical maximum and minimum, U = 30 m/s (paper Fig. 20)",
    "Example contact-force histories, lowest and highest intensity (paper Fig. 16)",
    "Exceedance probability against turbulence intensity",
    "Table of results (1/1)",
]


def _ink(rgb: np.ndarray) -> float:
    """Share of pixels that are not (near) white."""
    return float(np.mean(rgb[..., :3].min(axis=-1) < 0.9))


def _colour(rgb: np.ndarray) -> float:
    """Share of coloured (not grey) pixels."""
    return float(np.mean(np.ptp(rgb[..., :3], axis=-1) > 0.2))


def _check_page(rgb: np.ndarray, title: str) -> None:
    # At 40 dpi an A4 page with only its title has 0.6 % ink; with two empty axes and two
    # coloured limit lines 3.2 % ink and 0.24 % coloured pixels. Plots must show coloured data.
    assert _ink(rgb) > 0.02, title
    if not title.startswith(("pantowind", "Table")):
        assert _colour(rgb) > 0.005, title


def test_cli_writes_defaults_into_the_store_directory(real_store, cli_report):
    for name in ("report.pdf", "jobs.csv", "summary.csv"):
        assert (real_store / name).stat().st_size > 0
    jobs = pd.read_csv(real_store / "jobs.csv")
    n_failed = int((jobs.status == "failed").sum())
    assert n_failed > 0 and (jobs.status == "missing").sum() == 1
    assert f"12 jobs: {11 - n_failed} done, {n_failed} failed, 1 missing" in cli_report
    summary = pd.read_csv(real_store / "summary.csv")
    # the campaign's [assessment] table reached the summary
    assert (summary.loc[summary.statistic == "stat_max_N", "limit"] == 450.0).all()
    # the stored statistics are the ones run_statistics gives
    from pantowind.campaign import open_store

    store = open_store(real_store)
    job = jobs[jobs.status == "done"].iloc[0]
    expected = run_statistics(store.load_result(job.job_id), store.campaign.assessment)[0]
    assert job["std_N"] == pytest.approx(expected["std_N"], rel=1e-9)


def test_pdf_has_every_figure_and_renders_non_blank(real_store, cli_report, tmp_path):
    pdf = real_store / "report.pdf"
    raw = pdf.read_bytes()
    assert len(re.findall(rb"/Type\s*/Page\b", raw)) == len(EXPECTED_PAGES)
    if shutil.which("pdftoppm") is None or shutil.which("pdftotext") is None:
        # no poppler-utils: render the very figures of the PDF with matplotlib (Agg) instead
        warnings.warn("pdftoppm not found: pages rendered with matplotlib Agg", stacklevel=1)
        from pantowind.campaign import open_store

        store = open_store(real_store)
        pages = list(report_figures(store, collect(store)))
        assert len(pages) == len(EXPECTED_PAGES)
        for (title, fig), expected in zip(pages, EXPECTED_PAGES, strict=True):
            assert fig._suptitle.get_text() == expected, title
            fig.set_dpi(40)
            canvas = FigureCanvasAgg(fig)
            canvas.draw()
            _check_page(np.asarray(canvas.buffer_rgba()) / 255.0, expected)
        return
    import matplotlib.image as mpimg

    subprocess.run(["pdftoppm", "-r", "40", "-png", pdf, tmp_path / "p"], check=True)
    pngs = sorted(tmp_path.glob("p-*.png"))
    assert len(pngs) == len(EXPECTED_PAGES)
    for png, title in zip(pngs, EXPECTED_PAGES, strict=True):
        _check_page(mpimg.imread(png), title)
    text = subprocess.run(
        ["pdftotext", "-layout", pdf, "-"], check=True, capture_output=True, text=True
    ).stdout
    pages = [" ".join(page.split()) for page in text.split("\f")]
    for k, title in enumerate(EXPECTED_PAGES):
        assert pages[k].startswith(title), (k, title, pages[k][:100])
    cover = pages[0]
    assert "in total" in cover and "failed, 1 missing" in cover
    assert "INCOMPLETE CAMPAIGN" in cover and "synthetic failure at U = 30.0 m/s" in cover
    assert "Description: assessment tests" in cover and "pantowind 0." in cover
    assert "statistical maximum <= 450 N" in cover and "order 4, cut-off 20 Hz" in cover
    assert "Findings" in cover and "lateral deviation of the contact point > 0.45 m:" in cover
    store_fingerprint = __import__("json").loads((real_store / "campaign.json").read_text())
    assert store_fingerprint["fingerprint"][:40] in cover.replace(" ", "")


def test_pdf_of_fake_store_with_two_pantographs_lists_the_same_pages(tmp_path):
    store = make_store(
        speeds=(20.0,), intensities=(0.1, 0.2), n_realisations=3, n_p=2, missing=(2,)
    )
    report = write_report(store, pdf=tmp_path / "r.pdf", csv=None, summary_csv=None)
    assert report.pages[0].startswith("Cover") and len(report.pages) == 17  # one speed
    raw = (tmp_path / "r.pdf").read_bytes()
    assert len(re.findall(rb"/Type\s*/Page\b", raw)) == 17


def test_cli_options_and_errors(real_store, tmp_path):
    (tmp_path / "a.toml").write_text("[assessment]\nstat_max_limit_N = 300.0\n")
    r = CliRunner().invoke(
        main,
        [
            "report",
            str(real_store),
            "--summary-csv",
            str(tmp_path / "s.csv"),
            "--assessment",
            str(tmp_path / "a.toml"),
        ],
    )
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.toml", "s.csv"]
    summary = pd.read_csv(tmp_path / "s.csv")
    assert (summary.loc[summary.statistic == "stat_max_N", "limit"] == 300.0).all()
    (tmp_path / "b.toml").write_text("[assessment]\nstat_max_limit = 300.0\n")
    r = CliRunner().invoke(
        main, ["report", str(real_store), "--assessment", str(tmp_path / "b.toml")]
    )
    assert r.exit_code == 2
    assert "b.toml: [assessment.stat_max_limit] unknown key" in r.output
    r = CliRunner().invoke(main, ["report", str(tmp_path / "nowhere")])
    assert r.exit_code == 2 and "not a pantowind campaign store" in r.output


def test_report_works_when_the_campaign_file_cannot_be_reloaded(tmp_path):
    """A store whose campaign file no longer loads (e.g. written by an older version): the
    report still comes out, with default settings and a warning on the cover."""
    from pantowind.errors import ConfigError

    from .synthetic import FakeStore

    class OldStore(FakeStore):
        @property
        def campaign(self):
            raise ConfigError("unknown key", file="c.toml", key="model.samples")

        @campaign.setter
        def campaign(self, value):
            pass

    base = make_store(speeds=(20.0,), intensities=(0.1, 0.2), n_realisations=3)
    store = OldStore(base.jobs_df, base.results)
    tables = collect(store)
    assert (tables.jobs.status == "done").all() and tables.settings == AssessmentSettings()
    title, fig = next(iter(report_figures(store, tables)))
    text = " ".join(" ".join(t.get_text() for t in fig.texts).split())
    assert title.startswith("Cover")
    assert "WARNING: the store's campaign file cannot be reloaded" in text
    assert "c.toml: [model.samples] unknown key" in text


def test_unreadable_and_unassessable_jobs_are_reported_not_fatal():
    store = make_store(speeds=(20.0,), intensities=(0.1,), n_realisations=4)
    ids = list(store.jobs_df.job_id)
    broken = store.results.pop(ids[1])  # load_result raises KeyError: record cannot be read
    broken.evaluation_window = np.array([1e5, 2e5])  # no sample inside
    store.results[ids[1] + "-x"] = broken
    store.results[ids[2]] = broken

    class Store(type(store)):
        def load_result(self, job_id):
            if job_id == ids[1]:
                raise OSError("unable to open file (truncated)")
            return super().load_result(job_id)

    s2 = Store(store.jobs_df, store.results)
    tables = collect(s2)
    status = tables.jobs.set_index("job_id")["status"]
    assert status[ids[1]] == "unreadable" and status[ids[2]] == "unassessable"
    assert "truncated" in tables.problems[ids[1]] and "evaluation window" in tables.problems[ids[2]]
    assert (status[[ids[0], ids[3]]] == "done").all()
    row = tables.summary[tables.summary.statistic == "std_N"].iloc[0]
    assert (row["n_jobs"], row["n_done"], row["n"]) == (4, 2, 2)
    # a settings mistake is not a job problem: it stops the report with a clear error
    from pantowind.errors import ConfigError

    with pytest.raises(ConfigError, match="Nyquist"):
        collect(s2, AssessmentSettings(filter_cutoff_hz=400.0))


def test_store_without_any_done_job_gives_the_cover_only():
    store = make_store(
        speeds=(20.0, 30.0),
        intensities=(0.1, 0.2),
        n_realisations=2,
        failed=(0,),
        missing=tuple(range(1, 8)),
    )
    tables = collect(store)
    assert tables.jobs.status.value_counts().to_dict() == {"missing": 7, "failed": 1}
    assert (tables.summary["n"] == 0).all() and len(tables.summary) == 4 * 11
    pages = list(report_figures(store, tables))
    assert [title for title, _ in pages] == ["Cover: campaign, model, jobs"]
    text = " ".join(" ".join(t.get_text() for t in pages[0][1].texts).split())
    assert "NO JOB COMPLETED: none of the 8 jobs has statistics" in text
    assert "SimulationError: Newton did not converge" in text  # the failed job's cause


# ------------------------------------------------------------------- the report's pages, read
def _page(store, title_start: str):
    tables = collect(store)
    for title, fig in report_figures(store, tables):
        if title.startswith(title_start):
            FigureCanvasAgg(fig).draw()
            return tables, fig
    raise AssertionError(f"no page {title_start!r}")


def _fig_text(fig) -> str:
    return " ".join(" ".join(t.get_text() for t in fig.texts).split())


def test_density_page_from_too_few_realisations_shows_the_points_and_says_so():
    from pantowind.assessment import MIN_DENSITY_N

    store = make_store(speeds=(15.0,), intensities=(0.1, 0.2), n_realisations=2)
    tables, fig = _page(store, "Densities")
    assert ("Too few realisations for a density: n = 2 in the smallest group, fewer than "
            f"{MIN_DENSITY_N}") in _fig_text(fig)
    done = tables.jobs[tables.jobs.status == "done"]
    for ax, stat in zip(fig.axes[:2], ("stat_max_N", "stat_min_N"), strict=True):
        points = [line for line in ax.lines if line.get_marker() == "o"]
        assert len(points) == 2  # one marker line per intensity, every value a point
        for line, i in zip(points, (0.1, 0.2), strict=True):
            expected = done.loc[done.turbulence_intensity == i, stat].to_numpy(dtype=float)
            np.testing.assert_array_equal(np.sort(line.get_xdata()), np.sort(expected))
    # from MIN_DENSITY_N realisations on: curves, no note
    store = make_store(speeds=(15.0,), intensities=(0.1,), n_realisations=MIN_DENSITY_N)
    tables, fig = _page(store, "Densities")
    assert "Too few" not in _fig_text(fig)
    [curve] = [line for line in fig.axes[0].lines if len(line.get_xdata()) == 400]
    v = tables.jobs["stat_max_N"].to_numpy(dtype=float)
    assert np.max(curve.get_ydata()) == pytest.approx(
        np.max(sps.gaussian_kde(v)(curve.get_xdata())), rel=1e-12)


def test_result_table_text_stays_inside_its_cells():
    store = make_store(speeds=(15.0, 25.0), intensities=(0.1, 0.2), n_realisations=2)
    _, fig = _page(store, "Table of results")
    renderer = fig.canvas.get_renderer()
    [table] = fig.axes[0].tables
    outside = []
    for (r, c), cell in table.get_celld().items():
        box, text = cell.get_window_extent(renderer), cell.get_text().get_window_extent(renderer)
        if text.x0 < box.x0 - 0.5 or text.x1 > box.x1 + 0.5 or text.y0 < box.y0 - 0.5 or (
                text.y1 > box.y1 + 0.5):
            outside.append((r, c, cell.get_text().get_text()))
    assert not outside
    assert table.get_celld()[(0, 9)].get_text().get_text() == "P(stat max\n> 350) [%]"


def test_cover_findings_are_a_sentence_with_a_named_interval():
    store = make_store(speeds=(15.0,), intensities=(0.1, 0.2), n_realisations=2)
    for job_id in store.results:  # both realisations of both intensities violate 350 N
        store.results[job_id].contact_force[:] += 400.0
    lines = findings(collect(store))
    assert lines[0].startswith("Findings: share of the done realisations violating each "
                               "criterion, with its 95 % Wilson interval (the verdict page")
    # Wilson for k = n = 2: lower bound 1 / (1 + z^2 / n) (Wilson 1927), z = 1.95996
    low = 100 / (1 + sps.norm.ppf(0.975) ** 2 / 2)
    line = next(x for x in lines if x.strip().startswith("statistical maximum > 350 N"))
    assert line.strip() == (
        "statistical maximum > 350 N: U = 15 m/s: violated from I = 10 %, 2 of 2 realisations "
        f"(100 %, 95 % Wilson interval {low:.1f}-100 %); at I = 20 %, 2 of 2 realisations "
        f"(100 %, interval {low:.1f}-100 %).")


def test_axis_labels_are_words_and_units():
    store = make_store(speeds=(15.0,), intensities=(0.1, 0.2), n_realisations=3)
    tables = collect(store)
    labels = {}
    for title, fig in report_figures(store, tables):
        for ax in fig.axes:
            for text in (ax.get_xlabel(), ax.get_ylabel(), ax.get_title()):
                labels[text] = title
    named = {text: title for text, title in labels.items() if any(s in text for s in STATS)}
    assert not named
    assert labels["contact-force std [N]"].startswith("Boxplots: standard deviation")
    assert "statistical maximum of contact force [N]" in labels
    assert "P(statistical maximum > 350 N)" in labels


def test_contact_loss_axis_starts_at_zero_and_says_when_there_is_none():
    store = make_store(speeds=(15.0, 25.0), intensities=(0.1, 0.2), n_realisations=2)
    for job_id in store.results:  # a force well above 0: no contact loss in any run
        store.results[job_id].contact_force[:] += 500.0
    tables, fig = _page(store, "Boxplots: contact loss")
    assert (tables.jobs["contact_loss_pct"] == 0).all()
    for ax in fig.axes:
        assert ax.get_ylim() == (0.0, 1.0)
        assert "contact loss: 0 in every run" in [t.get_text() for t in ax.texts]
    # one run with some contact loss and three without: the axis stops at 0, the run is inside
    store = make_store(speeds=(15.0,), intensities=(0.1,), n_realisations=4)
    for job_id in list(store.results)[1:]:
        store.results[job_id].contact_force[:] += 500.0
    tables, fig = _page(store, "Boxplots: contact loss")
    loss = tables.jobs["contact_loss_pct"].to_numpy()
    assert (loss[1:] == 0).all() and loss[0] > 0
    low, high = fig.axes[0].get_ylim()
    assert low == 0.0 and high > loss[0]
    assert not fig.axes[0].texts  # some contact loss: no "0 in every run"


ALL_FAILED = CAMPAIGN.replace("fail_speeds = [30.0]", "fail_speeds = [20.0, 30.0]\nfail_every = 1")


def test_store_where_every_job_failed_gives_one_page_and_exit_1(tmp_path, monkeypatch):
    monkeypatch.setenv("PANTOWIND_CAMPAIGN_EXECUTOR", EXECUTOR)
    from pantowind.campaign import load_campaign, run_campaign

    (tmp_path / "c.toml").write_text(ALL_FAILED)
    run_campaign(load_campaign(tmp_path / "c.toml"), tmp_path / "s", n_jobs=1, progress=False)
    r = CliRunner().invoke(main, ["report", str(tmp_path / "s")])
    assert r.exit_code == 1, r.output
    lines = r.output.splitlines()
    assert lines[0] == ("error: no job of synthetic-report completed (12 failed): nothing to "
                        "assess")
    assert "  6 job(s): SimulationError: synthetic failure at U = 20.0 m/s" in lines
    assert lines[-1] == (f"next: `pantowind status {tmp_path / 's'}`; mend the cause, then "
                         f"`pantowind run {tmp_path / 'c.toml'} --out {tmp_path / 's'} "
                         "--retry-failed`")
    raw = (tmp_path / "s" / "report.pdf").read_bytes()
    assert len(re.findall(rb"/Type\s*/Page\b", raw)) == 1
    assert f"wrote {tmp_path / 's' / 'report.pdf'}" in lines
