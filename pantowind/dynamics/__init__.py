"""pantowind.dynamics: lumped pantographs, penalty contact and the time integration of the
pantograph-catenary system (see docs/dynamics.md).

The names below are imported on first use (PEP 562), so that reading a case or a campaign file
does not compile or load the numba kernels of the time integration.
"""

import types

from ..lazy import lazy_face

#: Public name -> the submodule that defines it.
_SOURCES = {
    "RunPath": "_path", "run_path": "_path",
    "SimulationSettings": "_settings", "read_simulation_settings": "_settings",
    "static_contact_state": "_static",
    "Case": "case", "Prepared": "case", "load_case": "case", "prepare": "case",
    "read_case_tables": "case", "run": "case", "case_path": "case", "check_case": "case",
    "contact_wire_wave_speed": "case", "design_path": "case", "shipped_cases": "case",
    "MovingForce": "loads",
    "AerodynamicUplift": "pantograph", "Pantograph": "pantograph",
    "available_pantographs": "pantograph", "load_pantograph": "pantograph",
    "read_pantograph": "pantograph",
    "RunResult": "result", "load_run": "result", "read_run": "result", "save_run": "result",
    "write_run": "result",
    "ExternalLoads": "simulate", "StepView": "simulate", "simulate": "simulate",
}

__all__ = sorted(_SOURCES)


__getattr__, __dir__ = lazy_face(__name__, _SOURCES, __all__)


class _Package(types.ModuleType):
    """Keeps ``pantowind.dynamics.simulate`` the function (as an eager import would leave it)
    when the submodule of the same name is imported."""

    def __setattr__(self, name: str, value) -> None:
        if name == "simulate" and isinstance(value, types.ModuleType):
            value = value.simulate
        super().__setattr__(name, value)


import sys as _sys  # noqa: E402

_sys.modules[__name__].__class__ = _Package
