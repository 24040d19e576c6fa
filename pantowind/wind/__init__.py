"""pantowind.wind: stochastic crosswind field on the catenary's four-layer line grid.

```python
settings = read_wind_settings(table_reader)   # or WindSettings(...) with cited defaults
builtin_turbulence_presets()                  # names for [wind] turbulence = "NAME"
grid = LineGrid.for_catenary(design_or_model, spacing=...)   # 4 layers x nx points
field = generate_field(grid, mean_speed, turbulence_intensity, seed, settings)   # -> WindField
field.time (nt,), field.points (n_points, 3), field.velocity (3, n_points, nt)   # u, v, w
field.layer("contact_wire") -> (3, nx, nt) view; sample_layer(...) numba bilinear interpolation
```
See docs/wind.md.
"""

from ..lazy import lazy_face

#: Public name -> (submodule, name there); imported on first use (PEP 562), so that
#: reading an input file does not load the numerical kernels (numba, scipy) behind it.
_SOURCES = {
    "LAYER_NAMES": ("._grid", "LAYER_NAMES"),
    "MAX_MEAN_SPEED": ("._settings", "MAX_MEAN_SPEED"),
    "intensity_problem": ("._settings", "intensity_problem"),
    "field_point_problems": ("._settings", "field_point_problems"),
    "line_field_problems": ("._settings", "line_field_problems"),
    "mean_speed_problem": ("._settings", "mean_speed_problem"),
    "seed_problem": ("._settings", "seed_problem"),
    "LineGrid": ("._grid", "LineGrid"),
    "PointSet": ("._grid", "PointSet"),
    "WindField": ("._generate", "WindField"),
    "WindSettings": ("._settings", "WindSettings"),
    "builtin_turbulence_presets": ("._settings", "builtin_turbulence_presets"),
    "coherence": ("._spectra", "coherence"),
    "component_sigma": ("._spectra", "component_sigma"),
    "direct_coherence_matrix": ("._generate", "direct_coherence_matrix"),
    "frequencies": ("._spectra", "frequencies"),
    "generate_field": ("._generate", "generate_field"),
    "load_turbulence_preset": ("._settings", "load_turbulence_preset"),
    "plot_field_statistics": ("._export", "plot_field_statistics"),
    "read_field": ("._export", "read_field"),
    "read_wind_settings": ("._settings", "read_wind_settings"),
    "resolve_method": ("._generate", "resolve_method"),
    "sample_layer": ("._kernels", "sample_layer"),
    "target_spectrum": ("._spectra", "target_spectrum"),
    "von_karman_spectrum": ("._spectra", "von_karman_spectrum"),
    "write_field": ("._export", "write_field"),
}

__all__ = [
    "LAYER_NAMES",
    "MAX_MEAN_SPEED",
    "intensity_problem",
    "field_point_problems",
    "line_field_problems",
    "mean_speed_problem",
    "seed_problem",
    "LineGrid",
    "PointSet",
    "WindField",
    "WindSettings",
    "builtin_turbulence_presets",
    "coherence",
    "component_sigma",
    "direct_coherence_matrix",
    "frequencies",
    "generate_field",
    "load_turbulence_preset",
    "plot_field_statistics",
    "read_field",
    "read_wind_settings",
    "resolve_method",
    "sample_layer",
    "target_spectrum",
    "von_karman_spectrum",
    "write_field",
]


__getattr__, __dir__ = lazy_face(__name__, _SOURCES, __all__)
