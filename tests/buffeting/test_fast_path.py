"""The screen's fast path against the dense path it replaces, on a real catenary:

* the modes found slice by slice (many small shift-invert slices, and a basis extended from a
  smaller cut-off) against one shift-invert call that asks for all of them at once;
* the streamed closed form (``W`` from the point weights, ``G`` from its conjugate top half, never
  stored; every other point and the half basis in the same pass) against ``modal_covariance`` of
  the stored ``G = R S_F R^H`` (``projected_load_spectra``), both on the same grid: they are the
  same sums in another order, so they agree to rounding;
* the running contact wire of an overlap against the wires' analytic heights.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import pantowind.buffeting._system as system_module
from pantowind.aerodynamics import mean_wind_static_state
from pantowind.buffeting import (
    StateSpace,
    modal_covariance,
    modal_system,
    projected_load_spectra,
    spectral_grid,
)
from pantowind.buffeting._response import (
    dof_spectrum,
    every_other,
    refine_grid,
    streamed_covariances,
)
from pantowind.catenary import build_model, find_static_state, load_design
from pantowind.wind import WindSettings

U = 30.0


@pytest.fixture(scope="module")
def blown():
    model = build_model(load_design("benchmark-short"))
    return model, mean_wind_static_state(model, find_static_state(model), U).q


def _reference_modes(model, q, cutoff_hz):
    """All modes up to the cut-off from one shift-invert call (the unsliced method)."""
    free = np.asarray(model.free_dofs)
    k = sp.csc_matrix(model.tangent_stiffness(q))[free][:, free]
    m = sp.csc_matrix(model.mass)[free][:, free]
    lam, vec = spla.eigsh(k, k=120, M=m, sigma=-(2 * np.pi * 0.01) ** 2, which="LM")
    f = np.sqrt(np.maximum(np.sort(lam), 0.0)) / (2 * np.pi)
    assert f[-1] > cutoff_hz  # the call reached beyond the cut-off
    return f[f <= cutoff_hz], m


def test_sliced_modes_against_one_call(blown, monkeypatch):
    model, q = blown
    f_ref, m = _reference_modes(model, q, 10.0)
    monkeypatch.setattr(system_module, "SLICE_MODES", 9)  # many slices, many boundaries
    free, f, phi = system_module.modes_below(model, q, 10.0, 1000)
    assert f.size == f_ref.size
    np.testing.assert_allclose(f, f_ref, rtol=1e-9)
    np.testing.assert_allclose(phi.T @ (m @ phi), np.eye(f.size), atol=1e-8)
    # extended from a 5 Hz basis to 10 Hz: the same modes, the first ones kept as they were
    _, f5, phi5 = system_module.modes_below(model, q, 5.0, 1000)
    _, f10, phi10 = system_module.modes_below(model, q, 10.0, 1000, known=(5.0, f5, phi5))
    np.testing.assert_allclose(f10, f_ref, rtol=1e-9)
    np.testing.assert_array_equal(phi10[:, :f5.size], phi5)
    np.testing.assert_allclose(phi10.T @ (m @ phi10), np.eye(f10.size), atol=1e-8)


@pytest.fixture(scope="module")
def small_system(blown):
    model, q = blown
    return modal_system(model, q, U, WindSettings(), None,
                        (model.rayleigh_alpha, model.rayleigh_beta), 6.0, 1000)


@pytest.mark.parametrize("paired", [True, False])
def test_streamed_covariances_against_dense_path(small_system, paired):
    system = small_system
    ss = StateSpace.of(system)
    assert ss.paired  # every mode of the catenary is under-damped
    if not paired:  # the general path (a basis with an over-damped mode takes it)
        ss = dataclasses.replace(ss, paired=False)
    grid = refine_grid(spectral_grid(system, 12))
    n_half = system.n_modes // 2
    half = system.subset(n_half)
    ss_h = StateSpace.of(half)
    cache: dict = {}
    w, w_coarse, w_half = streamed_covariances(system, ss, grid, n_half, ss_h, cache)
    assert len(cache) == grid.size
    gs = projected_load_spectra(system, ss, grid)
    coarse = every_other(grid.size)
    refs = (modal_covariance(ss, grid, gs),
            modal_covariance(ss, grid[coarse], [gs[i] for i in coarse]),
            modal_covariance(ss_h, grid, projected_load_spectra(half, ss_h, grid)))
    for fast, ref, p in zip((w, w_coarse, w_half), refs, (ss.p, ss.p, ss_h.p), strict=True):
        cov, cov_ref = np.real(p @ fast @ p.conj().T), np.real(p @ ref @ p.conj().T)
        np.testing.assert_allclose(cov, cov_ref, rtol=0, atol=1e-9 * np.abs(cov_ref).max())
    # the cached spectra give the same answer again
    again = streamed_covariances(system, ss, grid, n_half, ss_h, cache)[0]
    np.testing.assert_allclose(again, w, rtol=1e-12, atol=1e-14 * np.abs(w).max())


def test_dof_spectrum_against_one_frequency_at_a_time(small_system):
    """The spectrum of one DOF, evaluated interval by interval with matrix products, against
    ``|y D(f)|^2``-weighted ``G`` interpolated at each frequency (the definition), at points
    inside the band, on grid points and outside it; and its integral against the variance of the
    modal covariance."""
    system = small_system
    ss = StateSpace.of(system)
    grid = refine_grid(spectral_grid(system, 12))
    gs = projected_load_spectra(system, ss, grid)
    row = np.zeros(system.n_modes)
    row[:] = system.phi[system.phi.shape[0] // 3]  # a DOF near a third of the stretch
    f = np.concatenate([[0.5 * grid[0], grid[-1] * 1.5], grid[[0, 3, -1]],
                        np.geomspace(grid[0], grid[-1], 97)])
    out = dof_spectrum(row, ss, gs, grid, f)
    y = row @ ss.p
    for fi, si in zip(f, out, strict=True):
        if not grid[0] <= fi <= grid[-1]:
            assert si == 0.0
            continue
        a = min(max(int(np.searchsorted(grid, fi)) - 1, 0), grid.size - 2)
        t = (fi - grid[a]) / (grid[a + 1] - grid[a])
        yd = y / (2j * np.pi * fi - ss.lam)
        ref = float(np.real(yd @ ((1 - t) * gs[a] + t * gs[a + 1]) @ np.conj(yd)))
        assert si == pytest.approx(ref, rel=1e-10, abs=1e-14 * abs(ref))
    # the PSD on a fine grid integrates to the DOF's variance from the closed form
    fine = np.geomspace(grid[0], grid[-1], 20001)
    var = np.trapezoid(dof_spectrum(row, ss, gs, grid, fine), fine)
    cov = np.real(y @ modal_covariance(ss, grid, gs) @ np.conj(y))
    assert var == pytest.approx(cov, rel=1e-6)  # trapezoid error 3e-8 at this grid


def test_refined_grid_keeps_its_points():
    grid = np.geomspace(0.01, 2.5, 9)
    fine = refine_grid(grid)
    assert fine.size == 17
    np.testing.assert_array_equal(fine[every_other(fine.size)], grid)
    np.testing.assert_allclose(fine[1::2], np.sqrt(grid[1:] * grid[:-1]), rtol=1e-15)


def test_running_wire_leaves_out_the_rising_wire_of_an_overlap():
    """Two contact wires overlapping on 10-20 m, crossing at 15 m: wire A runs until 15 m then
    rises to its anchor at 20 m, wire B comes down from 10 m (above A until the crossing). The
    running wire is the lower one at each x (the analytic heights decide)."""
    import types

    from pantowind.buffeting import WireNodes, running_wire

    xa, xb = np.linspace(0.0, 20.0, 41), np.linspace(10.0, 30.0, 37)
    za = np.where(xa > 15.0, 0.04 * (xa - 15.0), 0.0)
    zb = np.where(xb < 15.0, 0.04 * (15.0 - xb), 0.0) - 1e-4
    dofs_a, dofs_b = np.arange(xa.size), xa.size + np.arange(xb.size)
    nodes = WireNodes(np.concatenate([xa, xb, [5.0]]), np.array([0] * (xa.size + xb.size) + [1]),
                      np.zeros(xa.size + xb.size + 1, int),
                      np.concatenate([dofs_a, dofs_b, [999]]))
    model = types.SimpleNamespace(contact_wires=[types.SimpleNamespace(node_z_dofs=dofs_a),
                                                 types.SimpleNamespace(node_z_dofs=dofs_b)])
    got = running_wire(model, nodes, np.concatenate([za, zb, [1.0]]))
    # B lies 0.1 mm below A where both are flat, so the crossing is at x = 15 - 0.0025 m
    np.testing.assert_array_equal(got[: xa.size], xa < 15.0 - 0.0025)  # A above B beyond it
    np.testing.assert_array_equal(got[xa.size:-1], xb >= 15.0 - 0.0025)  # B above A before it
    assert not got[-1]  # a messenger node is never on the running contact wire
