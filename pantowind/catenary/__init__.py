"""pantowind.catenary: ANCF catenary model, shape finding and statics (see docs/catenary.md).

```python
design = load_design("benchmark-simple")          # preset name or TOML path -> CatenaryDesign
model = build_model(design, element_length=None)  # -> CatenaryModel
state = find_static_state(model)                  # shape finding + nonlinear static solve
```
"""

from ..lazy import lazy_face

#: Public name -> (submodule, name there); imported on first use (PEP 562), so that
#: reading an input file does not load the numerical kernels (numba, scipy) behind it.
_SOURCES = {
    "BarTangentUpdate": ("._elasticity", "BarTangentUpdate"),
    "GRAVITY": ("._model", "GRAVITY"),
    "KIND_CONTACT": ("._model", "KIND_CONTACT"),
    "KIND_MESSENGER": ("._model", "KIND_MESSENGER"),
    "KIND_STITCH": ("._model", "KIND_STITCH"),
    "CatenaryDesign": ("._design", "CatenaryDesign"),
    "CatenaryModel": ("._model", "CatenaryModel"),
    "Elasticity": ("._elasticity", "Elasticity"),
    "ContactWireChain": ("._model", "ContactWireChain"),
    "ElementSubset": ("._model", "ElementSubset"),
    "MeshSettings": ("._design", "MeshSettings"),
    "StaticState": ("._shape", "StaticState"),
    "beam_shape": ("..ancf", "shape"),
    "beam_shape_dxi": ("..ancf", "shape_dxi"),
    "build_model": ("._mesh", "build_model"),
    "elasticity": ("._elasticity", "elasticity"),
    "find_static_state": ("._shape", "find_static_state"),
    "format_summary": ("._report", "format_summary"),
    "load_design": ("._design", "load_design"),
    "natural_frequencies": ("._statics", "natural_frequencies"),
    "plot_static_state": ("._report", "plot_static_state"),
    "preset_names": ("._design", "preset_names"),
    "read_design": ("._design", "read_design"),
    "single_wire_model": ("._model", "single_wire_model"),
    "solve_static": ("._statics", "solve_static"),
    "static_summary": ("._report", "static_summary"),
}

__all__ = [
    "BarTangentUpdate",
    "GRAVITY",
    "KIND_CONTACT",
    "KIND_MESSENGER",
    "KIND_STITCH",
    "CatenaryDesign",
    "CatenaryModel",
    "Elasticity",
    "ContactWireChain",
    "ElementSubset",
    "MeshSettings",
    "StaticState",
    "beam_shape",
    "beam_shape_dxi",
    "build_model",
    "elasticity",
    "find_static_state",
    "format_summary",
    "load_design",
    "natural_frequencies",
    "plot_static_state",
    "preset_names",
    "read_design",
    "single_wire_model",
    "solve_static",
    "static_summary",
]


__getattr__, __dir__ = lazy_face(__name__, _SOURCES, __all__)
