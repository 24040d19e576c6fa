"""pantowind.aerodynamics: quasi-steady wire loads and the mean-wind static state.

Public API::

    settings = read_aerodynamic_settings(reader)  # [aerodynamics] table (or AerodynamicSettings())
    loads = WindLoads(model, field, mean_speed, settings)  # hook: add_force, pantograph_wind
    state_u = mean_wind_static_state(model, static_state, mean_speed, settings)
    lin = linearised_wire_loads(loads, state_u.q)  # aerodynamic damping, gust matrix (buffeting)

Coefficients: :func:`load_section_coefficients` (contact wire C_D(beta), C_L(beta)),
:func:`load_cylinder_drag` (round wires C_D(Re)); built-in sets in ``pantowind/data/aerodynamics``.
Conventions and formulas: ``docs/aerodynamics.md``.
"""

from ._coefficients import (
    CoefficientCurve,
    CylinderDrag,
    SectionCoefficients,
    builtin_coefficient_sets,
    load_cylinder_drag,
    load_section_coefficients,
)
from ._linear import LinearisedWireLoads, coefficient_slope, linearised_wire_loads
from ._loads import (
    LAYER_CONTACT,
    LAYER_DROPPER,
    LAYER_MESSENGER,
    LAYER_PANTOGRAPH,
    WindLoads,
    WireElements,
)
from ._settings import AerodynamicSettings, read_aerodynamic_settings
from ._static import mean_wind_static_state

__all__ = [
    "AerodynamicSettings",
    "CoefficientCurve",
    "CylinderDrag",
    "LAYER_CONTACT",
    "LAYER_DROPPER",
    "LAYER_MESSENGER",
    "LAYER_PANTOGRAPH",
    "LinearisedWireLoads",
    "SectionCoefficients",
    "WindLoads",
    "WireElements",
    "builtin_coefficient_sets",
    "coefficient_slope",
    "load_cylinder_drag",
    "linearised_wire_loads",
    "load_section_coefficients",
    "mean_wind_static_state",
    "read_aerodynamic_settings",
]
