"""The ``[aerodynamics]`` settings of a case or campaign: :class:`AerodynamicSettings`."""

from __future__ import annotations

from dataclasses import dataclass

from ..config import TableReader
from ..errors import ConfigError
from ._coefficients import (
    CylinderDrag,
    SectionCoefficients,
    load_cylinder_drag,
    load_section_coefficients,
)

#: Air density [kg/m^3] of the ISO 2533 standard atmosphere at sea level (15 C).
DEFAULT_AIR_DENSITY = 1.225
#: Kinematic viscosity of air [m^2/s], ISO 2533 at sea level: mu 1.789e-5 Pa s / rho 1.225 kg/m^3.
DEFAULT_KINEMATIC_VISCOSITY = 1.46e-5
#: Values of ``AerodynamicSettings.load_evaluation``.
LOAD_EVALUATIONS = ("predictor", "iterate")


@dataclass(frozen=True)
class AerodynamicSettings:
    """How the wire wind loads are computed (all SI).

    Attributes
    ----------
    air_density : kg/m^3 (default ISO 2533 sea level).
    kinematic_viscosity : m^2/s, for the Reynolds number of the round wires.
    contact_wire_coefficients : built-in set name or path of the contact-wire C_D(beta), C_L(beta).
    round_wire_drag : built-in name or path of the cylinder C_D(Re) law (messenger, stitch,
        droppers).
    round_wire_drag_coefficient : if set, this constant C_D for every round wire (no Re law).
    gauss_points : Gauss points per element for the consistent nodal loads (1-6).
    droppers : whether the droppers carry wind load.
    load_evaluation : at which state of a time step the loads (and so the wire velocity in U_r,
        the aerodynamic damping) are evaluated: ``"predictor"`` (once per step, at t_{n+1} and
        the step's predicted positions and velocities, then held during its Newton iterations)
        or ``"iterate"`` (at every Newton iterate: the fully implicit loads). The two differ by
        about the integrator's residual tolerance (docs/aerodynamics.md, "Load evaluation").
    """

    air_density: float = DEFAULT_AIR_DENSITY
    kinematic_viscosity: float = DEFAULT_KINEMATIC_VISCOSITY
    contact_wire_coefficients: str = "contact-wire-assumed"
    round_wire_drag: str = "smooth-cylinder"
    round_wire_drag_coefficient: float | None = None
    gauss_points: int = 3
    droppers: bool = True
    load_evaluation: str = "predictor"

    def __post_init__(self) -> None:
        problems = []
        if not self.air_density > 0:
            problems.append(f"air_density must be positive, got {self.air_density!r}")
        if not self.kinematic_viscosity > 0:
            problems.append(
                f"kinematic_viscosity must be positive, got {self.kinematic_viscosity!r}"
            )
        if self.load_evaluation not in LOAD_EVALUATIONS:
            problems.append(
                f"load_evaluation must be one of {LOAD_EVALUATIONS}, got {self.load_evaluation!r}"
            )
        if not 1 <= int(self.gauss_points) <= 6:
            problems.append(f"gauss_points must be 1..6, got {self.gauss_points!r}")
        if (
            self.round_wire_drag_coefficient is not None
            and not self.round_wire_drag_coefficient > 0
        ):
            problems.append(
                "round_wire_drag_coefficient must be positive, got "
                f"{self.round_wire_drag_coefficient!r}"
            )
        if problems:
            raise ConfigError("; ".join(problems), key="aerodynamics")

    def contact_wire_section(self) -> SectionCoefficients:
        """The contact wire's C_D(beta), C_L(beta) (read from its file)."""
        return load_section_coefficients(self.contact_wire_coefficients)

    def cylinder_drag(self) -> CylinderDrag:
        """The round wires' C_D(Re) law (read from its file)."""
        return load_cylinder_drag(self.round_wire_drag)

    def round_wire_cd(self, diameter: float, speed: float) -> float:
        """C_D of a round wire of ``diameter`` [m] in a wind of ``speed`` [m/s]."""
        if self.round_wire_drag_coefficient is not None:
            return float(self.round_wire_drag_coefficient)
        re = abs(speed) * diameter / self.kinematic_viscosity
        return float(self.cylinder_drag()(re))


def read_aerodynamic_settings(reader: TableReader) -> AerodynamicSettings:
    """Read an ``[aerodynamics]`` table (the reader of that table) -> :class:`AerodynamicSettings`.

    Keys (all optional): ``air_density`` [kg/m^3], ``kinematic_viscosity`` [m^2/s],
    ``contact_wire_coefficients`` (set name or path), ``round_wire_drag`` (law name or path),
    ``round_wire_drag_coefficient`` (constant C_D), ``gauss_points``, ``droppers`` (bool),
    ``load_evaluation`` ("predictor" or "iterate"). Problems are recorded on ``reader`` (the
    caller's ``finish()`` raises them); the coefficient
    files named are read and checked here too.
    """
    d = AerodynamicSettings()
    rho = reader.number("air_density", d.air_density, positive=True)
    nu = reader.number("kinematic_viscosity", d.kinematic_viscosity, positive=True)
    cw = reader.string("contact_wire_coefficients", d.contact_wire_coefficients)
    rw = reader.string("round_wire_drag", d.round_wire_drag)
    cd = reader.number("round_wire_drag_coefficient", None, positive=True)
    ng = reader.integer("gauss_points", d.gauss_points, minimum=1, maximum=6)
    dr = reader.boolean("droppers", d.droppers)
    ev = reader.string("load_evaluation", d.load_evaluation, choices=LOAD_EVALUATIONS)
    for key, loader, value in (
        ("contact_wire_coefficients", load_section_coefficients, cw),
        ("round_wire_drag", load_cylinder_drag, rw),
    ):
        if key == "round_wire_drag" and cd is not None and not reader.has(key):
            continue
        try:
            loader(value)
        except ConfigError as exc:
            for p in exc.problems:
                where = f" ({p.file}: [{p.key}])" if p.file else ""
                reader.error(key, f"{p.message}{where}")
    try:
        return AerodynamicSettings(
            air_density=rho,
            kinematic_viscosity=nu,
            contact_wire_coefficients=cw,
            round_wire_drag=rw,
            round_wire_drag_coefficient=cd,
            gauss_points=ng,
            droppers=dr,
            load_evaluation=ev if ev in LOAD_EVALUATIONS else d.load_evaluation,
        )
    except ConfigError:
        return d  # the problems are already on the reader
