"""Head-uplift references against cases with known answers: a rigid wire of known profile (the
head's height above it is the penalty penetration F_c / k_c) and a taut string lifted by a slowly
moving constant force, with and without a mean wind that lifts the wire (string theory:
w(x) = F x (L - x) / (T L) under a point force F, q x (L - x) / (2 T) under a load q per length).
The runs go through ``pantowind.dynamics.prepare`` and ``pantowind.dynamics.run`` themselves (the
static contact states, the mean-wind static state, the recorded reference profiles and
``simulate``), with the catenary builders that ``prepare`` calls replaced by the test's model."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pantowind import catenary, dynamics
from pantowind.aerodynamics import AerodynamicSettings
from pantowind.assessment import AssessmentSettings, head_uplift, run_statistics
from pantowind.catenary import single_wire_model
from pantowind.dynamics import SimulationSettings, load_pantograph
from pantowind.dynamics.case import REFERENCE_PROFILE_SPACING, Case

from ..dynamics._models import rigid_wavy_wire

KC = 50e3


@dataclass
class _State:
    """A static state of a test model (what ``find_static_state`` returns: ``model``, ``q``)."""

    model: Any
    q: np.ndarray


def _run(monkeypatch, state, p, speed, s, aero=None, mean_wind_speed=0.0):
    """``dynamics.prepare`` + ``dynamics.run`` of a one-pantograph case on ``state`` (the catenary
    design loader, mesher and shape finder that ``prepare`` calls give the test's model)."""
    state = _State(state.model, state.q)
    monkeypatch.setattr(catenary, "load_design", lambda name: name)
    monkeypatch.setattr(catenary, "build_model", lambda design, element_length=None: state.model)
    monkeypatch.setattr(catenary, "find_static_state", lambda model: state)
    case = Case(catenary="test-wire", pantographs=[p], train_speed_kmh=3.6 * speed, simulation=s,
                aerodynamics=aero if aero is not None else AerodynamicSettings())
    prepared = dynamics.prepare(case)
    return dynamics.run(prepared, mean_wind_speed=mean_wind_speed)


def test_rigid_wire_every_reference(monkeypatch):
    a, wavelength, height = 0.004, 40.0, 5.3
    state, profile = rigid_wavy_wire(amplitude=a, wavelength=wavelength, height=height)
    p = load_pantograph("dsa380")
    s = SimulationSettings(time_step=5e-4, start_x=2.0, end_x=38.0, contact_stiffness=KC,
                           evaluation_window=(5.0, 35.0))
    r = _run(monkeypatch, state, p, 20.0, s)
    x, fc = r.pantograph_x[0], r.contact_force[0]
    assert r.head_z[0, 0] == 0.0 and (fc > 0).all()
    # linear interpolation of the 1 m reference samples errs by <= a k^2 h^2 / 8
    k = 2 * np.pi / wavelength
    tol = a * k**2 * REFERENCE_PROFILE_SPACING**2 / 8 + 1e-9
    at_rest = head_uplift(r, 0, "contact_wire_at_rest")
    assert np.max(np.abs(at_rest - fc / KC)) < tol
    # a rigid wire has the same shape under a mean wind
    assert np.max(np.abs(head_uplift(r, 0, "contact_wire_mean_wind") - fc / KC)) < tol
    start = head_uplift(r, 0, "start")
    expected = profile(x) - profile(s.start_x) + (fc - fc[0]) / KC
    assert np.max(np.abs(start - expected)) < 1e-6
    stats = run_statistics(r, AssessmentSettings())[0]
    w = r.window_mask(0)
    assert stats["head_uplift_reference"] == "contact_wire_at_rest"
    assert stats["max_head_uplift_m"] == stats["max_head_uplift_contact_wire_at_rest_m"]
    assert abs(stats["max_head_uplift_m"] - (fc[w] / KC).max()) < tol
    assert abs(stats["max_head_uplift_start_m"] - expected[w].max()) < 1e-6


def _string(length=60.0, tension=20e3):
    m = single_wire_model(length, tension, 1.08, EA=1.4e7, EI=1.0, diameter=0.012,
                          n_elements=120, gravity=False, height=5.3)
    return _State(m, m.q_initial.copy()), length, tension


def _quasi_static_check(r, length, tension, f0, extra=None):
    """Uplift against the string's static deflection under the head force, mid-span samples.
    Tolerance: 3 % of the peak deflection (dynamic amplification at v/c = 0.04 and the
    pantograph's start-up oscillation) plus the penetration's own variation."""
    x = r.pantograph_x[0]
    mid = (x > 0.3 * length) & (x < 0.7 * length)
    fc = r.contact_force[0]
    expected = f0 * x * (length - x) / (tension * length) + fc / KC
    peak = f0 * length / (4 * tension)
    return x, mid, expected, 0.03 * peak


def test_taut_string_at_rest_and_under_a_lifting_mean_wind(tmp_path, monkeypatch):
    state, length, tension = _string()
    p = load_pantograph("dsa380")
    f0 = p.static_uplift
    s = SimulationSettings(time_step=2e-3, start_x=14.0, end_x=46.0, contact_stiffness=KC,
                           evaluation_window=(18.0, 42.0))
    speed = 5.0  # m/s, 4 % of the wave speed sqrt(T / rho) = 136 m/s

    # no wind: at rest and mean wind coincide; the string's deflection under the head
    r = _run(monkeypatch, state, p, speed, s)
    x, mid, expected, tol = _quasi_static_check(r, length, tension, f0)
    for ref in ("contact_wire_at_rest", "contact_wire_mean_wind"):
        assert np.max(np.abs(head_uplift(r, 0, ref)[mid] - expected[mid])) < tol, ref
    start = head_uplift(r, 0, "start")
    w0 = f0 * s.start_x * (length - s.start_x) / (tension * length)
    assert np.max(np.abs(start[mid] - (expected[mid] - w0 - r.contact_force[0, 0] / KC))) < tol

    # a mean wind with a constant lift coefficient lifts the wire by q x (L - x) / (2 T)
    coeffs = tmp_path / "lift.toml"
    coeffs.write_text('name = "lift"\ndescription = "test"\n[drag]\npolynomial = [1.0]\n'
                      '[lift]\npolynomial = [0.6]\n')
    aero = AerodynamicSettings(contact_wire_coefficients=str(coeffs), droppers=False)
    U = 25.0
    q_lift = 0.5 * aero.air_density * U**2 * 0.012 * 0.6
    r = _run(monkeypatch, state, p, speed, s, aero=aero, mean_wind_speed=U)
    x, mid, expected, tol = _quasi_static_check(r, length, tension, f0)
    lift = q_lift * x * (length - x) / (2 * tension)
    assert lift[mid].min() > 5 * tol  # the two references differ by far more than the tolerance
    mean = head_uplift(r, 0, "contact_wire_mean_wind")
    rest = head_uplift(r, 0, "contact_wire_at_rest")
    assert np.max(np.abs(mean[mid] - expected[mid])) < tol
    assert np.max(np.abs(rest[mid] - (expected[mid] + lift[mid]))) < tol + 0.02 * lift.max()


def test_record_without_profiles_keeps_the_other_statistics():
    import pytest

    from .synthetic import make_result

    t = np.arange(2000) * 1e-3
    r = make_result(200 + 20 * np.sin(2 * np.pi * 3 * t), head_z=0.05 * np.sin(2 * np.pi * t),
                    attrs={"train_speed": 100.0, "record_interval": 1e-3})
    with pytest.warns(RuntimeWarning, match="no contact-wire profile"):
        s = run_statistics(r)[0]
    assert np.isnan(s["max_head_uplift_m"])
    assert np.isnan(s["max_head_uplift_contact_wire_at_rest_m"])
    assert s["max_head_uplift_start_m"] == pytest.approx(0.05, rel=1e-6)
    assert s["std_N"] == pytest.approx(20 / np.sqrt(2), rel=1e-2)
    s = run_statistics(r, AssessmentSettings(head_uplift_reference="start"))[0]
    assert s["max_head_uplift_m"] == s["max_head_uplift_start_m"]
