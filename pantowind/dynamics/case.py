"""Simulation cases and the job API used by campaigns: :func:`load_case`, :func:`read_case_tables`,
:func:`prepare`, :func:`run`.

A case file (see ``pantowind/data/cases/*.toml`` and docs/dynamics.md)::

    [model]
    catenary = "benchmark-simple"        # preset name or path (relative to the case file)
    pantographs = ["benchmark-3mass"]    # one or more presets or paths; the first leads
    pantograph_spacing = 200.0           # m (several pantographs)
    train_speed_kmh = 320.0
    element_length = 0.5                 # m, optional (the catenary's mesh default otherwise)
    static_uplift = [169.3]              # N, optional override of F0 per pantograph
    allow_uplift_law_at_other_speed = false
    start_x = 82.5                       # m, optional; end_x likewise

    [simulation]
    time_step = 0.001                    # s
    integrator = "newmark"               # or "hht" (hht_alpha = -0.05)
    residual_tolerance = 0.05            # N
    max_iterations = 30
    contact_stiffness = 50000.0          # N/m
    rayleigh_alpha = 0.0125              # optional, overrides the catenary's
    rayleigh_beta = 1e-4
    linear_solver = "auto"               # "band" (LAPACK), "skyline" (numba envelope) or "auto"

    [record]
    interval = 0.001                     # s, multiple of the time step
    evaluation_window = [165.0, 385.0]   # m, optional (default: leave out 2 spans at each end)
    evaluation_margin_spans = 2.0

    [wind]          # optional: spectral keys of pantowind.wind.read_wind_settings
    [aerodynamics]  # optional: keys of pantowind.aerodynamics.read_aerodynamic_settings
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..config import TableReader, load_toml
from ..errors import ConfigError, Problem
from ._path import path_for, run_path
from ._settings import SimulationSettings, read_simulation_settings
from .pantograph import Pantograph, load_pantograph
from .result import RunResult

__all__ = ["Case", "Prepared", "load_case", "read_case_tables", "prepare", "run", "case_path",
           "check_case", "contact_wire_wave_speed", "design_path", "shipped_cases"]

#: Fraction of the contact wire's wave speed above which a run is refused (EN 50119 recommends
#: staying below 0.7; at 1.0 the wire cannot carry the wave ahead of the pantograph).
WAVE_SPEED_LIMIT = 1.0
#: EN 50119's recommended limit (as cited by Bane NOR TRV:00599): above it ``prepare`` warns.
EN50119_FRACTION = 0.7


@dataclass
class Case:
    """A resolved simulation case (what a campaign job runs, apart from the wind realisation)."""

    catenary: str
    pantographs: list[Pantograph]
    train_speed_kmh: float
    simulation: SimulationSettings
    element_length: float | None = None
    wind: Any = None
    aerodynamics: Any = None
    file: str = ""
    #: ``(mean_speed, turbulence_intensity, seed)`` of a single simulate case's [wind] table
    single_wind: tuple | None = None

    @property
    def train_speed(self) -> float:
        """m/s."""
        return self.train_speed_kmh / 3.6


@dataclass
class Prepared:
    """Everything built once per case: catenary model, static state, static contact states.

    Picklable (plain arrays and dataclasses), so worker processes can receive it. ``mean_wind``
    caches, per mean wind speed [m/s], the static state under that mean wind and its static
    contact state.
    """

    case: Case
    state: Any
    initial: tuple[np.ndarray, np.ndarray]
    wave_speed: float
    mean_wind: dict[float, tuple[Any, tuple[np.ndarray, np.ndarray]]] = field(default_factory=dict)

    @property
    def model(self) -> Any:
        return self.state.model


def shipped_cases() -> list[str]:
    """Names of the example cases shipped in ``pantowind/data/cases``."""
    folder = resources.files("pantowind.data") / "cases"
    return sorted(Path(e.name).stem for e in folder.iterdir() if e.name.endswith(".toml"))


def case_path(name_or_path: str | Path) -> Path:
    """A case file from a path or the name of a shipped example (``pantowind/data/cases``);
    :class:`ConfigError` listing the shipped examples if it is neither."""
    p = Path(name_or_path)
    if p.exists():
        return p
    shipped = Path(str(resources.files("pantowind.data") / "cases" / f"{p.name}.toml"))
    if len(p.parts) == 1 and not p.suffix and shipped.exists():
        return shipped
    raise ConfigError(f"file not found: {p}; give a case file, or the name of a shipped case: "
                      f"{', '.join(shipped_cases())}", file=str(p))


#: Tables or [wind] keys that only a campaign file has.
_CAMPAIGN_MARKS = ("campaign", "variants")


def load_case(path: str | Path) -> Case:
    """Read and validate a case file; every problem is reported in one :class:`ConfigError`.
    A campaign file is refused with one message that names ``pantowind run``."""
    path = case_path(path)
    data = load_toml(path)
    wind = data.get("wind")
    if any(k in data for k in _CAMPAIGN_MARKS) or (isinstance(wind, dict)
                                                   and "mean_speeds" in wind):
        raise ConfigError(f"this is a campaign file, not a case: run it with `pantowind run "
                          f"{path}`", file=str(path))
    reader = TableReader(data, file=path)
    case = read_case_tables(reader, base_dir=path.parent)
    reader.finish()
    return case


def _resolve(name: str, base_dir: Path | None) -> str:
    """A preset name stays a name; a relative path is taken relative to the case file."""
    if name.endswith(".toml") and base_dir is not None and not Path(name).is_absolute():
        return str(base_dir / name)
    return name


def read_case_tables(reader: TableReader, base_dir: str | Path | None = None) -> Case:
    """A :class:`Case` from the ``[model]``, ``[simulation]``, ``[record]`` (and optional
    ``[wind]``, ``[aerodynamics]``) tables of ``reader``. Problems are collected in the reader;
    the caller calls ``reader.finish()`` (which also reports unknown keys).
    """
    base = Path(base_dir) if base_dir is not None else (
        Path(reader.file).parent if reader.file else None)
    m = reader.table("model")
    catenary = m.string("catenary", "")
    names = m.string_list("pantographs", [])
    speed_kmh = m.number("train_speed_kmh", None, positive=True)
    element_length = m.number("element_length", None, positive=True)
    uplift = m.number_list("static_uplift", None, nonnegative=True)
    m.check("catenary", m.has("catenary"), "missing (required)")
    m.check("train_speed_kmh", m.has("train_speed_kmh"), "missing (required)")
    m.check("pantographs", len(names) >= 1, "expected at least one pantograph")
    sim = read_simulation_settings(reader.table("simulation", required=False),
                                   reader.table("record", required=False), m)
    pantographs = _read_pantographs(reader, m, names, uplift, base)
    if speed_kmh is not None:
        for p in pantographs:
            law = p.aerodynamic_uplift
            if (law is not None and not sim.allow_uplift_law_at_other_speed
                    and not law.applies_at(speed_kmh)):
                m.error("pantographs", f"pantograph {p.name!r}: its aerodynamic uplift law was "
                        f"derived at {law.train_speed_kmh:g} km/h but train_speed_kmh = "
                        f"{speed_kmh:g}; set allow_uplift_law_at_other_speed = true to apply it "
                        "anyway")

    wind = aero = None
    if reader.has("wind"):
        w = reader.table("wind")
        try:
            from ..wind import read_wind_settings

            wind = read_wind_settings(w)
            # keys of a single simulate case (a campaign reads its own axes instead)
            w.number("mean_speed", None, nonnegative=True)
            w.number("turbulence_intensity", None, nonnegative=True)
            w.integer("seed", None, minimum=0)
            wind = (wind, w.data.get("mean_speed"), w.data.get("turbulence_intensity"),
                    w.data.get("seed"))
        except ImportError:
            w.error("", "wind is not available in this version of pantowind")
    if reader.has("aerodynamics"):
        a = reader.table("aerodynamics")
        try:
            from ..aerodynamics import read_aerodynamic_settings

            aero = read_aerodynamic_settings(a)
        except ImportError:
            a.error("", "aerodynamic loads are not available in this version of pantowind")
    else:
        # the defaults, resolved here so that they are part of a campaign's fingerprint (a later
        # change of a default must not pass for the same configuration)
        try:
            from ..aerodynamics import AerodynamicSettings

            aero = AerodynamicSettings()
        except ImportError:  # pragma: no cover - the package ships with aerodynamics
            pass
    case = Case(
        catenary=_resolve(catenary, base) if isinstance(catenary, str) else "",
        pantographs=pantographs,
        train_speed_kmh=float(speed_kmh) if speed_kmh is not None else 0.0,
        simulation=sim,
        element_length=element_length,
        wind=None,
        aerodynamics=aero,
        file=reader.file,
    )
    if wind is not None:
        case.wind = wind[0]
        case.single_wind = wind[1:]
    if not reader.problems and case.catenary:
        reader.problems.extend(check_case(case))
    return case


def design_path(case: Case, design: Any = None) -> Any:
    """The :class:`RunPath` of ``case`` from its catenary design (``load_design`` when None),
    without building the model: the same path :func:`run` takes on the model."""
    if design is None:
        from ..catenary import load_design

        design = load_design(case.catenary)
    lo = min(float(lay.support_x[0]) for lay in design.layouts)
    hi = max(float(lay.support_x[-1]) for lay in design.layouts)
    inner = np.concatenate([np.asarray(lay.support_x, dtype=float)[1:-1]
                            for lay in design.layouts])  # the steady arms of the model
    return path_for((lo, hi), inner, case.simulation, len(case.pantographs))


def check_case(case: Case) -> list[Problem]:
    """The checks :func:`prepare` and a run make that need only the catenary design's TOML, not
    the model: the train speed against the contact wire's wave speed sqrt(T / rho_A), and the run's
    path (``start_x``, ``end_x``) against the contact wire. Run when a case is read, so that a
    campaign refuses such a case before anything is written (and ``--dry-run`` says so too)."""
    from ..catenary import load_design

    try:
        design = load_design(case.catenary)
    except ConfigError as exc:
        return [Problem(p.file or case.file, p.key or "model.catenary", p.message)
                for p in exc.problems]
    problems = []
    wave = contact_wire_wave_speed(design)
    if case.train_speed >= WAVE_SPEED_LIMIT * wave:
        problems.append(Problem(case.file, "model.train_speed_kmh", _wave_speed_message(
            case.train_speed_kmh, wave)))
    path = design_path(case, design)
    try:
        path.check(case.train_speed, case.simulation.end_x is not None)
    except ConfigError as exc:
        problems.extend(Problem(case.file, p.key, f"{p.message} (catenary {design.name!r})")
                        for p in exc.problems)
    else:
        problems.extend(_window_problems(case, path))
    return problems


def _window_problems(case: Case, path: Any) -> list[Problem]:
    """The evaluation window must hold recorded samples of every pantograph (the statistics need
    two): it must be a stretch that each pantograph passes over."""
    sim = case.simulation
    x0, x1 = (float(x) for x in path.evaluation_window)
    key = "record.evaluation_window" if sim.evaluation_window is not None else \
        "record.evaluation_margin_spans"
    step = (sim.record_interval or sim.time_step) * case.train_speed  # m between samples
    for i, off in enumerate(path.offsets):
        a, b = path.lead_start + off, path.end_x + off
        if min(b, x1) - max(a, x0) < 2 * step:
            return [Problem(case.file, key, f"the evaluation window [{x0:g}, {x1:g}] m holds no "
                            f"run of pantograph {i} (it runs over {a:g} .. {b:g} m): give "
                            "[record] evaluation_window = [x_start, x_end] inside the run, or "
                            "a smaller evaluation_margin_spans")]
    return []


def _wave_speed_message(speed_kmh: float, wave: float) -> str:
    return (f"train speed {speed_kmh:g} km/h is at or above the contact wire's wave speed "
            f"{wave * 3.6:.1f} km/h (sqrt(T / rho_A)), where the wire cannot carry the wave ahead "
            f"of the pantograph: give a train_speed_kmh below {wave * 3.6:.1f} (EN 50119 "
            f"recommends <= {EN50119_FRACTION * wave * 3.6:.0f} km/h), or a catenary with a "
            "higher contact wire tension")


def _read_pantographs(reader: TableReader, m: TableReader, names: list[str],
                      uplift: list[float] | None, base: Path | None) -> list[Pantograph]:
    """The pantographs named in ``[model] pantographs``, with the ``static_uplift`` override."""
    pantographs: list[Pantograph] = []
    for name in names:
        try:
            pantographs.append(load_pantograph(_resolve(name, base)))
        except ConfigError as exc:
            for prob in exc.problems:
                reader.problems.append(Problem(prob.file or reader.file, prob.key or
                                               m.key("pantographs"), prob.message))
    if uplift is not None:
        if len(uplift) != len(names):
            m.error("static_uplift", f"expected one value per pantograph ({len(names)}), got "
                    f"{len(uplift)}")
        elif len(pantographs) == len(names):
            pantographs = [p.with_static_uplift(f) for p, f in zip(pantographs, uplift,
                                                                   strict=True)]
    return pantographs


# ------------------------------------------------------------------------------------------ jobs
def contact_wire_wave_speed(design: Any) -> float:
    """Wave speed sqrt(T / rho_A) [m/s] of the (slowest) contact wire of a catenary design
    (inf without one)."""
    speeds = []
    if design is not None:
        cws = [getattr(s, "contact_wire", None) for s in getattr(design, "sections", []) or []]
        cws = [c for c in cws if c is not None] or [getattr(design, "contact_wire", None)]
        for cw in cws:
            if cw is not None and getattr(cw, "tension", None):
                speeds.append(math.sqrt(cw.tension / cw.mass_per_length))
    return min(speeds) if speeds else math.inf


def prepare(case: Case, mean_wind_speeds: Any = ()) -> Prepared:
    """Build the catenary model, its static state and the pantographs' static contact state once
    (and the static states under each mean wind speed in ``mean_wind_speeds`` [m/s])."""
    from ..catenary import build_model, find_static_state, load_design

    try:
        design = load_design(case.catenary)
    except ConfigError as exc:
        raise ConfigError([Problem(p.file or case.file, p.key or "model.catenary", p.message)
                           for p in exc.problems]) from None
    model = build_model(design, element_length=case.element_length)
    state = find_static_state(model)
    wave = contact_wire_wave_speed(getattr(state.model, "design", None))
    v = case.train_speed
    if v >= WAVE_SPEED_LIMIT * wave:
        raise ConfigError(_wave_speed_message(case.train_speed_kmh, wave), file=case.file,
                          key="model.train_speed_kmh")
    if v > EN50119_FRACTION * wave:
        import warnings

        warnings.warn(
            f"{case.file or 'case'}: train speed {case.train_speed_kmh:g} km/h is "
            f"{100 * v / wave:.1f} % of the contact wire's wave speed ({wave * 3.6:.0f} km/h); "
            "EN 50119 recommends staying below 70 %", RuntimeWarning, stacklevel=2)
    initial = _initial_contact(case, state)
    prepared = Prepared(case=case, state=state, initial=initial, wave_speed=wave)
    for u in mean_wind_speeds:
        _mean_wind_state(prepared, float(u))
    return prepared


def _start(case: Case, state: Any) -> np.ndarray:
    """(n_p,) m, the pantographs' positions at t = 0."""
    return run_path(state.model, case.simulation, len(case.pantographs)).positions(0.0, 0.0)


