"""The buffeting analysis of a catenary at one mean speed: converged modal solution, RMS of every
wire node, peak factors and the expected maximum lateral deviation of the contact wire."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from ..aerodynamics import AerodynamicSettings
from ..wind import WindSettings
from ._peak import davenport_peak_factor
from ._response import (
    StateSpace,
    dof_spectrum,
    dof_variances,
    node_variances,
    projected_load_spectra,
    real_covariance,
    refine_grid,
    spectral_grid,
    streamed_covariances,
)
from ._settings import BuffetingSettings
from ._system import ModalSystem, modal_system


@dataclass
class WireNodes:
    """The wire nodes the results are given at: ``x`` (n,) reference x [m], ``kind`` (n,) beam kind
    (0 contact wire, 1 messenger, 2 stitch wire), ``y_dof``, ``z_dof`` (n,) their DOFs."""

    x: np.ndarray
    kind: np.ndarray
    y_dof: np.ndarray
    z_dof: np.ndarray

    @classmethod
    def of(cls, model: Any) -> WireNodes:
        d = np.asarray(model.beam_dofs)
        k = np.asarray(model.beam_kind)
        first = np.concatenate([d[:, 0:3], d[:, 6:9]])
        kinds = np.concatenate([k, k])
        _, idx = np.unique(first[:, 0], return_index=True)
        first, kinds = first[idx], kinds[idx]
        x = np.asarray(model.q_initial)[first[:, 0]]
        order = np.lexsort((x, kinds))
        return cls(x[order], kinds[order], first[order, 1], first[order, 2])


@dataclass
class BuffetingResponse:
    """RMS response at one mean speed for turbulence intensity 1 (everything RMS scales with I).

    nodes : :class:`WireNodes`; ``y_mean``, ``z_mean`` (n,) mean-wind static positions [m];
    ``rms_lateral``, ``rms_vertical`` (n,) [m per unit I]; ``crossing_rate_lateral`` (n,) [Hz]
    (``sigma_ydot / (2 pi sigma_y)``, independent of I); ``n_modes``, ``cutoff_hz``,
    ``spectrum_points``; ``error_modes`` and ``error_grid``: largest change of a contact-wire RMS
    (lateral or vertical, relative to the largest) when the basis is cut to the modes below half
    the cut-off, and when every other spectral point is dropped; ``cpu_s`` the time it took.
    ``covariance`` (2N, 2N) the ``W`` of the solution; ``spectra`` the ``G`` at the spectral
    points, formed on first use by the spectrum methods (not kept by the solution itself: on a
    long line they are ~0.1 GB each).
    """

    mean_speed: float
    nodes: WireNodes
    y_mean: np.ndarray
    z_mean: np.ndarray
    rms_lateral: np.ndarray
    rms_vertical: np.ndarray
    crossing_rate_lateral: np.ndarray
    n_modes: int
    cutoff_hz: float
    spectrum_points: int
    error_modes: float
    error_grid: float
    cpu_s: float
    system: ModalSystem = field(repr=False)
    state_space: StateSpace = field(repr=False)
    spectra: list | None = field(repr=False, default=None)
    covariance: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    grid: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))

    def spectrum(self, dof: int, f: np.ndarray, intensity: float) -> np.ndarray:
        """One-sided PSD [m^2/Hz] of the displacement of ``dof`` at ``f`` [Hz] for ``intensity``."""
        row = _rows(self.system, np.array([dof]))[0]
        return intensity**2 * dof_spectrum(row, self.state_space, self.load_spectra(), self.grid,
                                           np.asarray(f, dtype=float))

    def load_spectra(self) -> list:
        """``G(f) = R S_F(f) R^H`` (2N, 2N) at the spectral points (formed once, then kept)."""
        if self.spectra is None:
            self.spectra = projected_load_spectra(self.system, self.state_space, self.grid)
        return self.spectra

    def record_rms(self, dof: int, intensity: float, record: float) -> float:
        """Expected RMS [m] of the displacement of ``dof`` about its mean over a record of
        ``record`` [s]: ``sqrt(sigma^2 - int S(f) sinc^2(pi f T) df)`` (the variance of the record's
        mean removed; what a finite time-domain record estimates). The integral runs on a log grid
        up to 40 / T (the weight is below 1e-4 beyond)."""
        row = _rows(self.system, np.array([dof]))[0]
        var = intensity**2 * float(dof_variances(row[None], self.state_space.p, self.covariance)[0])
        f = np.geomspace(self.grid[0], min(self.grid[-1], 40.0 / record), 400)
        s = intensity**2 * dof_spectrum(row, self.state_space, self.load_spectra(), self.grid, f)
        lost = np.trapezoid(s * np.sinc(f * record) ** 2, f)
        return float(np.sqrt(max(var - lost, 0.0)))

    def sampling_error(self, dof: int, record: float) -> float:
        """Relative random error of an RMS estimated from one record of ``record`` [s] of the
        displacement of ``dof``, for a Gaussian process with this spectrum (Bendat & Piersol,
        Random Data, 4th ed., Sec. 8.2): ``0.5 / sqrt(B_e T)``, ``B_e = (int S df)^2 / int S^2
        df`` the statistical bandwidth (independent of I)."""
        row = _rows(self.system, np.array([dof]))[0]
        f = np.geomspace(self.grid[0], self.grid[-1], 4000)
        s = dof_spectrum(row, self.state_space, self.load_spectra(), self.grid, f)
        b_e = np.trapezoid(s, f) ** 2 / np.trapezoid(s * s, f)
        return float(0.5 / np.sqrt(b_e * record))

    def peak_lateral(self, intensity: float, duration: float) -> np.ndarray:
        """(n,) expected largest ``|y|`` [m] of every node over ``duration`` [s] at intensity I:
        ``|y_mean| + g sigma_y`` with Davenport's peak factor ``g(nu T)``."""
        g = davenport_peak_factor(self.crossing_rate_lateral, duration)
        return np.abs(self.y_mean) + g * intensity * self.rms_lateral


