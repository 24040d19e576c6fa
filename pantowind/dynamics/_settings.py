"""The settings of one simulation (:class:`SimulationSettings`), read from a case's tables in one
place (:func:`read_simulation_settings`), and the fixed numbers of the solver strategy.

Every field is validated once, when the object is made (``__post_init__``); a bad value raises
:class:`~pantowind.errors.ConfigError` naming the TOML key it comes from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from ..config import TableReader
from ..errors import ConfigError, Problem

__all__ = ["INTEGRATORS", "SETTING_KEYS", "SimulationSettings", "read_simulation_settings"]

#: The values of ``SimulationSettings.integrator``.
INTEGRATORS = ("newmark", "hht")
#: The values of ``SimulationSettings.linear_solver`` (``_linalg.py``).
LINEAR_SOLVERS = ("auto", "band", "skyline")

# ----------------------------------------------------------------- fixed numbers of the strategy
# Not settings: they change how many operations a step costs, never what a converged step
# satisfies (the same global residual test), and were chosen from measurements (docs/dynamics.md).

#: Tangent refresh (windy runs, ``_refresh.py``): the effective matrix is refactorised with the
#: current tangent after a step that needed two or more global corrections, but at most every
#: ``REFRESH_MIN_STEPS`` steps, and at least every ``REFRESH_MAX_STEPS`` steps.
REFRESH_MIN_STEPS = 8
REFRESH_MAX_STEPS = 50
#: Local phase (``_local.py``): the pantograph window reaches ``WINDOW_BEHIND`` m behind and
#: ``WINDOW_AHEAD`` m ahead of each pantograph and is rebuilt when a pantograph has moved
#: ``WINDOW_TRAVEL`` m; the small window (``SMALL_BEHIND``, ``SMALL_AHEAD``) is used once the
#: residual outside it is within the tolerance.
WINDOW_BEHIND = 140.0
WINDOW_AHEAD = 40.0
WINDOW_TRAVEL = 20.0
SMALL_BEHIND = 30.0
SMALL_AHEAD = 15.0
#: Hot cells (``_local.py``, windy runs): residual left far from the pantographs is corrected on
#: fixed cells of ``HOT_CELL`` m widened by ``HOT_MARGIN`` m on both sides, while it sits in at
#: most ``MAX_HOT_CELLS`` cells and ``MAX_HOT_DOFS`` DOFs, at most ``MAX_CELL_ITERATIONS`` cell
#: corrections per step.
HOT_CELL = 10.0
HOT_MARGIN = 5.0
MAX_HOT_CELLS = 48
MAX_HOT_DOFS = 400
MAX_CELL_ITERATIONS = 8
#: Local divergence guard: when a local correction leaves the residual (catenary or pantographs)
#: above ``LOCAL_GROWTH`` times the smallest value the step's local phase has reached, the local
#: iteration matrix (the constant ``S_WW``) does not fit the state there (under strong gusts it
#: can make the residual grow by ~1.3x per correction), and the step goes on with global
#: corrections only.
LOCAL_GROWTH = 2.0


@dataclass(frozen=True)
class SimulationSettings:
    """Options of one simulation (SI units); the TOML key of each is in :data:`SETTING_KEYS`.

    Attributes
    ----------
    time_step : s, the integrator's constant step h.
    integrator : ``"newmark"`` (average acceleration) or ``"hht"`` (HHT-alpha).
    hht_alpha : HHT parameter in [-1/3, 0] (used with ``"hht"`` only).
    residual_tolerance : N, max-norm of the step residual (every free DOF of catenary and
        pantographs) at which a step has converged.
    max_iterations : modified-Newton iterations of a step before the effective matrix is
        refactorised with the current tangent (and as many again before the run fails).
    contact_stiffness : N/m, the penalty stiffness kc of the contact.
    rayleigh_alpha, rayleigh_beta : 1/s and s, Rayleigh damping C = alpha M + beta K0; None takes
        the catenary model's values.
    pantograph_spacing : m between consecutive pantographs (the first one leads).
    start_x : m, position of the *last* pantograph at t = 0 (None: middle of the first span).
    end_x : m, the run ends when the *leading* pantograph reaches it (None: middle of the last
        span).
    record_interval : s between recorded samples, a multiple of ``time_step`` (None: every step).
    evaluation_window : (x0, x1) m, the stretch the statistics are taken over; None leaves out
        ``evaluation_margin_spans`` spans at each end of the modelled stretch.
    evaluation_margin_spans : spans (>= 0) left out at each end when ``evaluation_window`` is None.
    allow_uplift_law_at_other_speed : apply a pantograph's aerodynamic uplift law at a train speed
        other than the one it was derived at.
    linear_solver : ``"band"`` (LAPACK), ``"skyline"`` (numba envelope) or ``"auto"`` (the skyline
        unless the envelope nearly fills the band; ``_linalg.py``).
    local_newton : after the first global correction of a step, iterate on windows around the
        pantographs (and on hot cells) while the residual outside them is within the tolerance
        (``_local.py``; same convergence test, fewer operations). False: every correction global.
    tangent_refresh : with active external loads and the local phase, refactorise the effective
        matrix with the current tangent after steps that needed two global corrections
        (``_refresh.py``; changes the iteration matrix, not the convergence test).
    """

    time_step: float = 2.0e-3
    integrator: str = "newmark"
    hht_alpha: float = -0.05
    residual_tolerance: float = 5.0e-2
    max_iterations: int = 30
    contact_stiffness: float = 50.0e3
    rayleigh_alpha: float | None = None
    rayleigh_beta: float | None = None
    pantograph_spacing: float = 200.0
    start_x: float | None = None
    end_x: float | None = None
    record_interval: float | None = None
    evaluation_window: tuple[float, float] | None = None
    evaluation_margin_spans: float = 2.0
    allow_uplift_law_at_other_speed: bool = False
    linear_solver: str = "auto"
    local_newton: bool = True
    tangent_refresh: bool = True

    def __post_init__(self) -> None:
        if self.evaluation_window is not None and not isinstance(self.evaluation_window, tuple):
            object.__setattr__(self, "evaluation_window", tuple(self.evaluation_window))
        problems = [Problem("", SETTING_KEYS[name], message) for name, message in self._problems()]
        if problems:
            raise ConfigError(problems)

    def _problems(self) -> list[tuple[str, str]]:
        """(field, message) of every value no run can use."""
        out = []

        def need(name: str, ok: bool, message: str) -> None:
            if not ok:
                out.append((name, f"{message}, got {getattr(self, name)!r}"))

        h = self.time_step
        need("time_step", _real(h) and h > 0 and math.isfinite(h), "expected a positive time step")
        need("integrator", self.integrator in INTEGRATORS, "expected 'newmark' or 'hht'")
        need("hht_alpha", _real(self.hht_alpha) and -1.0 / 3.0 <= self.hht_alpha <= 0.0,
             "expected -1/3 <= hht_alpha <= 0")
        need("residual_tolerance", _real(self.residual_tolerance) and self.residual_tolerance > 0,
             "expected a positive tolerance [N]")
        need("max_iterations", isinstance(self.max_iterations, int)
             and not isinstance(self.max_iterations, bool) and self.max_iterations >= 1,
             "expected an integer >= 1")
        need("contact_stiffness", _real(self.contact_stiffness) and self.contact_stiffness > 0,
             "expected a positive kc [N/m]")
        for name in ("rayleigh_alpha", "rayleigh_beta"):
            value = getattr(self, name)
            need(name, value is None or (_real(value) and value >= 0), "expected a number >= 0")
        need("pantograph_spacing", _real(self.pantograph_spacing) and self.pantograph_spacing > 0,
             "expected a positive spacing [m]")
        for name in ("start_x", "end_x"):
            value = getattr(self, name)
            need(name, value is None or (_real(value) and math.isfinite(value)),
                 "expected a position [m]")
        need("evaluation_margin_spans", _real(self.evaluation_margin_spans)
             and self.evaluation_margin_spans >= 0, "expected a number of spans >= 0")
        w = self.evaluation_window
        need("evaluation_window", w is None or (len(w) == 2 and all(_real(x) for x in w)
                                                and w[0] < w[1]), "expected [x_start, x_end] in m")
        need("linear_solver", self.linear_solver in LINEAR_SOLVERS,
             "expected 'auto', 'band' or 'skyline'")
        for name in ("allow_uplift_law_at_other_speed", "local_newton", "tangent_refresh"):
            need(name, isinstance(getattr(self, name), bool), "expected true or false")
        if self.record_interval is not None and not any(n == "time_step" for n, _ in out):
            need("record_interval", _real(self.record_interval) and self.record_interval > 0
                 and _whole_multiple(self.record_interval, h),
                 f"expected a multiple of the time step {h} s")
        return out

    @property
    def record_every(self) -> int:
        """Steps between recorded samples (1 when ``record_interval`` is None)."""
        if self.record_interval is None:
            return 1
        return int(round(self.record_interval / self.time_step))


#: The TOML key ("table.key") each field is read from (and named by in messages).
SETTING_KEYS = {f.name: f"simulation.{f.name}" for f in fields(SimulationSettings)}
SETTING_KEYS.update({
    "pantograph_spacing": "model.pantograph_spacing",
    "start_x": "model.start_x",
    "end_x": "model.end_x",
    "allow_uplift_law_at_other_speed": "model.allow_uplift_law_at_other_speed",
    "record_interval": "record.interval",
    "evaluation_window": "record.evaluation_window",
    "evaluation_margin_spans": "record.evaluation_margin_spans",
})


def _real(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and x == x


def _whole_multiple(interval: float, step: float) -> bool:
    ratio = interval / step
    every = int(round(ratio))
    return every >= 1 and abs(ratio - every) <= 1e-6 * max(1.0, ratio)


_DEFAULTS = SimulationSettings()


def read_simulation_settings(simulation: TableReader, record: TableReader,
                             model: TableReader) -> SimulationSettings:
    """The :class:`SimulationSettings` of a case from its ``[simulation]``, ``[record]`` and
    ``[model]`` table readers (the keys of :data:`SETTING_KEYS`). Problems are recorded on the
    readers (the root's ``finish()`` raises them); the bad fields are at their defaults then."""
    tables = {"simulation": simulation, "record": record, "model": model}
    defaults = _DEFAULTS
    values: dict[str, Any] = {}
    for f in fields(SimulationSettings):
        table, key = SETTING_KEYS[f.name].split(".")
        sub = tables[table]
        default = getattr(defaults, f.name)
        if f.name == "evaluation_window":
            value = sub.number_list(key, None)
        elif isinstance(default, bool):
            value = sub.boolean(key, default)
        elif isinstance(default, int):
            value = sub.integer(key, default)
        elif isinstance(default, str):
            value = sub.string(key, default)
        else:
            value = sub.number(key, default)
        values[f.name] = value
    return _settings_or_problems(values, simulation)


def _settings_or_problems(values: dict[str, Any], reader: TableReader) -> SimulationSettings:
    """``SimulationSettings(**values)``; if some values are bad, their problems are recorded on
    ``reader`` and the settings are returned with only those fields at their defaults, so that
    later checks see the file's other values (``allow_uplift_law_at_other_speed`` among them)."""
    field_of = {key: name for name, key in SETTING_KEYS.items()}
    recorded = False
    for _ in range(len(values) + 1):
        try:
            return SimulationSettings(**values)
        except ConfigError as exc:
            if not recorded:
                reader.problems.extend(Problem(reader.file, p.key, p.message)
                                       for p in exc.problems)
                recorded = True
            bad = {field_of[p.key] for p in exc.problems}
            values = {k: (getattr(_DEFAULTS, k) if k in bad else v) for k, v in values.items()}
    return _DEFAULTS  # pragma: no cover - the defaults are valid, so the loop returns
