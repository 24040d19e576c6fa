"""The catenary linearised about its mean-wind static state, in a modal basis.

``M x'' + (C_R + C_a) x' + (K_t + K_a) x = B g(t)`` on the free DOFs: ``M`` the catenary's mass,
``K_t`` its tangent at the mean-wind state, ``C_R = alpha M + beta K_t`` the Rayleigh damping of
the dynamics (its ``K0`` is the same tangent), ``C_a`` and ``B`` the aerodynamic damping and the
gust matrix of :func:`pantowind.aerodynamics.linearised_wire_loads`, ``K_a = -df_wind/dq`` the
change of the mean wind load with the wires' orientation (central differences of the loads along
each mode). Projected on the mass-normalised modes ``Phi`` of ``(K_t, M)`` below a cut-off,
found slice by slice (shift-invert Lanczos about a moving shift, :func:`modes_between`), so that a
larger cut-off adds only the modes above the previous one.
"""

from __future__ import annotations

import types
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from ..aerodynamics import AerodynamicSettings, WindLoads, linearised_wire_loads
from ..errors import SimulationError
from ..wind import LineGrid, WindSettings

#: Modal amplitude of the central differences of K_a: largest node displacement [m].
STIFFNESS_STEP = 1e-4
#: Eigenpairs requested per shift-invert slice (the Lanczos cost grows with its square).
SLICE_MODES = 120
#: Modes whose load differences are projected together in one product (K_a).
STIFFNESS_BATCH = 64


@dataclass
class ModalSystem:
    """The linearised catenary in modal coordinates (shapes in brackets, N modes).

    model, q_mean (n_dof,) the mean-wind static configuration, mean_speed U [m/s], wind the
    :class:`WindSettings`, grid the :class:`LineGrid` of the gusts; free (n_free,) free DOFs;
    frequencies_hz (N,) undamped frequencies of (K_t, M); phi (n_free, N) mass-normalised modes;
    stiffness (N, N) ``Phi^T (K_t + K_a) Phi`` [1/s^2]; damping (N, N) ``Phi^T (C_R + C_a) Phi``
    [1/s]; load (3, N, n_layers, nx) ``Phi^T B`` per gust component (u, v, w) and grid point
    [N s/m per unit modal mass]; sample_step [s]: the gust spectra are those of a field sampled
    at this step and interpolated linearly in time (0: the target spectra themselves);
    cutoff_hz [Hz]: every mode up to it is in the basis (0: not known, e.g. a :meth:`subset`);
    loads, linearised: the :class:`WindLoads` and their linearisation (reused by a larger basis).
    """

    model: Any
    q_mean: np.ndarray
    mean_speed: float
    wind: WindSettings
    grid: LineGrid
    free: np.ndarray
    frequencies_hz: np.ndarray
    phi: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    load: np.ndarray
    sample_step: float = 0.0
    cutoff_hz: float = 0.0
    loads: Any = field(default=None, repr=False)
    linearised: Any = field(default=None, repr=False)

    @property
    def n_modes(self) -> int:
        return int(self.frequencies_hz.size)

    def subset(self, n: int) -> ModalSystem:
        """The same system on its first ``n`` modes."""
        return ModalSystem(self.model, self.q_mean, self.mean_speed, self.wind, self.grid,
                           self.free, self.frequencies_hz[:n], self.phi[:, :n],
                           self.stiffness[:n, :n], self.damping[:n, :n], self.load[:, :n],
                           self.sample_step, 0.0, self.loads, self.linearised)


def zero_field(grid: LineGrid, mean_speed: float) -> Any:
    """A gust-free field on ``grid`` (what :class:`WindLoads` needs to place its Gauss points)."""
    return types.SimpleNamespace(time=np.array([0.0, 1.0]),
                                 velocity=np.zeros((3, grid.n_points, 2)), points=grid.points,
                                 x=grid.x, layer_names=grid.layer_names, mean_speed=mean_speed)


