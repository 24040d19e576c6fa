"""Where the pantographs run: :class:`RunPath`, :func:`run_path`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError
from ._settings import SimulationSettings


@dataclass(frozen=True)
class RunPath:
    """The path of a run (m along the track).

    start_x : position of the last pantograph at t = 0; end_x : where the leading pantograph
    stops; evaluation_window : (2,) the stretch the statistics are taken over; wire_range :
    (first, last) node x over all contact wires; spacing : between pantographs; n_pantographs.
    """

    start_x: float
    end_x: float
    evaluation_window: np.ndarray
    wire_range: tuple[float, float]
    spacing: float
    n_pantographs: int

    @property
    def lead_start(self) -> float:
        """Position of the leading pantograph at t = 0 [m]."""
        return self.start_x + self.spacing * max(self.n_pantographs - 1, 0)

    @property
    def offsets(self) -> np.ndarray:
        """(n_p,) position of each pantograph relative to the leading one [m] (<= 0)."""
        return -self.spacing * np.arange(self.n_pantographs)

    def positions(self, speed: float, t: float) -> np.ndarray:
        """(n_p,) pantograph positions [m] at time ``t`` [s], at ``speed`` [m/s]."""
        return self.lead_start + self.offsets + speed * t

    def duration(self, speed: float) -> float:
        """s until the leading pantograph reaches ``end_x`` at ``speed`` [m/s] (0 if standing)."""
        return (self.end_x - self.lead_start) / speed if speed > 0 else 0.0

    def n_steps(self, speed: float, time_step: float) -> int:
        """Time steps of ``time_step`` [s] that cover :meth:`duration`."""
        return int(math.ceil(self.duration(speed) / time_step - 1e-9))

    def check(self, speed: float, end_given: bool) -> None:
        """ConfigError if the pantographs start or end outside the contact wire (or a standing
        run is given an ``end_x``)."""
        lo, hi = self.wire_range
        lead0 = self.lead_start
        if self.n_pantographs:
            if self.start_x < lo or lead0 > hi:
                raise ConfigError(
                    f"pantographs start at x = {self.start_x:.2f} .. {lead0:.2f} m, outside the "
                    f"contact wire ({lo:.2f} .. {hi:.2f} m)", key="model.start_x")
            if self.end_x > hi or self.end_x <= lead0:
                raise ConfigError(
                    f"end_x = {self.end_x:.2f} m must lie after the leading pantograph's start "
                    f"({lead0:.2f} m) and inside the contact wire (<= {hi:.2f} m)",
                    key="model.end_x")
        if speed <= 0 and end_given:
            raise ConfigError("a stationary run cannot reach end_x", key="model.end_x")


def run_path(model: Any, settings: SimulationSettings, n_pantographs: int) -> RunPath:
    """The :class:`RunPath` of ``n_pantographs`` on ``model`` with ``settings``: ``start_x``,
    ``end_x`` and ``evaluation_window`` of the settings, or their defaults (middle of the first and
    of the last span; the stretch without ``evaluation_margin_spans`` spans at each end)."""
    from ._contact import contact_wire_chains  # numba kernels: not needed for path_for

    chains = contact_wire_chains(model)
    sx = getattr(model, "support_x", None)
    lo = min(ch[2][0] for ch in chains) if chains else 0.0
    hi = max(ch[2][-1] for ch in chains) if chains else 0.0
    return path_for((lo, hi), sx if sx is not None else np.zeros(0), settings, n_pantographs)


def path_for(wire_range: tuple[float, float], support_x: Any, settings: SimulationSettings,
             n_pantographs: int) -> RunPath:
    """The :class:`RunPath` over contact wires spanning ``wire_range`` (first, last node x) [m]
    with supports at ``support_x`` (n,) [m]: what :func:`run_path` makes of a model, here from
    numbers that a catenary design gives without building the model."""
    lo, hi = float(wire_range[0]), float(wire_range[1])
    ux = np.unique(np.asarray(support_x, dtype=float))
    if ux.size >= 2:
        first_mid, last_mid = 0.5 * (ux[0] + ux[1]), 0.5 * (ux[-2] + ux[-1])
        span = float(np.mean(np.diff(ux)))
    else:
        first_mid, last_mid = lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)
        span = 0.0
    start = settings.start_x if settings.start_x is not None else first_mid
    end = settings.end_x if settings.end_x is not None else last_mid
    if settings.evaluation_window is not None:
        window = np.array(settings.evaluation_window, dtype=float)
    elif ux.size >= 2:
        m = settings.evaluation_margin_spans * span
        window = np.array([ux[0] + m, ux[-1] - m])
    else:
        window = np.array([start, end])
    return RunPath(start, end, window, (lo, hi), float(settings.pantograph_spacing),
                   int(n_pantographs))
