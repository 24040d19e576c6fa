"""The time-domain counterpart of the buffeting model: the catenary alone (no pantograph) under a
generated turbulent field, through the dynamics' own integrator and the wire loads (the check of
docs/buffeting.md)."""

from __future__ import annotations

import dataclasses
import types
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..aerodynamics import AerodynamicSettings, WindLoads
from ..dynamics import SimulationSettings, StepView, simulate
from ..wind import LineGrid, WindSettings, generate_field


def wire_response_time_domain(model: Any, q_mean: np.ndarray, mean_speed: float,
                              intensity: float, seed: int, duration: float, dofs: np.ndarray, *,
                              wind: WindSettings | None = None,
                              aerodynamics: AerodynamicSettings | None = None,
                              time_step: float = 0.005, residual_tolerance: float = 0.05
                              ) -> tuple[np.ndarray, np.ndarray]:
    """Displacements from ``q_mean`` of the DOFs ``dofs`` (n,) over ``duration`` [s] of a windy
    run of the catenary without pantographs, starting at rest in the mean-wind static state
    ``q_mean`` (n_dof,). The field is ``generate_field`` on the catenary's line grid with
    ``(mean_speed, intensity, seed)``; loads :class:`WindLoads`; integration
    :func:`pantowind.dynamics.simulate` (Newmark, Rayleigh damping of the model about ``q_mean``).
    Returns ``t`` (n_t,) [s] and ``x`` (n_t, n) [m], one sample per time step."""
    wind = wind or WindSettings()
    grid = LineGrid.for_catenary(model, spacing=wind.grid_spacing)
    field = generate_field(grid, mean_speed, intensity, seed,
                           dataclasses.replace(wind, duration=duration + 2 * time_step))
    loads = WindLoads(model, field, mean_speed, aerodynamics)
    q_mean = np.asarray(q_mean, dtype=float)
    q0 = quasi_static_start(model, q_mean, loads)
    sim = SimulationSettings(time_step=time_step, start_x=0.0, end_x=float(duration),
                             residual_tolerance=residual_tolerance)
    dofs = np.asarray(dofs, dtype=np.int64)
    n_t = int(np.ceil(duration / time_step - 1e-9)) + 1
    out = np.zeros((n_t, dofs.size))
    times = np.zeros(n_t)

    def observe(view: StepView) -> None:
        if view.step < n_t:
            times[view.step] = view.time
            out[view.step] = view.q[dofs] - q_mean[dofs]

    simulate(types.SimpleNamespace(model=model, q=q_mean), [], 1.0, sim, loads=loads,
             initial=(q0, np.zeros(0)), observer=observe)
    return times, out


def quasi_static_start(model: Any, q_mean: np.ndarray, loads: WindLoads) -> np.ndarray:
    """(n_dof,) ``q_mean + K_t^-1 (f(0) - f_mean)``: the linear static response to the gusts at
    t = 0, so that a run starts near its stationary state (only the resonant part of the start-up
    transient is left to decay)."""
    free = np.asarray(model.free_dofs, dtype=np.int64)
    f0 = loads.force(0.0, q_mean)
    still = WindLoads(model, None, loads.mean_speed, loads.settings).force(0.0, q_mean)
    k = sp.csc_matrix(model.tangent_stiffness(q_mean))[free][:, free]
    q0 = q_mean.copy()
    q0[free] += spla.spsolve(k, (f0 - still)[free])
    return q0


def batch_std(x: np.ndarray, n_batches: int) -> tuple[float, float]:
    """Standard deviation of the records ``x`` (n_records, n_t) or (n_records, n_t, n_points),
    pooled over the records and the points (each about its own mean), and its relative sampling
    error: every record is cut into ``n_batches`` batches; the batch mean squares ``v`` (averaged
    over the points) give ``sigma^2 = mean(v)`` and the error of sigma
    ``0.5 std(v) / (sqrt(n) mean(v))`` (n batches in all; batches taken as independent, so make
    them several correlation times long)."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 2:
        x = x[:, :, None]
    x = x - x.mean(axis=1, keepdims=True)
    n = x.shape[1] // n_batches
    b = x[:, : n * n_batches].reshape(x.shape[0], n_batches, n, x.shape[2])
    v = (b**2).mean(axis=(2, 3)).ravel()
    return float(np.sqrt(v.mean())), float(0.5 * v.std(ddof=1) / (np.sqrt(v.size) * v.mean()))


def record_sampling_error(x: np.ndarray, time_step: float, segment: float = 20.0) -> float:
    """Relative random error of the RMS of one record ``x`` (n_t,) sampled every ``time_step``
    [s], for a Gaussian process with the record's own spectrum (Welch, ``segment`` [s] long
    segments): ``1 / (2 sqrt(B_e T))``, ``B_e = (int S df)^2 / int S^2 df`` (Bendat & Piersol,
    Random Data, Sec. 8.2). It uses the record alone, not a model of it."""
    from scipy.signal import welch

    x = np.asarray(x, dtype=float)
    f, s = welch(x, fs=1.0 / time_step, nperseg=min(x.size, int(round(segment / time_step))),
                 detrend="constant")
    b_e = np.trapezoid(s, f) ** 2 / np.trapezoid(s * s, f)
    return float(0.5 / np.sqrt(b_e * x.size * time_step))
