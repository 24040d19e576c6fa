"""Random response of a :class:`ModalSystem` to the turbulent wind (one-sided spectra, I = 1).

Modal load cross-spectrum (N x N, real: the coherence is real)::

    S_F(f) = sum_c S_c(f) Q_c Coh_c(f) Q_c^T,   Q_c = Phi^T B_c   (c = u, v, w)

with the wind package's target spectra ``S_c`` and coherence ``Coh_c`` of the grid points (the
gusts the time-domain loads interpolate); for a field sampled every ``dt`` and interpolated
linearly in time the spectra are ``S_c sinc^4(f dt)`` (``ModalSystem.sample_step``).
Separable coherence on the line grid factorises as ``Coh = V (x) X``: ``X_ij = rho^|i - j|``
(``rho = exp(-f C_x dx / U)``) has the Cholesky factor
of a first-order Markov chain, applied to ``Q`` by a two-term recursion along x, and the small
layer factor ``V`` by an eigen-factor. Davenport coherence is formed densely.

State space ``z' = A z + [0; F]``, ``A = [[0, I], [-K, -C]] = Psi Lambda Psi^-1``; then
``H(f) = P D(f) R`` with ``P`` the top (displacement) rows of ``Psi``, ``R`` the right half of
``Psi^-1``, ``D = diag(1 / (2 pi i f - lambda_k))``. With ``G(f) = R S_F(f) R^H`` linear in f
between the spectral points, ``W_kl = int G_kl(f) D_k D_l^* df`` is integrated in closed form
(partial fractions, ``1/(a b) = (1/a + 1/b) / (a + b)``, logarithms), so resonance peaks of any
width are integrated exactly; the modal covariance is ``P W P^H`` (velocities: the bottom rows).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from ..wind import coherence, frequencies, target_spectrum
from ._system import ModalSystem

COMPONENTS = ("u", "v", "w")


def spectral_grid(system: ModalSystem, n: int) -> np.ndarray:
    """(n,) log-spaced frequencies [Hz] from the wind record's lowest to its highest frequency
    (the band of the time-domain field: ``pantowind.wind.frequencies``)."""
    f = frequencies(system.wind)
    return np.geomspace(f[0], f[-1], int(n))


def modal_load_spectrum(system: ModalSystem, f: float) -> np.ndarray:
    """(N, N) one-sided cross-spectrum [1/s^4 per Hz... per unit modal mass] of the modal gust
    loads at ``f`` [Hz] for turbulence intensity 1 (it scales with I^2)."""
    s = system.wind
    u = system.mean_speed
    grid = system.grid
    z = np.asarray(grid.layer_heights, dtype=float)
    out = np.zeros((system.n_modes, system.n_modes))
    for c, comp in enumerate(COMPONENTS):
        q = system.load[c]  # (N, n_layers, nx)
        if not np.any(q):
            continue
        sc = float(target_spectrum(comp, f, u, 1.0, s)) * np.sinc(f * system.sample_step) ** 4
        if s.coherence == "separable":
            r = _markov_factor(q, np.exp(-f * s.decay_along_track(comp) * grid.spacing / u))
            v = np.exp(-f * s.decay_vertical(comp) * np.abs(z[:, None] - z[None, :]) / u)
            r = np.einsum("mlj,lk->mkj", r, _psd_factor(v)).reshape(q.shape[0], -1)
            out += sc * (r @ r.T)
        else:
            pts = grid.points
            coh = coherence(comp, f, pts[:, None, 0] - pts[None, :, 0],
                            pts[:, None, 2] - pts[None, :, 2], u, s)
            qf = q.reshape(q.shape[0], -1)
            out += sc * (qf @ coh @ qf.T)
    return out


def _markov_factor(q: np.ndarray, rho: float) -> np.ndarray:
    """``Q L`` along the last axis, ``L L^T = [rho^|i - j|]`` (L[i, j] = rho^(i-j) s_j, i >= j,
    s_0 = 1, s_j = sqrt(1 - rho^2)): ``y_j = Q_j + rho y_{j+1}`` from the end, then ``s_j y_j``."""
    y = lfilter([1.0], [1.0, -rho], q[..., ::-1], axis=-1)[..., ::-1]
    y[..., 1:] *= np.sqrt(max(1.0 - rho * rho, 0.0))
    return y


def _psd_factor(v: np.ndarray) -> np.ndarray:
    """F with F F^T = v for a symmetric non-negative definite ``v`` (eigen-factor)."""
    lam, e = np.linalg.eigh(v)
    return e * np.sqrt(np.clip(lam, 0.0, None))


@dataclass
class StateSpace:
    """Eigen-decomposition of the modal state-space matrix: ``lam`` (2N,), ``p`` (N, 2N)
    displacement rows, ``pv`` (N, 2N) velocity rows of Psi, ``r`` (2N, N) right half of Psi^-1."""

    lam: np.ndarray
    p: np.ndarray
    pv: np.ndarray
    r: np.ndarray

    @classmethod
    def of(cls, system: ModalSystem) -> StateSpace:
        n = system.n_modes
        a = np.block([[np.zeros((n, n)), np.eye(n)], [-system.stiffness, -system.damping]])
        lam, psi = np.linalg.eig(a)
        if np.any(lam.real >= 0):
            raise ValueError("the linearised system has an undamped or unstable mode "
                             f"(largest real part {lam.real.max():.3g} 1/s)")
        inv = np.linalg.inv(psi)
        return cls(lam, psi[:n], psi[n:], inv[:, n:])

    def transfer_diag(self, f: float) -> np.ndarray:
        """(2N,) D(f) = 1 / (2 pi i f - lambda)."""
        return 1.0 / (2j * np.pi * f - self.lam)


def projected_load_spectra(system: ModalSystem, ss: StateSpace, grid: np.ndarray
                           ) -> list[np.ndarray]:
    """``G(f) = R S_F(f) R^H`` (2N, 2N) at the frequencies ``grid`` [Hz], I = 1."""
    rr, ri = np.ascontiguousarray(ss.r.real), np.ascontiguousarray(ss.r.imag)
    rh = np.ascontiguousarray(ss.r.conj().T)
    out = []
    for f in grid:
        sf = modal_load_spectrum(system, f)
        out.append(((rr @ sf) + 1j * (ri @ sf)) @ rh)
    return out


def modal_covariance(ss: StateSpace, grid: np.ndarray, gs: list[np.ndarray]) -> np.ndarray:
    """``W`` (2N, 2N) of the module docstring, with ``G`` (``gs``, at the frequencies ``grid``
    [Hz]) linear in between."""
    lam = ss.lam
    mu = lam / (2j * np.pi)  # D_k = 1 / (2 pi i (f - mu_k))
    nu = -np.conj(lam) / (2j * np.pi)  # D_l^* = -1 / (2 pi i (f - nu_l))
    d = -(lam[:, None] + np.conj(lam)[None, :])
    w = np.zeros((lam.size, lam.size), dtype=complex)
    for a in range(grid.size - 1):
        fa, fb = grid[a], grid[a + 1]
        beta = (gs[a + 1] - gs[a]) / (fb - fa)
        alpha = gs[a] - beta * fa
        log_k = np.log(fb - mu) - np.log(fa - mu)
        log_l = np.log(fb - nu) - np.log(fa - nu)
        w += ((alpha + beta * mu[:, None]) * log_k[:, None]
              - (alpha + beta * nu[None, :]) * log_l[None, :]) / (2j * np.pi * d)
    return w


def dof_variances(rows: np.ndarray, ss_rows: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(n,) variances of the DOFs ``rows @ x_modal`` (rows (n, N), ``ss_rows`` the p or pv of
    the state space): diag(Y W Y^H), Y = rows @ ss_rows."""
    y = rows @ ss_rows
    return np.real(((y @ w) * np.conj(y)).sum(axis=1))


def dof_spectrum(row: np.ndarray, ss: StateSpace, gs: list[np.ndarray], grid: np.ndarray,
                 f: np.ndarray) -> np.ndarray:
    """(n_f,) one-sided PSD [m^2/Hz] at frequencies ``f`` of the DOF ``row @ x_modal`` (I = 1),
    ``G`` interpolated linearly from the spectral ``grid`` (0 outside it: the field's band)."""
    y = row @ ss.p
    out = np.zeros(f.size)
    for i, fi in enumerate(f):
        if not grid[0] <= fi <= grid[-1]:
            continue  # outside the field's band
        a = int(np.clip(np.searchsorted(grid, fi) - 1, 0, grid.size - 2))
        t = (fi - grid[a]) / (grid[a + 1] - grid[a])
        g = (1 - t) * gs[a] + t * gs[a + 1]
        yd = y * ss.transfer_diag(fi)
        out[i] = float(np.real(yd @ g @ np.conj(yd)))
    return out
