"""A real windy job end to end: the smoke case, cut to 50 m of run at one (U, I, seed), through
``pantowind run`` with the dynamics executor (not the toy of the other campaign tests), checked
against what the store holds:

- the stored statistics are those the assessment computes from the stored histories;
- the stored wind at the pantograph is U + u of a field sampled here from the job's seed on the
  catenary's grid, interpolated bilinearly in (x, t) by this test;
- the stored head-uplift references are the contact-wire profiles of the static states without
  and under the mean wind, and the head's static contact height, as case.py computes them (and
  the two profiles differ, so a swap shows);
- a missing or raising statistics step fails the job with its message (exit code 1).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pantowind.campaign import load_campaign, open_store, run_campaign
from pantowind.campaign._executor import DEFAULT_EXECUTOR, EXECUTOR_ENV
from pantowind.cli import main

from .conftest import REPO

U, I = 25.0, 0.2
START_X, END_X = 20.0, 70.0


def _short_smoke(tmp_path: Path) -> Path:
    """campaigns/smoke.toml with one (U, I, realisation) and 50 m of run."""
    text = (REPO / "campaigns" / "smoke.toml").read_text()
    for old, new in (("end_x = 200.0", f"end_x = {END_X}"),
                     ("evaluation_window = [55.0, 165.0]", "evaluation_window = [35.0, 65.0]"),
                     ("mean_speeds = [15.0, 25.0]", f"mean_speeds = [{U}]"),
                     ("turbulence_intensities = [0.10, 0.20]", f"turbulence_intensities = [{I}]"),
                     ("realisations = 2", "realisations = 1")):
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "smoke-short.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def windy_store(tmp_path_factory):
    """The short smoke campaign run once through the CLI (local backend, one worker process) and
    once through run_campaign with the serial backend."""
    mp = pytest.MonkeyPatch()
    mp.delenv(EXECUTOR_ENV, raising=False)
    try:
        tmp = tmp_path_factory.mktemp("windy")
        path = _short_smoke(tmp)
        res = CliRunner().invoke(main, ["run", str(path), "--out", str(tmp / "local"), "-j", "1",
                                        "--no-progress"])
        assert res.exit_code == 0, res.output
        summary = run_campaign(load_campaign(path), tmp / "serial", backend="serial",
                               progress=False)
        assert summary.done == 1 and summary.failed == 0
    finally:
        mp.undo()
    return path, tmp / "local", tmp / "serial"


def _only_job(store):
    jobs = store.jobs()
    assert len(jobs) == 1 and jobs.status.iloc[0] == "done", jobs
    row = jobs.iloc[0]
    return row.job_id, int(row.seed), store.load_result(row.job_id)


def test_the_job_ran_the_dynamics_executor_and_both_backends_agree(windy_store):
    _, local, serial = windy_store
    a, b = open_store(local), open_store(serial)
    ja, _, ra = _only_job(a)
    jb, _, rb = _only_job(b)
    assert ja == jb
    for name in ("contact_force", "head_z", "wind_at_pantograph", "pantograph_x"):
        assert np.array_equal(getattr(ra, name), getattr(rb, name)), name
    assert a.load_statistics(ja) == b.load_statistics(jb)
    assert a.manifest["executor"] == b.manifest["executor"] == DEFAULT_EXECUTOR
    # a turbulent run: the wind at the head varies about U
    w = ra.wind_at_pantograph[0]
    assert ra.attrs["mean_wind_speed"] == U and ra.attrs["turbulence_intensity"] == I
    assert w.std() > 0.05 * I * U


def test_stored_statistics_are_the_assessment_of_the_stored_history(windy_store):
    from pantowind.assessment import AssessmentSettings, run_statistics

    _, local, _ = windy_store
    store = open_store(local)
    job, _, result = _only_job(store)
    stored = store.load_statistics(job)
    recomputed = run_statistics(result, AssessmentSettings(stat_max_limit_N=350.0))
    assert len(stored) == len(recomputed) == 1
    assert stored[0].keys() == recomputed[0].keys()
    for key, value in recomputed[0].items():
        if isinstance(value, str):
            assert stored[0][key] == value, key
        else:
            np.testing.assert_array_equal(stored[0][key], value, err_msg=key)
    assert 50.0 < stored[0]["mean_N"] < 300.0 and stored[0]["std_N"] > 0


def _bilinear(layer_u, x0, dx, t0, dt, x, t):
    """u at (x, t) from the (nx, nt) grid values, linear in x and in t."""
    sx, st = (x - x0) / dx, (t - t0) / dt
    i = np.clip(np.floor(sx).astype(int), 0, layer_u.shape[0] - 2)
    j = np.clip(np.floor(st).astype(int), 0, layer_u.shape[1] - 2)
    ax, at = sx - i, st - j
    v = layer_u.astype(float)
    return ((1 - ax) * ((1 - at) * v[i, j] + at * v[i, j + 1])
            + ax * ((1 - at) * v[i + 1, j] + at * v[i + 1, j + 1]))


def test_stored_wind_is_mean_plus_gust_of_an_independently_sampled_field(windy_store):
    from pantowind.catenary import build_model, load_design
    from pantowind.wind import LineGrid, WindSettings, generate_field

    _, local, _ = windy_store
    _, seed, result = _only_job(open_store(local))
    dt = 0.001
    speed = 300.0 / 3.6
    settings = dataclasses.replace(WindSettings(), duration=(END_X - START_X) / speed + 2 * dt)
    model = build_model(load_design("benchmark-short"))
    grid = LineGrid.for_catenary(model, spacing=settings.grid_spacing)
    field = generate_field(grid, U, I, seed, settings)
    u = field.layer("pantograph")[0]
    x, t = result.pantograph_x[0], result.time
    assert x[0] == pytest.approx(START_X) and x[-1] == pytest.approx(END_X, abs=speed * dt)
    expected = U + _bilinear(u, grid.x[0], grid.x[1] - grid.x[0], field.time[0], field.dt, x, t)
    np.testing.assert_allclose(result.wind_at_pantograph[0], expected, rtol=0, atol=1e-5)
    # the comparison resolves the field: the same field half a grid cell along loses it
    shifted = U + _bilinear(u, grid.x[0] - 0.5 * settings.grid_spacing, grid.x[1] - grid.x[0],
                            field.time[0], field.dt, x, t)
    assert np.abs(result.wind_at_pantograph[0] - shifted).max() > 1e-2


def test_stored_head_uplift_references_are_those_of_the_static_states(windy_store, monkeypatch):
    from pantowind import dynamics
    from pantowind.dynamics.case import head_uplift_references

    monkeypatch.delenv(EXECUTOR_ENV, raising=False)
    path, local, _ = windy_store
    _, _, result = _only_job(open_store(local))
    physics = load_campaign(path).variant("default").physics
    prepared = dynamics.prepare(physics.case, mean_wind_speeds=[U])
    state_u, initial = prepared.mean_wind[U]
    want = head_uplift_references(prepared.state, state_u, initial)
    for key in ("reference_x", "contact_wire_z_at_rest", "contact_wire_z_mean_wind",
                "head_height_at_start"):
        np.testing.assert_allclose(np.asarray(result.attrs[key]), np.asarray(want[key]),
                                   rtol=0, atol=1e-12, err_msg=key)
    rest = np.asarray(result.attrs["contact_wire_z_at_rest"])
    mean = np.asarray(result.attrs["contact_wire_z_mean_wind"])
    assert np.nanmax(np.abs(mean - rest)) > 1e-4  # the mean wind moves the wire: a swap shows
    # the head starts pressed up against the wire: above its height without the pantograph
    z_start = np.interp(START_X, np.asarray(result.attrs["reference_x"]), mean)
    assert 0.0 < result.attrs["head_height_at_start"][0] - z_start < 0.2


def _run_with_statistics(tmp_path, monkeypatch, statistics):
    from pantowind import assessment

    monkeypatch.delenv(EXECUTOR_ENV, raising=False)
    # None: the package has no run_statistics (the package face is lazy, so deleting the
    # attribute would only make it load again)
    monkeypatch.setattr(assessment, "run_statistics", statistics, raising=False)
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = _short_smoke(tmp_path)
    res = CliRunner().invoke(main, ["run", str(path), "--out", str(tmp_path / "s"),
                                    "--backend", "serial", "--no-progress"])
    jobs = open_store(tmp_path / "s").jobs()
    return res, jobs


def test_missing_statistics_step_fails_the_job(tmp_path, monkeypatch):
    res, jobs = _run_with_statistics(tmp_path, monkeypatch, None)
    assert res.exit_code == 1, res.output
    assert list(jobs.status) == ["failed"]
    assert "run_statistics is not available" in jobs.error.iloc[0]
    assert "failed: statistics: RuntimeError: pantowind.assessment.run_statistics is not " \
           "available" in res.output
    assert "0 done, 1 failed" in res.output.replace("/1 done", " done")


def test_failing_or_empty_statistics_step_fails_the_job(tmp_path, monkeypatch):
    def broken(result, settings=None):
        raise ValueError("filter broke")

    res, jobs = _run_with_statistics(tmp_path / "raise", monkeypatch, broken)
    assert res.exit_code == 1 and list(jobs.status) == ["failed"], res.output
    assert "statistics: ValueError: filter broke" in jobs.error.iloc[0]
    res, jobs = _run_with_statistics(tmp_path / "empty", monkeypatch, lambda r, s=None: [])
    assert res.exit_code == 1 and list(jobs.status) == ["failed"], res.output
    assert "run_statistics gave 0 entries for 1 pantograph(s)" in jobs.error.iloc[0]
