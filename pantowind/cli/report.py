"""CLI command: ``pantowind report DIR`` (thin: open the store, call the library, print)."""

from __future__ import annotations

from pathlib import Path

import click

DEFAULT_PDF = "report.pdf"
DEFAULT_CSV = "jobs.csv"
DEFAULT_SUMMARY_CSV = "summary.csv"


@click.command("report")
@click.argument("directory", metavar="DIR", type=click.Path(file_okay=False, path_type=Path))
@click.option(
    "--csv",
    "csv_path",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Per-job CSV (one row per job and pantograph).",
)
@click.option(
    "--summary-csv",
    "summary_path",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Summary CSV (one row per wind speed, intensity, pantograph and statistic).",
)
@click.option(
    "--pdf", "pdf_path", type=click.Path(dir_okay=False, path_type=Path), help="PDF report."
)
@click.option(
    "--assessment",
    "assessment_file",
    type=click.Path(dir_okay=False, path_type=Path),
    help="TOML file with an [assessment] table that replaces the campaign's (thresholds, filter).",
)
@click.option(
    "--recompute",
    is_flag=True,
    help="Recompute every statistic from the recorded histories (ignore the stored ones).",
)
def report_command(
    directory: Path,
    csv_path: Path | None,
    summary_path: Path | None,
    pdf_path: Path | None,
    assessment_file: Path | None,
    recompute: bool,
) -> None:
    """Assess the campaign store DIR: per-job CSV, summary CSV and PDF report.

    Without --csv/--summary-csv/--pdf all three are written into DIR (report.pdf, jobs.csv,
    summary.csv); with any of them only the ones given. Failed and missing jobs are reported as
    such (cover page, status column).
    """
    from ..assessment import write_report
    from ..campaign import open_store

    settings = _read_settings(assessment_file) if assessment_file else None
    store = open_store(directory)
    if csv_path is None and summary_path is None and pdf_path is None:
        csv_path = directory / DEFAULT_CSV
        summary_path = directory / DEFAULT_SUMMARY_CSV
        pdf_path = directory / DEFAULT_PDF
    report = write_report(
        store,
        pdf=pdf_path,
        csv=csv_path,
        summary_csv=summary_path,
        settings=settings,
        recompute=True if recompute else None,
    )
    jobs = report.jobs.drop_duplicates("job_id")
    counts = jobs["status"].value_counts().to_dict()
    parts = [f"{counts.pop(k, 0)} {k}" for k in ("done", "failed", "missing")]
    parts += [f"{v} {k}" for k, v in sorted(counts.items())]
    click.echo(f"{len(jobs)} jobs: {', '.join(parts)}")
    for kind, path in report.files.items():
        extra = f" ({len(report.pages)} pages)" if kind == "pdf" else ""
        click.echo(f"wrote {path}{extra}")


def _read_settings(path: Path):
    from ..assessment import read_assessment_settings
    from ..config import TableReader, load_toml

    root = TableReader(load_toml(path), file=path)
    table = root.table("assessment")
    settings = read_assessment_settings(table)
    table.unknown_keys()  # the file's other tables (a campaign file's) are not read here
    root.finish(allow_unknown=True)
    return settings


COMMANDS = [report_command]
