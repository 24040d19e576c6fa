"""What a campaign job runs: the :class:`JobExecutor` protocol and the real (dynamics) executor.

The runner knows nothing about the physics. An executor reads the physics tables of a campaign
file, describes them in resolved form (for the fingerprint), builds the expensive shared things once
(:meth:`JobExecutor.prepare`, in the parent process; the result must be picklable, it is shipped to
the workers), runs one job (in a worker) and computes its statistics (in the parent).

The default is :class:`DynamicsExecutor` (``pantowind.dynamics`` + ``pantowind.wind`` +
``pantowind.assessment``). Tests select a cheap deterministic toy through the environment variable
``PANTOWIND_CAMPAIGN_EXECUTOR=module:attribute`` (meant for tests only; the executor used is
recorded in the store and is part of the fingerprint, so results of different executors never mix).
"""

from __future__ import annotations

import importlib
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from ..config import TableReader

if TYPE_CHECKING:  # importing pantowind.dynamics costs a second (numba); only workers need it
    from ..dynamics.result import RunResult

#: Environment variable that selects another executor (tests only), as ``module:attribute``.
EXECUTOR_ENV = "PANTOWIND_CAMPAIGN_EXECUTOR"
DEFAULT_EXECUTOR = "pantowind.campaign._executor:DynamicsExecutor"


@runtime_checkable
class JobExecutor(Protocol):
    """The physics behind a campaign, as seen by the runner."""

    def read_tables(self, root: TableReader, wind: TableReader) -> Any:
        """Read every table of the campaign file except ``[campaign]`` and the wind axes.

        ``root`` is the reader of the whole file (``[campaign]`` already read); ``wind`` is its
        ``[wind]`` sub-reader with the axis keys already consumed. Problems go into the readers (the
        caller raises them all together); unread keys become "unknown key" problems.
        """

    def describe(self, config: Any) -> Any:
        """The resolved configuration (defaults filled in), JSON-able; goes into the fingerprint."""

    def prepare(self, config: Any, mean_wind_speeds: list[float]) -> Any:
        """Build the expensive shared state once (parent process); must be picklable."""

    def run(
        self, prepared: Any, mean_wind_speed: float, turbulence_intensity: float, seed: int
    ) -> RunResult:
        """One job (worker process; receives a private copy of ``prepared``). Raise
        :class:`pantowind.errors.SimulationError` on failure."""

    def statistics(self, config: Any, result: RunResult) -> list[dict[str, Any]]:
        """Per-pantograph statistics of one run (parent process)."""

    # Sequential campaigns ([stopping] rule = "verdict") also need, in the parent process:
    #   decision(config, job_statistics, *, min_realisations, max_realisations) -> an object
    #       with ``decided``, ``n_used`` and ``stop_reason``, from the statistics of the
    #       realisations 0..len(job_statistics)-1 of one cell (looking at that prefix only);
    #   look_schedule(min_realisations, max_realisations) -> the realisation counts it looks at.


def executor_spec_from_env() -> str:
    """The executor spec to use: the test override if set, else the dynamics executor."""
    return os.environ.get(EXECUTOR_ENV, "").strip() or DEFAULT_EXECUTOR


def load_executor(spec: str) -> JobExecutor:
    """Instantiate the executor named ``module:attribute`` (a class or a factory)."""
    module_name, _, attr = spec.partition(":")
    if not attr:
        raise ValueError(f"executor spec {spec!r} is not of the form module:attribute")
    factory = getattr(importlib.import_module(module_name), attr)
    return factory()


# ---------------------------------------------------------------------------- the real executor
@dataclass
class DynamicsConfig:
    """Physics configuration of a campaign for :class:`DynamicsExecutor`."""

    case: Any
    wind_settings: Any
    assessment_settings: Any


