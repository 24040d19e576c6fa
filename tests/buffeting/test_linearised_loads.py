"""The linearised wire loads (aerodynamic damping, gust matrix) against central differences of
the loads of Eqs. 13-18 themselves (``WindLoads.force``, the kernel the time-domain runs use), on a
catenary with stagger, droppers, a stitch wire and the contact-wire section; and the slopes of the
coefficient curves against differences of the curves."""

from __future__ import annotations

import numpy as np
import pytest

from pantowind.aerodynamics import (
    AerodynamicSettings,
    CoefficientCurve,
    WindLoads,
    coefficient_slope,
    linearised_wire_loads,
    load_section_coefficients,
    mean_wind_static_state,
)
from pantowind.buffeting._system import zero_field
from pantowind.catenary import build_model, find_static_state, load_design
from pantowind.wind import LineGrid


@pytest.fixture(scope="module")
def blown_catenary():
    model = build_model(load_design("benchmark-short"))
    state = find_static_state(model)
    return model, mean_wind_static_state(model, state, 30.0).q


def _field(grid, gust, u):
    f = zero_field(grid, u)
    f.velocity = np.repeat(gust.T[:, :, None], 2, axis=2)
    return f


@pytest.mark.parametrize("coefficients", ["contact-wire-assumed", "contact-wire-lift-slope-1"])
def test_damping_and_gust_matrix_against_differences(blown_catenary, coefficients):
    model, q = blown_catenary
    u = 30.0
    settings = AerodynamicSettings(contact_wire_coefficients=coefficients)
    grid = LineGrid.for_catenary(model, spacing=2.0)
    loads = WindLoads(model, zero_field(grid, u), u, settings)
    lin = linearised_wire_loads(loads, q)
    rng = np.random.default_rng(7)
    qd = 1e-4 * rng.standard_normal(model.n_dof)
    fd = -(loads.force(0.0, q, qd) - loads.force(0.0, q, -qd)) / 2
    np.testing.assert_allclose(lin.damping @ qd, fd, atol=1e-8 * np.abs(fd).max())
    g = 1e-3 * rng.standard_normal((grid.n_points, 3))
    plus = WindLoads(model, _field(grid, g, u), u, settings).force(0.0, q)
    minus = WindLoads(model, _field(grid, -g, u), u, settings).force(0.0, q)
    dg = (plus - minus) / 2
    np.testing.assert_allclose(lin.gust @ g.reshape(-1), dg, atol=1e-7 * np.abs(dg).max())
    # the vertical gust acts through the lift slope: the contact wire's vertical load per metre
    # per m/s of w is 0.5 rho D U (C_L' + C_D) at beta = 0
    section = load_section_coefficients(coefficients)
    assert np.abs(dg).max() > 0
    slope = float(coefficient_slope(section.lift, 0.0))
    assert slope == pytest.approx(section.lift.coefficients[1], rel=1e-12)


@pytest.mark.parametrize("curve", [
    CoefficientCurve("polynomial", coefficients=(1.1, 0.0, 0.4), beta_min=-0.5, beta_max=0.5),
    CoefficientCurve("table", beta=(-0.4, -0.1, 0.2, 0.5), values=(0.3, -0.1, 0.05, 0.2),
                     beta_min=-0.4, beta_max=0.5),
])
def test_coefficient_slope_against_differences(curve):
    beta = np.array([-0.6, -0.3, 0.0, 0.13, 0.35, 0.7])
    h = 1e-6
    fd = (curve(beta + h) - curve(beta - h)) / (2 * h)
    np.testing.assert_allclose(coefficient_slope(curve, beta), fd, atol=1e-6)


def test_markov_cross_spectrum_against_dense_coherence(blown_catenary):
    """The O(n) Markov factorisation of the separable coherence along x gives the modal load
    cross-spectrum of the dense coherence matrix (with the vertical decay switched off the
    separable and the Davenport forms are the same function, and Davenport is formed densely)."""
    import dataclasses

    from pantowind.buffeting import modal_load_spectrum, modal_system
    from pantowind.wind import WindSettings

    model, q = blown_catenary
    flat = {f"decay_vertical_{c}": 1e-12 for c in "uvw"}
    wind = dataclasses.replace(WindSettings(), **flat)
    system = modal_system(model, q, 30.0, wind, None, (0.0, 0.0), 3.0, 200)
    dense = dataclasses.replace(system, wind=dataclasses.replace(wind, coherence="davenport"))
    for f in (0.01, 0.3, 2.0):
        a, b = modal_load_spectrum(system, f), modal_load_spectrum(dense, f)
        np.testing.assert_allclose(a, b, atol=1e-10 * np.abs(b).max())
