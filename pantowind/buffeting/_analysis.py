"""The buffeting analysis of a catenary at one mean speed: converged modal solution, RMS of every
wire node, peak factors and the expected maximum lateral deviation of the contact wire."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..aerodynamics import AerodynamicSettings
from ..wind import WindSettings
from ._peak import davenport_peak_factor
from ._response import (
    StateSpace,
    dof_spectrum,
    dof_variances,
    modal_covariance,
    projected_load_spectra,
    spectral_grid,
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
    spectra: list = field(repr=False, default_factory=list)
    covariance: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    grid: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))

    def spectrum(self, dof: int, f: np.ndarray, intensity: float) -> np.ndarray:
        """One-sided PSD [m^2/Hz] of the displacement of ``dof`` at ``f`` [Hz] for ``intensity``."""
        row = _rows(self.system, np.array([dof]))[0]
        return intensity**2 * dof_spectrum(row, self.state_space, self.spectra, self.grid,
                                           np.asarray(f, dtype=float))

    def record_rms(self, dof: int, intensity: float, record: float) -> float:
        """Expected RMS [m] of the displacement of ``dof`` about its mean over a record of
        ``record`` [s]: ``sqrt(sigma^2 - int S(f) sinc^2(pi f T) df)`` (the variance of the record's
        mean removed; what a finite time-domain record estimates). The integral runs on a log grid
        up to 40 / T (the weight is below 1e-4 beyond)."""
        row = _rows(self.system, np.array([dof]))[0]
        var = intensity**2 * float(dof_variances(row[None], self.state_space.p, self.covariance)[0])
        f = np.geomspace(self.grid[0], min(self.grid[-1], 40.0 / record), 400)
        s = intensity**2 * dof_spectrum(row, self.state_space, self.spectra, self.grid, f)
        lost = np.trapezoid(s * np.sinc(f * record) ** 2, f)
        return float(np.sqrt(max(var - lost, 0.0)))

    def sampling_error(self, dof: int, record: float) -> float:
        """Relative random error of an RMS estimated from one record of ``record`` [s] of the
        displacement of ``dof``, for a Gaussian process with this spectrum (Bendat & Piersol,
        Random Data, 4th ed., Sec. 8.2): ``0.5 / sqrt(B_e T)``, ``B_e = (int S df)^2 / int S^2
        df`` the statistical bandwidth (independent of I)."""
        row = _rows(self.system, np.array([dof]))[0]
        f = np.geomspace(self.grid[0], self.grid[-1], 4000)
        s = dof_spectrum(row, self.state_space, self.spectra, self.grid, f)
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
         dofs_z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RMS of the DOFs ``dofs_y`` and ``dofs_z`` and of the velocities of ``dofs_y`` (I = 1)."""
    ry, rz = _rows(system, dofs_y), _rows(system, dofs_z)
    out = (dof_variances(ry, ss.p, w), dof_variances(rz, ss.p, w), dof_variances(ry, ss.pv, w))
    return tuple(np.sqrt(np.maximum(v, 0.0)) for v in out)


def _half_grid(grid: np.ndarray, gs: list) -> tuple[np.ndarray, list]:
    """Every other spectral point (the last kept)."""
    keep = list(range(0, grid.size, 2))
    if keep[-1] != grid.size - 1:
        keep.append(grid.size - 1)
    return grid[keep], [gs[i] for i in keep]


def _change(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    return max(float(np.abs(x - y).max() / max(np.abs(x).max(), 1e-300)) for x, y in zip(a, b,
                                                                                          strict=True))


def buffeting_response(model: Any, q_mean: np.ndarray, mean_speed: float, wind: WindSettings,
                       aerodynamics: AerodynamicSettings | None, rayleigh: tuple[float, float],
                       settings: BuffetingSettings | None = None) -> BuffetingResponse:
    """The converged buffeting response of ``model`` about its mean-wind static configuration
    ``q_mean`` (n_dof,) at ``mean_speed`` [m/s] (docs/buffeting.md): modes up to the cut-off and
    the spectral grid are doubled until dropping half of either changes no contact-wire RMS by
    more than ``settings.tolerance`` of the largest."""
    s = settings or BuffetingSettings()
    t0 = time.process_time()
    nodes = WireNodes.of(model)
    cw = nodes.kind == 0
    cutoff = s.mode_cutoff_hz or 2.0 * wind.max_frequency
    n_points = int(s.spectrum_points)
    step = wind.time_step if s.sampled_field else 0.0

    def build(cut: float) -> ModalSystem:
        sys_ = modal_system(model, q_mean, mean_speed, wind, aerodynamics, rayleigh, cut,
                            s.max_modes)
        sys_.sample_step = step
        return sys_

    system = build(cutoff)
    while True:
        grid = spectral_grid(system, n_points)
        ss = StateSpace.of(system)
        gs = projected_load_spectra(system, ss, grid)
        w = modal_covariance(ss, grid, gs)
        ry, rz, rvy = _rms(system, ss, w, nodes.y_dof, nodes.z_dof)
        # the same with every other spectral point, and with the modes below half the cut-off
        w2 = modal_covariance(ss, *_half_grid(grid, gs))
        ry2, rz2, _ = _rms(system, ss, w2, nodes.y_dof[cw], nodes.z_dof[cw])
        err_grid = _change((ry[cw], rz[cw]), (ry2, rz2))
        half = system.subset(max(int(np.searchsorted(system.frequencies_hz, 0.5 * cutoff,
                                                     side="right")), 1))
        ss3 = StateSpace.of(half)
        w3 = modal_covariance(ss3, grid, projected_load_spectra(half, ss3, grid))
        ry3, rz3, _ = _rms(half, ss3, w3, nodes.y_dof[cw], nodes.z_dof[cw])
        err_modes = _change((ry[cw], rz[cw]), (ry3, rz3))
        if err_modes > s.tolerance and system.n_modes < s.max_modes:
            cutoff *= 2.0
            system = build(cutoff)
            continue
        if err_grid > s.tolerance and n_points < 8 * int(s.spectrum_points):
            n_points *= 2
            continue
        break
    q = np.asarray(q_mean, dtype=float)
    nu = rvy / (2 * np.pi * np.where(ry > 0, ry, 1.0))
    return BuffetingResponse(float(mean_speed), nodes, q[nodes.y_dof], q[nodes.z_dof], ry, rz, nu,
                             system.n_modes, cutoff, grid.size, err_modes, err_grid,
                             time.process_time() - t0, system, ss, spectra=gs, grid=grid,
                             covariance=w)
