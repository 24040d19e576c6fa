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

The screen's path (:func:`streamed_covariances`) gives the same ``W`` without storing ``G``:
with ``G`` linear on each interval, ``W = E o sum_p (u_p G_p - G_p v_p)`` (``o`` the elementwise
product, ``E_kl = 1 / (2 pi i d_kl)``, ``u_p``, ``v_p`` diagonal weights of the spectral point p
from the logarithms of its two intervals, :func:`point_weights`), so each ``G_p`` is formed,
added to every accumulator that needs it (the grid, every other point of it, the modes below
half the cut-off) and dropped. The eigenvalues of the real ``A`` come in conjugate pairs
(``Psi = [Psi_t, conj(Psi_t)]``, ``R = [R_t; conj(R_t)]``), so ``G`` is known from its top
half ``R_t S_F [R_t^H, R_t^T]``: four real products of N x N matrices instead of a complex
2N x N by N x 2N one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.signal import lfilter

from ..wind import coherence, frequencies, target_spectrum
from ._system import ModalSystem

COMPONENTS = ("u", "v", "w")
#: Largest memory the modal load spectra kept for a refined grid may take [bytes].
CACHE_BYTES = 2.0e9


def spectral_grid(system: ModalSystem, n: int) -> np.ndarray:
    """(n,) log-spaced frequencies [Hz] from the wind record's lowest to its highest frequency
    (the band of the time-domain field: ``pantowind.wind.frequencies``)."""
    f = frequencies(system.wind)
    return np.geomspace(f[0], f[-1], int(n))


def refine_grid(grid: np.ndarray) -> np.ndarray:
    """(2n - 1,) the points of ``grid`` (n,) and the geometric mid-points between them (so that
    every other point of the refined grid is the old one, exactly)."""
    mid = np.sqrt(grid[1:] * grid[:-1])
    out = np.empty(2 * grid.size - 1)
    out[0::2], out[1::2] = grid, mid
    return out


def every_other(n: int) -> np.ndarray:
    """Indices of every other of ``n`` spectral points, the last kept."""
    keep = list(range(0, n, 2))
    if keep[-1] != n - 1:
        keep.append(n - 1)
    return np.array(keep, dtype=np.int64)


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
    displacement rows, ``pv`` (N, 2N) velocity rows of Psi, ``r`` (2N, N) right half of Psi^-1;
    ``paired``: the eigenvalues are N complex ones followed by their N conjugates (every mode
    under-damped), so the bottom half of ``r`` is the conjugate of the top."""

    lam: np.ndarray
    p: np.ndarray
    pv: np.ndarray
    r: np.ndarray
    paired: bool = False

    @classmethod
    def of(cls, system: ModalSystem) -> StateSpace:
        n = system.n_modes
        a = np.block([[np.zeros((n, n)), np.eye(n)], [-system.stiffness, -system.damping]])
        lam, psi = np.linalg.eig(a)
        if np.any(lam.real >= 0):
            raise ValueError("the linearised system has an undamped or unstable mode "
                             f"(largest real part {lam.real.max():.3g} 1/s)")
        top = np.flatnonzero(lam.imag > 0)
        paired = top.size == n
        if paired:  # [Psi_t, conj(Psi_t)]: LAPACK returns the conjugate vectors exactly
            lam = np.concatenate([lam[top], np.conj(lam[top])])
            psi = np.hstack([psi[:, top], np.conj(psi[:, top])])
        inv = np.linalg.inv(psi)
        if paired:
            inv[n:] = np.conj(inv[:n])
        return cls(lam, psi[:n], psi[n:], inv[:, n:], paired)

    def transfer_diag(self, f: float | np.ndarray) -> np.ndarray:
        """(2N,) D(f) = 1 / (2 pi i f - lambda) at ``f`` [Hz]; (m, 2N) for an (m, 1) column of
        frequencies."""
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
    f = np.asarray(f, dtype=float)
    out = np.zeros(f.size)
    inside = np.flatnonzero((f >= grid[0]) & (f <= grid[-1]))  # 0 outside the field's band
    a = np.clip(np.searchsorted(grid, f[inside]) - 1, 0, grid.size - 2)
    t = (f[inside] - grid[a]) / (grid[a + 1] - grid[a])
    # y D(f) [(1 - t) G_a + t G_b] (y D(f))^H, split into the two quadratic forms, so that the
    # frequencies of one interval share the products with G_a and G_b (matrix-matrix)
    for j in np.unique(a):
        sel = np.flatnonzero(a == j)
        yd = y * ss.transfer_diag(f[inside[sel], None])
        qa = np.einsum("ij,ij->i", yd @ gs[j], yd.conj()).real
        qb = np.einsum("ij,ij->i", yd @ gs[j + 1], yd.conj()).real
        out[inside[sel]] = (1.0 - t[sel]) * qa + t[sel] * qb
    return out


def point_weights(lam: np.ndarray, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(u, v)`` (n_points, 2N) complex: the weights of the spectral points in the closed form,
    ``W = E o sum_p (u_p[:, None] G_p - G_p v_p[None, :])`` (module docstring). On the interval
    ``[fa, fb]`` with ``G = G_a (fb - f) / h + G_b (f - fa) / h``, ``mu = lam / (2 pi i)``, ``nu =
    -conj(lam) / (2 pi i)``, ``Lk = log((fb - mu) / (fa - mu)) / h`` (and ``Ll`` with ``nu``):
    ``u_a += (fb - mu) Lk``, ``u_b += (mu - fa) Lk``, ``v_a += (fb - nu) Ll``, ``v_b += (nu - fa)
    Ll``."""
    mu = lam / (2j * np.pi)
    nu = -np.conj(lam) / (2j * np.pi)
    u = np.zeros((grid.size, lam.size), dtype=complex)
    v = np.zeros((grid.size, lam.size), dtype=complex)
    for a in range(grid.size - 1):
        fa, fb = grid[a], grid[a + 1]
        h = fb - fa
        lk = (np.log(fb - mu) - np.log(fa - mu)) / h
        ll = (np.log(fb - nu) - np.log(fa - nu)) / h
        u[a] += (fb - mu) * lk
        u[a + 1] += (mu - fa) * lk
        v[a] += (fb - nu) * ll
        v[a + 1] += (nu - fa) * ll
    return u, v


