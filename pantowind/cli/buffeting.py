"""CLI command: ``pantowind buffeting CAMPAIGN_OR_CASE [--csv FILE] [--figure FILE]``."""

from __future__ import annotations

import time
from pathlib import Path

import click


@click.command("buffeting")
@click.argument("source", type=click.Path(dir_okay=False))
@click.option("--csv", "csv_path", type=click.Path(dir_okay=False), default=None,
              help="CSV of the table (default: buffeting-<name>.csv in the current directory).")
@click.option("--figure", "figure_path", type=click.Path(dir_okay=False), default=None,
              help="figure (default: buffeting-<name>.png in the current directory).")
@click.option("--mode-cutoff-hz", type=float, default=None,
              help="initial modal cut-off [Hz] (default: twice the wind's max_frequency).")
@click.option("--tolerance", type=float, default=0.01, show_default=True,
              help="convergence tolerance of the modal basis and the spectral grid.")
def buffeting_command(source: str, csv_path: str | None, figure_path: str | None,
                      mode_cutoff_hz: float | None, tolerance: float) -> None:
    """Frequency-domain buffeting screen over the (U, I) of a campaign or a case file: RMS
    lateral and vertical displacement of the contact wire and its expected maximum lateral
    deviation over the run (docs/buffeting.md)."""
    from ..buffeting import (
        COLUMNS,
        BuffetingSettings,
        buffeting_table,
        plot_table,
        read_axes,
        write_table_csv,
    )

    settings = BuffetingSettings(mode_cutoff_hz=mode_cutoff_hz, tolerance=tolerance)
    t0 = time.perf_counter()
    case, speeds, intensities = read_axes(source)
    table = buffeting_table(case, speeds, intensities, settings)
    name = Path(source).stem
    header = "  ".join(f"{c:>12.12s}" for c in COLUMNS)
    click.echo(f"{source}: run {table.duration:.1f} s, window {table.window[0]:.1f}-"
               f"{table.window[1]:.1f} m")
    click.echo(header)
    for row in table.rows:
        click.echo("  ".join(f"{row[c]:12.4g}" for c in COLUMNS))
    for u, r in table.responses.items():
        click.echo(f"U = {u:g} m/s: {r.n_modes} modes up to {r.cutoff_hz:g} Hz, "
                   f"{r.spectrum_points} spectral points; halving them changes a contact-wire "
                   f"RMS by {100 * r.error_modes:.2f} % / {100 * r.error_grid:.2f} %")
    csv_out = Path(csv_path or f"buffeting-{name}.csv")
    fig_out = Path(figure_path or f"buffeting-{name}.png")
    write_table_csv(table, csv_out)
    plot_table(table, fig_out)
    click.echo(f"wrote {csv_out} and {fig_out} ({time.perf_counter() - t0:.1f} s wall)")


COMMANDS = [buffeting_command]