def _initial_contact(case: Case, state: Any, mean_speed: float = 0.0, loads: Any = None):
    x0 = _start(case, state)
    forces = np.array([p.static_uplift + float(p.uplift_force(mean_speed))
                       for p in case.pantographs])
    f_extra = None
    if loads is not None:
        f_extra = np.zeros(state.model.n_dof)
        loads.add_force(0.0, state.q, np.zeros(state.model.n_dof), f_extra)
    lo, hi = _contact_range(state.model)
    if x0.min() < lo or x0.max() > hi:
        raise ConfigError(
            f"pantographs start at x = {x0.min():.2f} .. {x0.max():.2f} m, outside the contact "
            f"wire ({lo:.2f} .. {hi:.2f} m)", file=case.file, key="model.start_x")
    from ._static import static_contact_state  # numba kernels: not needed to read a case

    tol = max(0.1 * case.simulation.residual_tolerance, 1e-6)
    return static_contact_state(state.model, state.q, x0, forces,
                                case.simulation.contact_stiffness, f_extra=f_extra, tolerance=tol)


def _contact_range(model: Any) -> tuple[float, float]:
    xs = [np.asarray(c.x_nodes) for c in model.contact_wires]
    return min(x[0] for x in xs), max(x[-1] for x in xs)


def _mean_wind_state(prepared: Prepared, mean_speed: float):
    if mean_speed in prepared.mean_wind:
        return prepared.mean_wind[mean_speed]
    try:
        from ..aerodynamics import WindLoads, mean_wind_static_state
    except ImportError:  # pragma: no cover - the package ships with aerodynamics
        raise ConfigError("aerodynamic loads are not available", key="wind") from None
    case = prepared.case
    state_u = mean_wind_static_state(prepared.model, prepared.state, mean_speed,
                                     case.aerodynamics)
    loads = WindLoads(prepared.model, None, mean_speed, case.aerodynamics)
    initial = _initial_contact(case, state_u, mean_speed, loads)
    prepared.mean_wind[mean_speed] = (state_u, initial)
    return prepared.mean_wind[mean_speed]


