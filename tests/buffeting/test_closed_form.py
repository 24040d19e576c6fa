"""The spectral machinery of the buffeting model against closed forms and brute-force quadrature.

* single DOF under white noise: ``sigma_x^2 = S0 / (8 zeta w^3)``, ``sigma_v^2 = S0 / (8 zeta w)``
  (one-sided S0 per Hz, unit mass), so the up-crossing rate is the natural frequency;
* two DOFs with non-proportional damping and a load spectrum linear between grid points: the
  closed-form integral of ``H S_F H^H`` against a trapezoidal sum of it on a fine grid;
* Davenport's peak factor against the expected maximum of the Poisson up-crossing law
  ``P(max < g) = exp(-nu T exp(-g^2 / 2))``, integrated numerically.
"""

from __future__ import annotations

import types

import numpy as np
import pytest
from scipy.integrate import quad

from pantowind.buffeting import StateSpace, davenport_peak_factor, modal_covariance


def _system(k: np.ndarray, c: np.ndarray):
    return types.SimpleNamespace(n_modes=k.shape[0], stiffness=k, damping=c)


@pytest.mark.parametrize("f_n, zeta", [(1.3, 0.02), (0.4, 0.005)])
def test_single_dof_white_noise(f_n: float, zeta: float) -> None:
    w = 2 * np.pi * f_n
    ss = StateSpace.of(_system(np.array([[w * w]]), np.array([[2 * zeta * w]])))
    s0 = 2.5
    grid = np.geomspace(f_n * 1e-4, f_n * 1e4, 64)
    g = ss.r * s0 @ ss.r.conj().T
    cov = modal_covariance(ss, grid, [g] * grid.size)
    var_x = np.real(ss.p @ cov @ ss.p.conj().T)[0, 0]
    var_v = np.real(ss.pv @ cov @ ss.pv.conj().T)[0, 0]
    # the band misses [0, f_lo] (|H|^2 = 1/w^4 there) and (f_hi, inf) (|H|^2 ~ 1/(2 pi f)^4)
    lo, hi = grid[0], grid[-1]
    exact_x = s0 / (8 * zeta * w**3) - s0 * lo / w**4 - s0 / (3 * (2 * np.pi) ** 4 * hi**3)
    exact_v = s0 / (8 * zeta * w) - s0 * (2 * np.pi) ** 2 * lo**3 / (3 * w**4) \
        - s0 / ((2 * np.pi) ** 2 * hi)
    assert var_x == pytest.approx(exact_x, rel=1e-7)
    assert var_v == pytest.approx(exact_v, rel=1e-6)
    assert np.sqrt(var_v / var_x) / (2 * np.pi) == pytest.approx(f_n, rel=1e-5)


def test_two_dof_nonproportional_damping_against_quadrature() -> None:
    k = np.array([[40.0, -12.0], [-12.0, 55.0]])
    c = np.array([[0.30, 0.12], [0.12, 0.05]])  # not a combination of I and K
    ss = StateSpace.of(_system(k, c))
    grid = np.array([0.05, 0.3, 0.8, 1.1, 1.6, 3.0])
    rng = np.random.default_rng(4)
    sfs = []
    for _ in grid:
        a = rng.standard_normal((2, 2))
        sfs.append(a @ a.T)
    cov = modal_covariance(ss, grid, [ss.r @ s @ ss.r.conj().T for s in sfs])
    exact = np.real(ss.p @ cov @ ss.p.conj().T)
    f = np.linspace(grid[0], grid[-1], 400_001)
    wts = np.full(f.size, f[1] - f[0])
    wts[[0, -1]] *= 0.5
    a = np.clip(np.searchsorted(grid, f, side="right") - 1, 0, grid.size - 2)
    t = ((f - grid[a]) / (grid[a + 1] - grid[a]))[:, None, None]
    sfa = np.array(sfs)
    sf = (1 - t) * sfa[a] + t * sfa[a + 1]
    om = (2 * np.pi * f)[:, None, None]
    h = np.linalg.inv(k[None] - om * om * np.eye(2)[None] + 1j * om * c[None])
    acc = np.einsum("n,nij,njk,nlk->il", wts, h, sf, h.conj()).real
    np.testing.assert_allclose(exact, acc, rtol=2e-5, atol=1e-9 * np.abs(acc).max())


@pytest.mark.parametrize("nu_t, rel", [(30.0, 0.02), (1e3, 0.005), (1e5, 0.002)])
def test_davenport_peak_factor_against_poisson_maximum(nu_t: float, rel: float) -> None:
    """The asymptotic formula approaches the exact mean of the Poisson law as nu T grows."""
    def survival(g: float) -> float:
        return 1.0 - np.exp(-nu_t * np.exp(-0.5 * g * g))

    mean_max, _ = quad(survival, 0.0, 40.0, limit=200)
    assert davenport_peak_factor(nu_t, 1.0) == pytest.approx(mean_max, rel=rel)
