"""Runs on the benchmark simple catenary: dropper slackening, HDF5 round trip, bad input."""

import dataclasses

import numpy as np
import pytest

from pantowind.config import TableReader
from pantowind.dynamics import load_run, read_case_tables, run, save_run
from pantowind.dynamics.case import prepare
from pantowind.errors import ConfigError


def _case(speed_kmh=320.0, end_x=200.0, **model):
    data = {
        "model": {"catenary": "benchmark-simple", "pantographs": ["benchmark-3mass"],
                  "train_speed_kmh": speed_kmh, "end_x": end_x, **model},
        "simulation": {"time_step": 0.001},
        "record": {"evaluation_window": [110.0, 165.0]},
    }
    r = TableReader(data, file="case.toml")
    case = read_case_tables(r)
    r.finish()
    return case


@pytest.fixture(scope="module")
def run_320(tmp_path_factory):
    case = _case(static_uplift=[169.33])
    prepared = prepare(case)
    result = run(prepared)
    path = tmp_path_factory.mktemp("run") / "run.h5"
    save_run(path, result)
    return prepared, result, path


def test_droppers_go_slack_with_zero_force_and_every_step_converges(run_320):
    prepared, result, _ = run_320
    assert result.dropper_slack_fraction.max() > 0  # some droppers do go slack at 320 km/h
    assert result.solver["min_dropper_force_N"] == 0.0  # tension-only: exactly zero, never < 0
    assert result.solver["refactorisations"] == 0
    assert result.solver["newton_iterations_max"] < prepared.case.simulation.max_iterations
    model = prepared.model
    forces = model.dropper_forces(prepared.state.q)
    assert forces.min() > 0  # all taut in the static state


def test_hdf5_round_trip(run_320):
    _, result, path = run_320
    back = load_run(path)
    np.testing.assert_array_equal(back.contact_force, result.contact_force)
    np.testing.assert_array_equal(back.support_uplift, result.support_uplift)
    assert back.attrs["time_step"] == 0.001
    assert back.solver["n_steps"] == result.solver["n_steps"]


def test_bad_input_is_a_config_error():
    with pytest.raises(ConfigError, match="wave speed"):
        prepare(_case(speed_kmh=480.0))
    r = TableReader({"model": {"catenary": "benchmark-simple", "pantographs": ["dsa380"],
                               "train_speed_kmh": 300.0},
                     "simulation": {"time_step": -1e-3}}, file="bad.toml")
    read_case_tables(r)
    with pytest.raises(ConfigError, match=r"bad.toml: \[simulation.time_step\]"):
        r.finish()
    with pytest.raises(ConfigError, match="outside the contact wire"):  # found when read
        prepare(_case(start_x=-50.0))
    case = _case()
    r = TableReader({"model": {"catenary": "benchmark-simple", "pantographs": ["sss400-cc378"],
                               "train_speed_kmh": 300.0}}, file="law.toml")
    read_case_tables(r)
    with pytest.raises(ConfigError, match="allow_uplift_law_at_other_speed"):
        r.finish()
    assert dataclasses.is_dataclass(case)


def test_mean_contact_force_is_static_uplift_by_momentum_balance(run_320):
    """Summed over the masses and integrated over the run, Eq. 9 gives
    mean(Fc) = F0 + mean(F_air) - [sum m_i dv_i + c_roof dz_last + k_roof int z_last dt] / T:
    with the transient terms evaluated from the states, the mean must match F0 (no uplift law
    here) to 0.1 N; the terms themselves shrink as 1/T over a long run."""
    from pantowind.dynamics import simulate

    prepared, _, _ = run_320
    case = prepared.case
    p = case.pantographs[0]
    rows = []

    def observe(v):
        rows.append((v.time, float(v.contact_force[0]), *v.pantograph_u[0], *v.pantograph_v[0]))

    s = dataclasses.replace(case.simulation, end_x=150.0)
    simulate(prepared.state, case.pantographs, case.train_speed, s, initial=prepared.initial,
             observer=observe)
    a = np.array(rows)
    t, fc, z, v = a[:, 0], a[:, 1], a[:, 2:5], a[:, 5:8]
    duration = t[-1] - t[0]
    mean_fc = np.trapezoid(fc, t) / duration
    transient = (np.dot(p.masses, v[-1] - v[0]) + p.damping[2] * (z[-1, 2] - z[0, 2])
                 + p.stiffness[2] * np.trapezoid(z[:, 2], t)) / duration
    assert abs(transient) > 0.1  # the correction matters on this short run
    assert mean_fc + transient == pytest.approx(p.static_uplift, abs=0.1)