def _rows(system: ModalSystem, dofs: np.ndarray) -> np.ndarray:
    """(n, N) modal rows of the DOFs ``dofs`` (zero for fixed DOFs)."""
    index = np.full(system.model.n_dof, -1, dtype=np.int64)
    index[system.free] = np.arange(system.free.size)
    pos = index[np.asarray(dofs, dtype=np.int64)]
    rows = np.zeros((pos.size, system.n_modes))
    rows[pos >= 0] = system.phi[pos[pos >= 0]]
    return rows


def _rms(system: ModalSystem, ss: StateSpace, w: np.ndarray, dofs_y: np.ndarray,
         dofs_z: np.ndarray, velocity: bool = True) -> tuple[np.ndarray, ...]:
    """RMS of the DOFs ``dofs_y`` and ``dofs_z`` and (``velocity``) of the velocities of
    ``dofs_y`` (I = 1), from the modal covariances (never the full DOF covariance)."""
    ry, rz = _rows(system, dofs_y), _rows(system, dofs_z)
    t = real_covariance(ss.p, w)
    out = [node_variances(ry, t), node_variances(rz, t)]
    if velocity:
        out.append(node_variances(ry, real_covariance(ss.pv, w)))
    return tuple(np.sqrt(np.maximum(v, 0.0)) for v in out)


def _change(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    return max(float(np.abs(x - y).max() / max(np.abs(x).max(), 1e-300)) for x, y in zip(a, b,
                                                                                          strict=True))


def buffeting_response(model: Any, q_mean: np.ndarray, mean_speed: float, wind: WindSettings,
                       aerodynamics: AerodynamicSettings | None, rayleigh: tuple[float, float],
                       settings: BuffetingSettings | None = None) -> BuffetingResponse:
    """The converged buffeting response of ``model`` about its mean-wind static configuration
    ``q_mean`` (n_dof,) at ``mean_speed`` [m/s] (docs/buffeting.md): the modal cut-off is doubled
    and the spectral grid refined (2n - 1 points) until dropping half of either changes no
    contact-wire RMS by more than ``settings.tolerance`` of the largest. A larger cut-off adds
    only the modes above the previous one; a refined grid reuses the modal load spectra of the
    points it keeps. It runs on one BLAS thread (as the dynamics do): on a machine shared with
    other runs more threads mostly spin (3-4x the CPU time, docs/buffeting.md)."""
    with threadpool_limits(limits=1, user_api="blas"):
        return _converged_response(model, q_mean, mean_speed, wind, aerodynamics, rayleigh,
                                   settings or BuffetingSettings())


def _converged_response(model: Any, q_mean: np.ndarray, mean_speed: float, wind: WindSettings,
                        aerodynamics: AerodynamicSettings | None, rayleigh: tuple[float, float],
                        s: BuffetingSettings) -> BuffetingResponse:
    t0 = time.process_time()
    nodes = WireNodes.of(model)
    cw = nodes.kind == 0
    cutoff = s.mode_cutoff_hz or 2.0 * wind.max_frequency
    max_points = 8 * (int(s.spectrum_points) - 1) + 1

    def build(cut: float, previous: ModalSystem | None) -> ModalSystem:
        sys_ = modal_system(model, q_mean, mean_speed, wind, aerodynamics, rayleigh, cut,
                            s.max_modes, previous)
        sys_.sample_step = wind.time_step if s.sampled_field else 0.0
        return sys_

    system = build(cutoff, None)
    grid = spectral_grid(system, int(s.spectrum_points))
    cache: dict = {}
    spaces: dict[int, StateSpace] = {}  # by basis size: a larger basis starts with the same modes

    def space(sys_: ModalSystem) -> StateSpace:
        if sys_.n_modes not in spaces:
            spaces[sys_.n_modes] = StateSpace.of(sys_)
        return spaces[sys_.n_modes]

    while True:
        ss = space(system)
        n_half = max(int(np.searchsorted(system.frequencies_hz, 0.5 * cutoff, side="right")), 1)
        half = system.subset(n_half)
        ss3 = space(half)
        w, w2, w3 = streamed_covariances(system, ss, grid, n_half, ss3, cache)
        ry, rz, rvy = _rms(system, ss, w, nodes.y_dof, nodes.z_dof)
        # the same with every other spectral point, and with the modes below half the cut-off
        err_grid = _change((ry[cw], rz[cw]),
                           _rms(system, ss, w2, nodes.y_dof[cw], nodes.z_dof[cw], False))
        err_modes = _change((ry[cw], rz[cw]),
                            _rms(half, ss3, w3, nodes.y_dof[cw], nodes.z_dof[cw], False))
        if err_modes > s.tolerance and system.n_modes < s.max_modes:
            cutoff *= 2.0
            system, cache = build(cutoff, system), {}
            continue
        if err_grid > s.tolerance and grid.size < max_points:
            grid = refine_grid(grid)
            continue
        break
    q = np.asarray(q_mean, dtype=float)
    nu = rvy / (2 * np.pi * np.where(ry > 0, ry, 1.0))
    return BuffetingResponse(float(mean_speed), nodes, q[nodes.y_dof], q[nodes.z_dof], ry, rz, nu,
                             system.n_modes, cutoff, grid.size, err_modes, err_grid,
                             time.process_time() - t0, system, ss, grid=grid, covariance=w)
