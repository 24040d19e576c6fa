"""CLI commands: ``pantowind wind export`` (one realisation to HDF5, optional diagnostic plot)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import click

from ..config import TableReader, load_toml
from ..errors import ConfigError

# [wind] keys that the campaign package reads from the same table (the axes of a campaign).
CAMPAIGN_WIND_KEYS = ("mean_speeds", "turbulence_intensities", "realisations", "base_seed")


def load_export_inputs(path: str | Path):
    """(grid, settings, default window duration or None) from a case or campaign TOML.

    The grid comes from a ``[grid]`` table (x_start, x_end, spacing, messenger_height,
    dropper_height, contact_wire_height, pantograph_height) or from ``[model] catenary`` through
    ``pantowind.catenary.load_design`` when that exists. ``[wind]`` holds the spectral settings.
    Only the [wind] and [grid] tables are checked for unknown keys: the other tables belong to
    other packages.
    """
    from ..wind import LineGrid, read_wind_settings

    root = TableReader(load_toml(path), file=str(path))
    wind = root.table("wind", required=False)
    settings = read_wind_settings(wind)
    wind.ignore(*CAMPAIGN_WIND_KEYS)
    grid = None
    duration = None
    length = None
    if root.has("grid"):
        g = root.table("grid")
        x0 = g.number("x_start", 0.0)
        x1 = g.number("x_end")
        spacing = g.number("spacing", settings.grid_spacing, positive=True)
        heights = {name: g.number(f"{name}_height") for name in
                   ("messenger", "dropper", "contact_wire", "pantograph")}
        g.unknown_keys()
        if not root.problems:
            grid = LineGrid(x0, x1, spacing, heights)
    model = root.table("model", required=False) if root.has("model") else None
    speed_kmh = None
    if model is not None:
        speed_kmh = model.number("train_speed_kmh", None, positive=True)
        catenary = model.string("catenary", None)
        if grid is None and catenary is not None:
            grid = _grid_from_catenary(catenary, Path(path), settings.grid_spacing, root)
    if grid is None and not root.problems:
        root.error("grid", "missing: give a [grid] table (x_start, x_end, spacing and the four "
                   "*_height keys) or [model] catenary")
    wind.unknown_keys()
    if root.problems:
        raise ConfigError(list(root.problems))
    length = grid.x_end - grid.x_start
    if speed_kmh:
        duration = length / (speed_kmh / 3.6)
    return grid, settings, duration


def _grid_from_catenary(name: str, toml_path: Path, spacing: float, root: TableReader):
    try:
        from ..catenary import load_design  # written by the catenary issue
    except ImportError:
        root.error("model.catenary", "the catenary package cannot load designs yet (no "
                   "pantowind.catenary.load_design): give a [grid] table instead")
        return None
    from ..wind import LineGrid

    candidate = (toml_path.parent / name)
    design = load_design(str(candidate) if candidate.suffix == ".toml" and candidate.exists()
                         else name)
    return LineGrid.for_catenary(design, spacing=spacing)


def check_wind_point(wind_speed: float, turbulence_intensity: float, seed: int) -> None:
    """The options of ``wind export`` by the rules of :func:`pantowind.wind.field_point_problems`
    (those of a campaign's [wind] axes), named by the option."""
    from ..errors import Problem
    from ..wind import field_point_problems

    options = {"mean_speed": ("--wind-speed", wind_speed),
               "turbulence_intensity": ("--ti", turbulence_intensity), "seed": ("--seed", seed)}
    problems = field_point_problems(wind_speed, turbulence_intensity, seed)
    if problems:
        raise ConfigError([Problem("", options[k][0], f"{m}, got {options[k][1]!r}")
                           for k, m in problems.items()])


@click.group(name="wind")
def wind_group() -> None:
    """Stochastic crosswind fields (von Karman spectra, Davenport coherence)."""


@wind_group.command(name="export")
@click.argument("toml_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--wind-speed", "wind_speed", type=float, required=True,
              help="10-min mean wind speed U [m/s], 0 < U <= 100")
@click.option("--ti", "turbulence_intensity", type=float, required=True,
              help="turbulence intensity I = sigma_u / U, a fraction 0 < I < 1 (0.15 for 15 %)")
@click.option("--seed", type=int, required=True, help="seed (integer, 0 <= seed < 2**63)")
@click.option("--out", "out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="HDF5 file to write")
@click.option("--duration", type=float, default=None,
              help="window [s] (default: the run's length from [model] train_speed_kmh, else "
                   "the whole record)")
@click.option("--plot", "plot", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="PNG with the estimated spectra and coherence beside the targets")
def export_command(toml_file: Path, wind_speed: float, turbulence_intensity: float, seed: int,
                   out: Path, duration: float | None, plot: Path | None) -> None:
    """Write one realisation of the wind field of a case or campaign file to HDF5."""
    from ..dynamics import case_path
    from ..wind import generate_field, plot_field_statistics, write_field

    check_wind_point(wind_speed, turbulence_intensity, seed)
    grid, settings, run_duration = load_export_inputs(case_path(toml_file))
    window = duration if duration is not None else run_duration
    if window is not None and not (math.isfinite(window) and window > 0):
        raise ConfigError(f"expected a positive duration [s], got {window!r}", key="--duration")
    settings = dataclasses.replace(settings, duration=window)
    field = generate_field(grid, wind_speed, turbulence_intensity, seed, settings)
    write_field(out, field, {"source_file": str(toml_file)})
    click.echo(f"wrote {out}: {grid.n_points} points ({grid.nx} x {grid.n_layers} layers), "
               f"{field.time.size} samples of {settings.time_step:g} s, method {field.method}")
    if plot is not None:
        # estimate from the whole record of the same realisation (the window is its start):
        # a run's window of ~30 s resolves the spectrum only above ~0.1 Hz
        full = generate_field(grid, wind_speed, turbulence_intensity, seed,
                              dataclasses.replace(settings, duration=None))
        plot_field_statistics(full, plot)
        click.echo(f"wrote {plot}")


COMMANDS = [wind_group]