class DynamicsExecutor:
    """Jobs run ``pantowind.dynamics.run``; statistics: ``pantowind.assessment.run_statistics``."""

    def read_tables(self, root: TableReader, wind: TableReader) -> DynamicsConfig:
        from .. import assessment, dynamics
        from .. import wind as wind_pkg

        # The case reader sees only the simulate-case tables (and [aerodynamics]), not [wind]: its
        # single-run keys mean_speed/seed would clash with the campaign axes. The wind settings
        # are read here and put into the case before prepare().
        names = ("model", "simulation", "record", "aerodynamics")
        case_data = {k: root.data[k] for k in names if k in root.data}
        root.ignore(*names)
        case_reader = TableReader(case_data, root.file, "", root.problems)
        case = None
        if hasattr(dynamics, "read_case_tables"):
            case = dynamics.read_case_tables(case_reader)
            case_reader.unknown_keys()
            _check_catenary(case, root)
        else:
            root.error("model", "pantowind.dynamics.read_case_tables is not available yet")

        wind_settings = None
        if hasattr(wind_pkg, "read_wind_settings"):
            wind_settings = wind_pkg.read_wind_settings(wind)
            if case is not None and not root.problems:
                _check_wind(case, wind_settings, wind)
        else:
            root.error("wind", "pantowind.wind.read_wind_settings is not available in this build")

        assessment_settings = None
        reader = getattr(assessment, "read_assessment_settings", None)
        if reader is not None:
            assessment_settings = reader(root.table("assessment", required=False))
        elif hasattr(assessment, "AssessmentSettings"):
            root.ignore("assessment")
            assessment_settings = assessment.AssessmentSettings()
        else:
            root.ignore("assessment")
        if case is not None and assessment_settings is not None and not root.problems:
            _check_filter(case, assessment_settings, root)
        return DynamicsConfig(case, wind_settings, assessment_settings)

    def warm_up(self) -> None:
        """Import the physics in a fresh worker process (before its first job arrives); the
        packages import their names on first use, so the names a job uses are imported here."""
        from ..aerodynamics import WindLoads, mean_wind_static_state  # noqa: F401
        from ..catenary import build_model, find_static_state  # noqa: F401
        from ..dynamics import run, simulate  # noqa: F401
        from ..wind import LineGrid, generate_field  # noqa: F401

    def describe(self, config: DynamicsConfig) -> Any:
        """Resolved case (with the catenary design's content, not only its name), wind and
        assessment settings; where files live is left out (moving a campaign file, or naming it
        by another relative path, does not change the fingerprint; changing a preset does)."""
        from pathlib import Path

        from ._canonical import canonical

        case = canonical(config.case)
        design = None
        name = getattr(config.case, "catenary", "")
        if name:
            from ..catenary import load_design

            design = canonical(load_design(name))
            if isinstance(case, dict) and name.endswith(".toml"):
                case["catenary"] = Path(name).name
        return _without_file_keys({
            "case": case,
            "catenary_design": design,
            "wind": canonical(config.wind_settings),
            "assessment": canonical(_assessment_form(config.assessment_settings)),
        })

    def prepare_key(self, config: DynamicsConfig) -> Any:
        """What :meth:`prepare` builds from (the case and the wind settings, not the assessment):
        variants equal in it share one prepared state."""
        from ._canonical import canonical

        return {"case": canonical(config.case), "wind": canonical(config.wind_settings)}

    def prepare(self, config: DynamicsConfig, mean_wind_speeds: list[float]) -> Any:
        from .. import dynamics

        case = config.case
        if config.wind_settings is not None and hasattr(case, "wind"):
            import dataclasses

            if dataclasses.is_dataclass(case):
                case = dataclasses.replace(case, wind=config.wind_settings)
        return dynamics.prepare(case, mean_wind_speeds=list(mean_wind_speeds))

    def run(
        self,
        prepared: Any,
        mean_wind_speed: float,
        turbulence_intensity: float,
        seed: int,
    ) -> RunResult:
        from .. import dynamics

        return dynamics.run(
            prepared,
            mean_wind_speed=mean_wind_speed,
            turbulence_intensity=turbulence_intensity,
            seed=seed,
        )

    def statistics(self, config: DynamicsConfig, result: RunResult) -> list[dict[str, Any]]:
        """Raises (the runner then fails the job, keeping its histories) if the assessment
        package has no ``run_statistics`` or it does not give one dict per pantograph."""
        from .. import assessment

        run_statistics = getattr(assessment, "run_statistics", None)
        if run_statistics is None:
            raise RuntimeError("pantowind.assessment.run_statistics is not available: the job's "
                               "statistics cannot be computed")
        if config.assessment_settings is None:
            stats = run_statistics(result)
        else:
            stats = run_statistics(result, config.assessment_settings)
        stats = list(stats)
        if len(stats) != result.n_pantographs or not all(isinstance(s, dict) for s in stats):
            raise RuntimeError(f"run_statistics gave {len(stats)} entries for "
                               f"{result.n_pantographs} pantograph(s)")
        return stats


    def decision(self, config: DynamicsConfig, job_statistics: list[list[dict[str, Any]]], *,
                 min_realisations: int, max_realisations: int) -> Any:
        """The stopping decision of one cell (``pantowind.assessment.cell_decision``) on the
        statistics of its realisations 0..n-1."""
        from .. import assessment

        return assessment.cell_decision(job_statistics, config.assessment_settings,
                                        min_realisations=min_realisations,
                                        max_realisations=max_realisations)

    def look_schedule(self, min_realisations: int, max_realisations: int) -> tuple[int, ...]:
        """The realisation counts at which :meth:`decision` looks."""
        from .. import assessment

        return tuple(assessment.look_schedule(min_realisations, max_realisations))


