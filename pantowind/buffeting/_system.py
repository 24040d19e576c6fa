"""The catenary linearised about its mean-wind static state, in a modal basis.

``M x'' + (C_R + C_a) x' + (K_t + K_a) x = B g(t)`` on the free DOFs: ``M`` the catenary's mass,
``K_t`` its tangent at the mean-wind state, ``C_R = alpha M + beta K_t`` the Rayleigh damping of
the dynamics (its ``K0`` is the same tangent), ``C_a`` and ``B`` the aerodynamic damping and the
gust matrix of :func:`pantowind.aerodynamics.linearised_wire_loads`, ``K_a = -df_wind/dq`` the
change of the mean wind load with the wires' orientation (central differences of the loads along
each mode). Projected on the mass-normalised modes ``Phi`` of ``(K_t, M)`` below a cut-off.
"""

from __future__ import annotations

import types
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..aerodynamics import AerodynamicSettings, WindLoads, linearised_wire_loads
from ..errors import SimulationError
from ..wind import LineGrid, WindSettings

#: Modal amplitude of the central differences of K_a: largest node displacement [m].
STIFFNESS_STEP = 1e-4


@dataclass
class ModalSystem:
    """The linearised catenary in modal coordinates (shapes in brackets, N modes).

    model, q_mean (n_dof,) the mean-wind static configuration, mean_speed U [m/s], wind the
    :class:`WindSettings`, grid the :class:`LineGrid` of the gusts; free (n_free,) free DOFs;
    frequencies_hz (N,) undamped frequencies of (K_t, M); phi (n_free, N) mass-normalised modes;
    stiffness (N, N) ``Phi^T (K_t + K_a) Phi`` [1/s^2]; damping (N, N) ``Phi^T (C_R + C_a) Phi``
    [1/s]; load (3, N, n_layers, nx) ``Phi^T B`` per gust component (u, v, w) and grid point
    [N s/m per unit modal mass]; sample_step [s]: the gust spectra are those of a field sampled
    at this step and interpolated linearly in time (0: the target spectra themselves).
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

    @property
    def n_modes(self) -> int:
        return int(self.frequencies_hz.size)

    def subset(self, n: int) -> ModalSystem:
        """The same system on its first ``n`` modes."""
        return ModalSystem(self.model, self.q_mean, self.mean_speed, self.wind, self.grid,
                           self.free, self.frequencies_hz[:n], self.phi[:, :n],
                           self.stiffness[:n, :n], self.damping[:n, :n], self.load[:, :n],
                           self.sample_step)


def zero_field(grid: LineGrid, mean_speed: float) -> Any:
    """A gust-free field on ``grid`` (what :class:`WindLoads` needs to place its Gauss points)."""
    return types.SimpleNamespace(time=np.array([0.0, 1.0]),
                                 velocity=np.zeros((3, grid.n_points, 2)), points=grid.points,
                                 x=grid.x, layer_names=grid.layer_names, mean_speed=mean_speed)


def modes_below(model: Any, q_mean: np.ndarray, cutoff_hz: float, max_modes: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(free, frequencies_hz, phi)``: the modes of ``(K_t(q_mean), M)`` on the free DOFs up to
    ``cutoff_hz`` (shift-invert Lanczos, more modes requested until one lies above the cut-off)."""
    free = np.asarray(model.free_dofs, dtype=np.int64)
    k = sp.csc_matrix(model.tangent_stiffness(q_mean))[free][:, free]
    m = sp.csc_matrix(model.mass)[free][:, free]
    sigma = -(2 * np.pi * 0.01) ** 2
    n = min(64, free.size - 2)
    while True:
        lam, vec = spla.eigsh(k, k=n, M=m, sigma=sigma, which="LM")
        order = np.argsort(lam)
        lam, vec = lam[order], vec[:, order]
        f = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
        if f[-1] > cutoff_hz or n >= free.size - 2:
            keep = f <= cutoff_hz
            return free, f[keep], vec[:, keep]
        if n >= max_modes:
            raise SimulationError(f"more than {max_modes} modes below {cutoff_hz:g} Hz; lower "
                                  "the cut-off or raise max_modes")
        # mode count grows about linearly with frequency on a line of wires: extrapolate
        n = min(int(n * 1.2 * cutoff_hz / max(f[-1], 1e-3)) + 16, max_modes, free.size - 2)


def modal_system(model: Any, q_mean: np.ndarray, mean_speed: float, wind: WindSettings,
                 aerodynamics: AerodynamicSettings | None, rayleigh: tuple[float, float],
                 cutoff_hz: float, max_modes: int) -> ModalSystem:
    """The :class:`ModalSystem` of ``model`` about ``q_mean`` (n_dof,) in the mean wind
    ``mean_speed`` [m/s] with Rayleigh ``(alpha [1/s], beta [s])``, modes up to ``cutoff_hz``."""
    q_mean = np.asarray(q_mean, dtype=float)
    grid = LineGrid.for_catenary(model, spacing=wind.grid_spacing)
    loads = WindLoads(model, zero_field(grid, mean_speed), mean_speed, aerodynamics)
    lin = linearised_wire_loads(loads, q_mean)
    free, f, phi = modes_below(model, q_mean, cutoff_hz, max_modes)
    w2 = (2 * np.pi * f) ** 2
    alpha, beta = rayleigh
    ca = sp.csr_matrix(lin.damping)[free][:, free]
    damping = alpha * np.eye(f.size) + beta * np.diag(w2) + phi.T @ (ca @ phi)
    stiffness = np.diag(w2) + _aerodynamic_stiffness(loads, q_mean, free, phi)
    load = (phi.T @ sp.csr_matrix(lin.gust)[free]).reshape(f.size, grid.n_layers, grid.nx, 3)
    return ModalSystem(model, q_mean, float(mean_speed), wind, grid, free, f, phi, stiffness,
                       damping, np.moveaxis(load, -1, 0))


def _aerodynamic_stiffness(loads: WindLoads, q: np.ndarray, free: np.ndarray, phi: np.ndarray
                           ) -> np.ndarray:
    """(N, N) ``-Phi^T (df_wind/dq) Phi``: central differences of the mean wind load along each
    mode (amplitude :data:`STIFFNESS_STEP` at the largest node displacement)."""
    out = np.empty((phi.shape[1], phi.shape[1]))
    dq = np.zeros(q.size)
    for j in range(phi.shape[1]):
        eps = STIFFNESS_STEP / max(np.abs(phi[:, j]).max(), 1e-300)
        dq[free] = eps * phi[:, j]
        df = loads.force(0.0, q + dq) - loads.force(0.0, q - dq)
        out[:, j] = -(phi.T @ df[free]) / (2 * eps)
    return out