def modes_below(model: Any, q_mean: np.ndarray, cutoff_hz: float, max_modes: int,
                known: tuple[float, np.ndarray, np.ndarray] | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(free, frequencies_hz, phi)``: the modes of ``(K_t(q_mean), M)`` on the free DOFs up to
    ``cutoff_hz``, mass-normalised, in increasing frequency. ``known = (cutoff, f, phi)``: every
    mode up to ``cutoff`` [Hz] already found; only those above it are computed."""
    free = np.asarray(model.free_dofs, dtype=np.int64)
    k = sp.csc_matrix(model.tangent_stiffness(q_mean))[free][:, free]
    m = sp.csc_matrix(model.mass)[free][:, free]
    lam_hi = (2 * np.pi * cutoff_hz) ** 2
    if known is not None and known[0] >= cutoff_hz:
        keep = known[1] <= cutoff_hz
        return free, known[1][keep], known[2][:, keep]
    lo = None if known is None else (2 * np.pi * known[0]) ** 2
    have = 0 if known is None else known[1].size
    lam, vec = modes_between(k, m, lo, lam_hi, max_modes - have)
    f = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
    if known is not None:
        f, vec = np.concatenate([known[1], f]), np.hstack([known[2], vec])
    return free, f, vec


def modes_between(k: sp.spmatrix, m: sp.spmatrix, lam_lo: float | None, lam_hi: float,
                  max_modes: int) -> tuple[np.ndarray, np.ndarray]:
    """Every eigenpair of ``k x = lam m x`` with ``lam_lo < lam <= lam_hi`` [1/s^2] (``lam_lo``
    None: from the lowest), sorted. Slices: shift-invert Lanczos about a shift ``sigma`` returns
    the :data:`SLICE_MODES` eigenvalues nearest to it, so every eigenvalue within the distance
    ``r`` of the farthest returned one is among them; a slice keeps those in its own interval
    ``(current, sigma + r)`` and the next one starts there, its shift placed from the density of
    eigenvalues just found (moved down if its interval would not reach back to ``current``).
    One BLAS thread: the Lanczos steps are memory-bound vector products, which more threads only
    slow down on a loaded machine."""
    with threadpool_limits(limits=1, user_api="blas"):
        return _modes_between(k, m, lam_lo, lam_hi, max_modes)


def _modes_between(k: sp.spmatrix, m: sp.spmatrix, lam_lo: float | None, lam_hi: float,
                   max_modes: int) -> tuple[np.ndarray, np.ndarray]:
    n = k.shape[0]
    nev = min(SLICE_MODES, n - 2)
    current = lam_lo
    sigma = -(2 * np.pi * 0.01) ** 2 if lam_lo is None else lam_lo
    lams, vecs, count = [], [], 0
    while current is None or current < lam_hi:
        lam, vec = spla.eigsh(k, k=nev, M=m, sigma=sigma, which="LM",
                              OPinv=_shift_inverse(k, m, sigma))
        r = float(np.abs(lam - sigma).max())
        if current is not None and sigma - r > current:  # a gap below the slice: shift down
            sigma = current + 0.5 * (sigma - current)
            continue
        top = np.inf if nev >= n - 2 else sigma + r * (1.0 - 1e-9)
        keep = (lam <= top) if current is None else (lam > current) & (lam <= top)
        lams.append(lam[keep])
        vecs.append(vec[:, keep])
        count += int(keep.sum())
        if count > max_modes:
            raise SimulationError(f"more than the allowed modes ({max_modes}) below "
                                  f"{np.sqrt(lam_hi) / (2 * np.pi):g} Hz; lower the cut-off or "
                                  "raise max_modes")
        width = top - (sigma - r if current is None else current)
        current = top
        sigma = current + 0.4 * nev * width / max(int(keep.sum()), 1)
    lam, vec = np.concatenate(lams), np.hstack(vecs)
    order = np.argsort(lam)
    lam, vec = lam[order], vec[:, order]
    keep = lam <= lam_hi
    return lam[keep], vec[:, keep]


def _shift_inverse(k: sp.spmatrix, m: sp.spmatrix, sigma: float) -> spla.LinearOperator:
    """``(K - sigma M)^-1`` by a sparse LU with the symmetric minimum-degree ordering (half the
    fill of the default column ordering on the catenary's matrices)."""
    lu = spla.splu(sp.csc_matrix(k - sigma * m), permc_spec="MMD_AT_PLUS_A")
    return spla.LinearOperator(k.shape, matvec=lu.solve, dtype=float)


def modal_system(model: Any, q_mean: np.ndarray, mean_speed: float, wind: WindSettings,
                 aerodynamics: AerodynamicSettings | None, rayleigh: tuple[float, float],
                 cutoff_hz: float, max_modes: int, previous: ModalSystem | None = None
                 ) -> ModalSystem:
    """The :class:`ModalSystem` of ``model`` about ``q_mean`` (n_dof,) in the mean wind
    ``mean_speed`` [m/s] with Rayleigh ``(alpha [1/s], beta [s])``, modes up to ``cutoff_hz``.
    ``previous``: the same system on a smaller cut-off (its modes and loads are reused)."""
    q_mean = np.asarray(q_mean, dtype=float)
    grid = LineGrid.for_catenary(model, spacing=wind.grid_spacing)
    if previous is not None and previous.loads is not None:
        loads, lin = previous.loads, previous.linearised
    else:
        loads = WindLoads(model, zero_field(grid, mean_speed), mean_speed, aerodynamics)
        lin = linearised_wire_loads(loads, q_mean)
    known = None
    if previous is not None and previous.cutoff_hz > 0:
        known = (previous.cutoff_hz, previous.frequencies_hz, previous.phi)
    free, f, phi = modes_below(model, q_mean, cutoff_hz, max_modes, known)
    w2 = (2 * np.pi * f) ** 2
    alpha, beta = rayleigh
    ca = sp.csr_matrix(lin.damping)[free][:, free]
    damping = alpha * np.eye(f.size) + beta * np.diag(w2) + phi.T @ (ca @ phi)
    stiffness = np.diag(w2) + _aerodynamic_stiffness(loads, q_mean, free, phi)
    load = (phi.T @ sp.csr_matrix(lin.gust)[free]).reshape(f.size, grid.n_layers, grid.nx, 3)
    return ModalSystem(model, q_mean, float(mean_speed), wind, grid, free, f, phi, stiffness,
                       damping, np.moveaxis(load, -1, 0), 0.0, float(cutoff_hz), loads, lin)


def _aerodynamic_stiffness(loads: WindLoads, q: np.ndarray, free: np.ndarray, phi: np.ndarray
                           ) -> np.ndarray:
    """(N, N) ``-Phi^T (df_wind/dq) Phi``: central differences of the mean wind load along each
    mode (amplitude :data:`STIFFNESS_STEP` at the largest node displacement)."""
    n = phi.shape[1]
    out = np.empty((n, n))
    dq = np.zeros(q.size)
    for j0 in range(0, n, STIFFNESS_BATCH):
        cols = range(j0, min(n, j0 + STIFFNESS_BATCH))
        df = np.empty((free.size, len(cols)))
        for c, j in enumerate(cols):
            eps = STIFFNESS_STEP / max(np.abs(phi[:, j]).max(), 1e-300)
            dq[free] = eps * phi[:, j]
            df[:, c] = (loads.force(0.0, q + dq) - loads.force(0.0, q - dq))[free] / (2 * eps)
        out[:, j0:j0 + len(cols)] = -(phi.T @ df)
    return out