def closing_factor(lam: np.ndarray) -> np.ndarray:
    """(2N, 2N) ``E_kl = 1 / (2 pi i d_kl)``, ``d_kl = -(lam_k + conj(lam_l))``."""
    return 1.0 / (2j * np.pi * -(lam[:, None] + np.conj(lam)[None, :]))


@njit(cache=True)
def _accumulate_paired(acc, a, b, c, d, u, v):  # pragma: no cover - numba
    """``acc += u G - G v`` with ``G`` from its top half: ``G_tt = (a + b) + i (c - d)``, ``G_tb
    = (a - b) + i (c + d)``, ``G_bt = conj(G_tb)``, ``G_bb = conj(G_tt)`` (N x N real a..d)."""
    n = a.shape[0]
    for k in range(n):
        for m in range(n):
            gtt = complex(a[k, m] + b[k, m], c[k, m] - d[k, m])
            gtb = complex(a[k, m] - b[k, m], c[k, m] + d[k, m])
            acc[k, m] += gtt * (u[k] - v[m])
            acc[k, n + m] += gtb * (u[k] - v[n + m])
            acc[n + k, m] += np.conj(gtb) * (u[n + k] - v[m])
            acc[n + k, n + m] += np.conj(gtt) * (u[n + k] - v[n + m])


@njit(cache=True)
def _accumulate_full(acc, g, u, v):  # pragma: no cover - numba
    """``acc += u G - G v`` (2N x 2N complex ``g``)."""
    n = g.shape[0]
    for k in range(n):
        for m in range(n):
            acc[k, m] += g[k, m] * (u[k] - v[m])


def point_products(ss: StateSpace, sf: np.ndarray) -> tuple[np.ndarray, ...]:
    """What :func:`accumulate_point` needs of ``G = R S_F R^H`` at one point (``sf`` (N, N)
    real): the four real products of its top half if ``ss.paired``, else ``G`` itself."""
    if ss.paired:
        n = sf.shape[0]
        rr, ri = np.ascontiguousarray(ss.r[:n].real), np.ascontiguousarray(ss.r[:n].imag)
        ur, ui = rr @ sf, ri @ sf
        return ur @ rr.T, ui @ ri.T, ui @ rr.T, ur @ ri.T
    g = ((ss.r.real @ sf) + 1j * (ss.r.imag @ sf)) @ ss.r.conj().T
    return (np.ascontiguousarray(g),)


def accumulate_point(acc: np.ndarray, products: tuple[np.ndarray, ...], u: np.ndarray,
                     v: np.ndarray) -> None:
    """``acc += u G - G v`` for one spectral point (``products`` of :func:`point_products`)."""
    if len(products) == 4:
        _accumulate_paired(acc, *products, u, v)
    else:
        _accumulate_full(acc, products[0], u, v)


def streamed_covariances(system: ModalSystem, ss: StateSpace, grid: np.ndarray, half: int,
                         ss_half: StateSpace, cache: dict | None = None
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(W, W_coarse, W_half)``: ``W`` of the module docstring on ``grid``, on every other point
    of it (:func:`every_other`) and of the first ``half`` modes (state space ``ss_half``) on
    ``grid``, in one pass over the points; each modal load spectrum is computed once (or taken
    from ``cache``, a dict frequency -> S_F that is filled as it goes)."""
    coarse = every_other(grid.size)
    slot = {int(p): i for i, p in enumerate(coarse)}
    u, v = point_weights(ss.lam, grid)
    uc, vc = point_weights(ss.lam, grid[coarse])
    uh, vh = point_weights(ss_half.lam, grid)
    n2, h2 = ss.lam.size, ss_half.lam.size
    acc, acc_c = np.zeros((n2, n2), complex), np.zeros((n2, n2), complex)
    acc_h = np.zeros((h2, h2), complex)
    for p, f in enumerate(grid):
        sf = None if cache is None else cache.get(float(f))
        if sf is None:
            sf = modal_load_spectrum(system, float(f))
            if cache is not None and (len(cache) + 1) * sf.nbytes <= CACHE_BYTES:
                cache[float(f)] = sf
        prods = point_products(ss, sf)
        accumulate_point(acc, prods, u[p], v[p])
        if p in slot:
            accumulate_point(acc_c, prods, uc[slot[p]], vc[slot[p]])
        del prods
        accumulate_point(acc_h, point_products(ss_half, np.ascontiguousarray(sf[:half, :half])),
                         uh[p], vh[p])
    return (acc * closing_factor(ss.lam), acc_c * closing_factor(ss.lam),
            acc_h * closing_factor(ss_half.lam))


def real_covariance(rows: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(N, N) ``Re(rows W rows^H)``: the modal covariance of displacements (``rows = p``) or
    velocities (``rows = pv``)."""
    return np.real((rows @ w) @ rows.conj().T)


def node_variances(phi_rows: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(n,) ``diag(phi_rows T phi_rows^T)`` for the modal rows (n, N) of the DOFs."""
    return ((phi_rows @ t) * phi_rows).sum(axis=1)
