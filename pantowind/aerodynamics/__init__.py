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

from ..lazy import lazy_face

#: Public name -> (submodule, name there); imported on first use (PEP 562), so that
#: reading an input file does not load the numerical kernels (numba, scipy) behind it.
_SOURCES = {
    "AerodynamicSettings": ("._settings", "AerodynamicSettings"),
    "CoefficientCurve": ("._coefficients", "CoefficientCurve"),
    "CylinderDrag": ("._coefficients", "CylinderDrag"),
    "LAYER_CONTACT": ("._loads", "LAYER_CONTACT"),
    "LinearisedWireLoads": ("._linear", "LinearisedWireLoads"),
    "LAYER_DROPPER": ("._loads", "LAYER_DROPPER"),
    "LAYER_MESSENGER": ("._loads", "LAYER_MESSENGER"),
    "LAYER_PANTOGRAPH": ("._loads", "LAYER_PANTOGRAPH"),
    "SectionCoefficients": ("._coefficients", "SectionCoefficients"),
    "WindLoads": ("._loads", "WindLoads"),
    "WireElements": ("._loads", "WireElements"),
    "builtin_coefficient_sets": ("._coefficients", "builtin_coefficient_sets"),
    "coefficient_slope": ("._linear", "coefficient_slope"),
    "linearised_wire_loads": ("._linear", "linearised_wire_loads"),
    "load_cylinder_drag": ("._coefficients", "load_cylinder_drag"),
    "load_section_coefficients": ("._coefficients", "load_section_coefficients"),
    "mean_wind_static_state": ("._static", "mean_wind_static_state"),
    "read_aerodynamic_settings": ("._settings", "read_aerodynamic_settings"),
}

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


__getattr__, __dir__ = lazy_face(__name__, _SOURCES, __all__)