def run(
    prepared: Prepared,
    mean_wind_speed: float = 0.0,
    turbulence_intensity: float = 0.0,
    seed: int | np.random.SeedSequence | None = None,
    *,
    progress: bool = False,
) -> RunResult:
    """One run of the prepared case; zero wind is the no-wind run. With wind, the field is
    generated (``pantowind.wind.generate_field``) over the run's duration and drives the
    aerodynamic loads of ``pantowind.aerodynamics`` on the wires and the pantograph uplift law.
    Raises :class:`SimulationError` if the run cannot complete (never a NaN result)."""
    from .simulate import simulate  # numba kernels: not needed to read a case

    case = prepared.case
    sim = case.simulation
    attrs = {
        "catenary": case.catenary,
        "case_file": case.file,
        "mean_wind_speed": float(mean_wind_speed),
        "turbulence_intensity": float(turbulence_intensity),
        "seed": -1 if seed is None else (int(seed) if isinstance(seed, int | np.integer)
                                         else str(seed.entropy)),
        "wave_speed": float(prepared.wave_speed),
    }
    if mean_wind_speed == 0.0 and turbulence_intensity == 0.0:
        attrs.update(head_uplift_references(prepared.state, prepared.state, prepared.initial))
        return simulate(prepared.state, case.pantographs, case.train_speed, sim,
                        initial=prepared.initial, progress=progress, attrs=attrs)
    if mean_wind_speed < 0 or turbulence_intensity < 0:
        raise ConfigError("mean wind speed and turbulence intensity must be >= 0", key="wind")
    from ..aerodynamics import WindLoads

    state_u, initial = _mean_wind_state(prepared, float(mean_wind_speed))
    attrs.update(head_uplift_references(prepared.state, state_u, initial))
    field_ = None
    if turbulence_intensity > 0:
        if case.wind is None:
            raise ConfigError("turbulent wind needs wind settings ([wind] table)", file=case.file,
                              key="wind")
        if seed is None:
            raise ConfigError("turbulent wind needs a seed", file=case.file, key="wind.seed")
        from ..wind import LineGrid, generate_field

        duration = _duration(case, state_u)
        settings = dataclasses.replace(case.wind, duration=duration + 2 * sim.time_step)
        grid = LineGrid.for_catenary(prepared.model, spacing=settings.grid_spacing)
        field_ = generate_field(grid, mean_wind_speed, turbulence_intensity, seed, settings)
    loads = WindLoads(prepared.model, field_, mean_wind_speed, case.aerodynamics)
    return simulate(state_u, case.pantographs, case.train_speed, sim, loads=loads,
                    initial=initial, progress=progress, attrs=attrs)


