"""The time-domain counterpart of the buffeting model: the catenary alone (no pantograph) under a
generated turbulent field, through the dynamics' own integrator and the wire loads (the check of
docs/buffeting.md)."""

from __future__ import annotations

import dataclasses
import types
from typing import Any

import numpy as np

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
    sim = SimulationSettings(time_step=time_step, start_x=0.0, end_x=float(duration),
                             residual_tolerance=residual_tolerance)
    dofs = np.asarray(dofs, dtype=np.int64)
    n_t = int(np.ceil(duration / time_step - 1e-9)) + 1
    out = np.zeros((n_t, dofs.size))
    times = np.zeros(n_t)
    q_mean = np.asarray(q_mean, dtype=float)

    def observe(view: StepView) -> None:
        if view.step < n_t:
            times[view.step] = view.time
            out[view.step] = view.q[dofs] - q_mean[dofs]

    simulate(types.SimpleNamespace(model=model, q=q_mean), [], 1.0, sim, loads=loads,
             initial=(q_mean.copy(), np.zeros(0)), observer=observe)
    return times, out