def _assessment_form(settings: Any) -> Any:
    """The assessment settings as the fingerprint sees them (``fingerprint_form``)."""
    from .. import assessment

    form = getattr(assessment, "fingerprint_form", None)
    return settings if form is None or settings is None else form(settings)


def _check_catenary(case: Any, root: TableReader) -> None:
    """Validate the catenary preset/file now (cheap: its TOML) rather than in prepare()."""
    name = getattr(case, "catenary", "")
    if not name:
        return
    try:
        from ..catenary import load_design
    except ImportError:  # pragma: no cover - the package ships with the catenary
        return
    from ..errors import ConfigError, Problem

    try:
        load_design(name)
    except ConfigError as exc:
        for p in exc.problems:
            root.problems.append(Problem(p.file or root.file, p.key or "model.catenary",
                                         p.message))


def _check_wind(case: Any, settings: Any, wind: TableReader) -> None:
    """What every turbulent job would otherwise find (cheap: the settings and the design's file):
    a wind record shorter than the run, a method or a grid spacing that cannot draw the field at
    one of the campaign's mean speeds. Problems go into ``wind``."""
    from ..dynamics import design_path
    from ..wind import line_field_problems

    speeds = wind.data.get("mean_speeds") or []
    if not any(i > 0 for i in wind.data.get("turbulence_intensities") or []):
        return  # no job draws a field
    duration = design_path(case).duration(case.train_speed) + 2 * case.simulation.time_step
    if duration > settings.record_duration - settings.time_step:
        wind.error("record_duration", f"the run lasts {duration:.2f} s (its path at "
                   f"{case.train_speed_kmh:g} km/h) but the wind record only "
                   f"{settings.record_duration:g} s: give a record_duration longer than the run")
    keys = {"grid.spacing": "grid_spacing", "wind.method": "method"}
    for u in sorted({u for u in speeds if u > 0}):
        for key, message in line_field_problems(settings, u, settings.grid_spacing):
            wind.error(keys.get(key, key), message)
            return  # the smallest speed is the one that matters (or the method, at every U)


def _check_filter(case: Any, settings: Any, root: TableReader) -> None:
    """The statistics of every job low-pass filter the contact force at ``filter_cutoff_hz``,
    which must lie below the Nyquist frequency of the recorded samples."""
    sim = case.simulation
    interval = sim.record_interval or sim.time_step  # s between recorded samples
    cutoff = getattr(settings, "filter_cutoff_hz", None)
    if cutoff is not None and not cutoff < 0.5 / interval:
        root.error("record.interval", f"a record interval of {interval:g} s samples at "
                   f"{1 / interval:g} Hz, too coarse for the contact-force filter at "
                   f"{cutoff:g} Hz ([assessment] filter_cutoff_hz): give an interval below "
                   f"1 / (2 x {cutoff:g} Hz) = {0.5 / cutoff:g} s")


def _without_file_keys(obj: Any) -> Any:
    """``obj`` without the ``file`` entries (paths of the files things were read from)."""
    if isinstance(obj, dict):
        return {k: _without_file_keys(v) for k, v in obj.items() if k not in ("file", "case_file")}
    if isinstance(obj, list):
        return [_without_file_keys(v) for v in obj]
    return obj