#: Spacing [m] of the recorded contact-wire height profiles (``head_uplift_references``).
REFERENCE_PROFILE_SPACING = 1.0


def contact_wire_height(model: Any, q: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Height z [m] of the lowest contact wire at each ``x`` [m] in the state ``q``: the node
    heights of every contact-wire chain, interpolated linearly in the nodes' reference x (NaN where
    no chain reaches). In an overlap the lowest wire is the one a head meets first."""
    x = np.asarray(x, dtype=float)
    z = np.full(x.shape, np.inf)
    for chain in model.contact_wires:
        xn = np.asarray(chain.x_nodes, dtype=float)
        zc = np.interp(x, xn, np.asarray(q, dtype=float)[chain.node_z_dofs])
        inside = (x >= xn[0]) & (x <= xn[-1])
        z = np.where(inside, np.minimum(z, zc), z)
    return np.where(np.isfinite(z), z, np.nan)


def head_uplift_references(state_rest: Any, state_mean: Any,
                           initial: tuple[np.ndarray, np.ndarray]) -> dict[str, Any]:
    """What the head-uplift references need (docs/report.md, "Head uplift"), as run attributes:
    ``head_height_at_start`` (n_p,) the heads' absolute static contact heights at the run's start
    [m] (absolute head height = this + ``head_z``); ``reference_x`` (n,) [m] every
    :data:`REFERENCE_PROFILE_SPACING` along the contact wires; ``contact_wire_z_at_rest`` and
    ``contact_wire_z_mean_wind`` (n,) [m]: the contact-wire height there of the catenary without
    pantograph, without wind and under the run's mean wind (the static states ``state_rest``,
    ``state_mean``). Linear interpolation between 1 m samples of a wire with tension T and weight w
    per length errs by at most w h^2 / (8 T) (0.05 mm at 33 kN, 13 N/m)."""
    model = state_rest.model
    lo = min(float(c.x_nodes[0]) for c in model.contact_wires)
    hi = max(float(c.x_nodes[-1]) for c in model.contact_wires)
    n = int(np.floor((hi - lo) / REFERENCE_PROFILE_SPACING)) + 1
    x = lo + REFERENCE_PROFILE_SPACING * np.arange(n)
    if x[-1] < hi:
        x = np.append(x, hi)
    return {
        "head_height_at_start": [float(h) for h in np.asarray(initial[1], dtype=float)],
        "reference_x": x,
        "contact_wire_z_at_rest": contact_wire_height(model, state_rest.q, x),
        "contact_wire_z_mean_wind": contact_wire_height(state_mean.model, state_mean.q, x),
    }


def _duration(case: Case, state: Any) -> float:
    """s of the run of ``case`` on ``state``."""
    return run_path(state.model, case.simulation, len(case.pantographs)).duration(
        case.train_speed)
