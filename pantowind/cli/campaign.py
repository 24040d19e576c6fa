"""CLI commands: ``pantowind run`` (run or resume a campaign) and ``pantowind status``."""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path
from types import SimpleNamespace

import click


def _fmt(x: float) -> str:
    return f"{x:g}"


def _pct(i: float) -> str:
    """A turbulence intensity as the report shows it (0.1 -> "10 %")."""
    return f"{100 * i:.3g} %"


@click.command("run")
@click.argument("campaign_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Store directory [default: runs/<campaign name>]. An existing store is resumed.",
)
@click.option(
    "-j",
    "--jobs",
    "n_jobs",
    type=click.IntRange(min=1),
    default=None,
    help="Worker processes [default: the cores available]; with dask: tasks in flight.",
)
@click.option("--retry-failed", is_flag=True, help="Run the jobs recorded as failed again.")
@click.option(
    "--backend", type=click.Choice(["local", "serial", "dask"]), default="local",
    show_default=True,
    help="local: worker processes on this machine; serial: one job after another in this "
         "process; dask: a Dask cluster (--scheduler).",
)
@click.option("--scheduler", default=None, help="Dask scheduler address, e.g. tcp://host:8786.")
@click.option(
    "--reuse", "reuse", multiple=True, type=click.Path(file_okay=False, path_type=Path),
    help="Another store whose done records of this campaign's jobs (same job id, verified) are "
         "copied in instead of run; repeatable.",
)
@click.option(
    "--variant", "variants", multiple=True, metavar="NAME",
    help="Run only the jobs of this variant (e.g. one just added to the file); repeatable.",
)
@click.option("--dry-run", is_flag=True, help="List the jobs, ids, seeds and status; run nothing.")
@click.option("--no-progress", is_flag=True, help="No progress bar.")
def run_command(
    campaign_file: Path,
    out_dir: Path | None,
    n_jobs: int | None,
    retry_failed: bool,
    backend: str,
    scheduler: str | None,
    reuse: tuple[Path, ...],
    variants: tuple[str, ...],
    dry_run: bool,
    no_progress: bool,
) -> None:
    """Run (or resume) the campaign CAMPAIGN_FILE into a store directory.

    Exit status: 0 every job done; 1 some job failed, or the run stopped (store not writable,
    Dask scheduler lost); 2 bad input, refused resume or unreachable scheduler; 130 / 143 stopped
    by SIGINT / SIGTERM. In every case the same command resumes.
    """
    from ..campaign import load_campaign, plan, run_campaign
    from ..errors import Interrupted, RunStopped

    if scheduler and backend != "dask":  # before --dry-run: it makes the checks a run makes
        raise click.UsageError("--scheduler needs --backend dask")
    campaign = load_campaign(campaign_file)
    out = out_dir if out_dir is not None else Path("runs") / campaign.name
    if dry_run:
        planned = plan(campaign, out, reuse, variants)
        click.echo(f"campaign {campaign.name}: {len(planned)} jobs, fingerprint "
                   f"{campaign.fingerprint[:16]}, store {out}")
        many = len(campaign.variant_names) > 1  # the variant column only where there are some
        width = max(len("variant"), *(len(v) for v in campaign.variant_names))
        vhead = f"  {'variant':{width}}" if many else ""
        click.echo(f"{'job_id':16}  {'U_mps':>7}  {'I':>8}{vhead}  {'real':>5}  {'seed':>20}  "
                   "status")
        for p in planned:
            j = p.job
            vcol = f"  {j.variant:{width}}" if many else ""
            click.echo(
                f"{j.job_id:16}  {_fmt(j.wind_speed_mps):>7}  {_pct(j.turbulence_intensity):>8}"
                f"{vcol}  {j.realisation:>5}  {j.seed:>20}  {p.status}"
            )
        shown = ("done", "failed", "reuse", "pending") if reuse else ("done", "failed", "pending")
        counts = {s: sum(p.status == s for p in planned) for s in shown}
        click.echo(", ".join(f"{v} {k}" for k, v in counts.items()))
        if campaign.stopping.sequential:
            _echo_plan_range(campaign, planned, out)
        return
    try:
        summary = run_campaign(
            campaign,
            out,
            n_jobs,
            retry_failed=retry_failed,
            backend=backend,
            scheduler=scheduler,
            progress=not no_progress,
            reuse=reuse,
            variants=variants,
        )
    except (RunStopped, Interrupted) as exc:
        stopped = getattr(exc, "summary", None)
        if stopped is not None:
            click.echo(f"{campaign.name}: {stopped.done}/{stopped.total} done, {stopped.failed} "
                       f"failed; ran {stopped.ran} job(s) before stopping; store {out}", err=True)
        if isinstance(exc, Interrupted):  # a second signal from here on ends at once
            for sig in (signal.SIGINT, signal.SIGTERM):
                signal.signal(sig, lambda signum, frame: os._exit(128 + signum))
        if isinstance(exc, RunStopped):  # its message says what to do
            click.echo(f"error: {exc}", err=True)
        else:
            click.echo(f"{exc}; run the same command again to resume ({out})", err=True)
        sys.exit(exc.exit_code)
    for job_id, why in summary.rerun_damaged:
        click.echo(f"damaged record of job {job_id} moved aside and rerun: {why}", err=True)
    for job_id, error in summary.failures:
        click.echo(f"job {job_id} failed: {error.splitlines()[0] if error else ''}", err=True)
    if summary.cells is not None:
        _echo_cells_summary(summary.cells)
    click.echo(
        f"{campaign.name}: {summary.done}/{summary.total} done, {summary.failed} failed, "
        f"{summary.pending} pending; ran {summary.ran} job(s) in {summary.wall_s:.1f} s"
        + (f", reused {summary.reused} from --reuse" if summary.reused else "") + "; "
        f"store {out}"
    )
    if summary.failed or summary.exit_code:
        click.echo("failed jobs are kept with their error; `--retry-failed` reruns them",
                   err=True)
    sys.exit(summary.exit_code)


def _echo_plan_range(campaign, planned, out: Path) -> None:
    from ..campaign import plan_range

    status = {p.job.job_id: p.status for p in planned}
    r = plan_range(campaign, [p.job for p in planned], status, out if out.is_dir() else None)
    stop = campaign.stopping
    click.echo(
        f"sequential (stopping rule {stop.rule!r}, min_realisations {stop.min_realisations}, "
        f"maximum {campaign.axes.realisations} per cell): {r.open_cells} of {r.cells} cells open; "
        f"minimum plan {len(r.minimum)} jobs (every open cell decided at its next look), "
        f"maximum plan {len(r.maximum)} jobs (every open cell to its maximum)")


def _echo_cells_summary(cells: list[dict]) -> None:
    reasons: dict[str, int] = {}
    for c in cells:
        reasons[c["stop_reason"]] = reasons.get(c["stop_reason"], 0) + 1
    click.echo("cells: " + ", ".join(f"{n} {why}" for why, n in reasons.items())
               + f"; the verdicts use {sum(c['n_used'] for c in cells)} realisations")


def _cell_state(row: dict) -> str:
    """``decided at n``, ``maximum reached``, ``running`` or ``failed realisation at r``."""
    if row["stop_reason"] == "decided":
        return f"decided at {row['n_used']}"
    if row["stop_reason"] == "failed realisation":
        return f"failed realisation at {row['prefix']}"
    return str(row["stop_reason"])


def _echo_sequential_status(store, many: bool, width: int) -> None:
    cells = store.cell_rows()
    vhead = f"  {'variant':{width}}" if many else ""
    click.echo(f"{'U_mps':>7}  {'I':>6}{vhead}  {'done/max':>9}  {'failed':>6}  {'used':>4}  state")
    for row in cells:
        vcol = f"  {row['variant']:{width}}" if many else ""
        count = f"{row['done']}/{row['maximum']}"
        click.echo(
            f"{_fmt(row['wind_speed_mps']):>7}  {_pct(row['turbulence_intensity']):>6}{vcol}"
            f"  {count:>9}  {row['failed']:>6}  {row['n_used']:>4}  "
            f"{_cell_state(row)}")
    total = f"{sum(c['done'] for c in cells)}/{sum(c['maximum'] for c in cells)}"
    stopped = sum(c["stop_reason"] != "running" for c in cells)
    vpad = f"  {'':{width}}" if many else ""
    click.echo(
        f"{'all':>7}  {'':>6}{vpad}  {total:>9}  {sum(c['failed'] for c in cells):>6}"
        f"  {sum(c['n_used'] for c in cells):>4}  {stopped} of {len(cells)} cells stopped")


@click.command("status")
@click.argument("store_dir", type=click.Path(file_okay=False, path_type=Path))
def status_command(store_dir: Path) -> None:
    """Done / failed / missing jobs per (wind speed, turbulence intensity, variant) of a store
    (the variant column appears when the campaign has variants)."""
    from ..campaign import open_store

    store = open_store(store_dir)
    many = len(store.variant_names) > 1
    click.echo(f"campaign {store.name}  fingerprint {store.fingerprint[:16]}  "
               f"pantowind {store.package_version}")
    if many:
        click.echo(f"variants: {', '.join(store.variant_names)}")
    width = max(len("variant"), *(len(v) for v in store.variant_names))
    vhead = f"  {'variant':{width}}" if many else ""
    if store.stopping.sequential:
        stop = store.stopping
        click.echo(f"sequential: stopping rule {stop.rule!r}, min_realisations "
                   f"{stop.min_realisations}, maximum {store.axes.realisations} per cell "
                   "(decisions as of the run's last index write)")
        _echo_sequential_status(store, many, width)
        _echo_failed(store, many)
        return
    table = store.status_rows()  # plain rows: status loads no pandas
    click.echo(f"{'U_mps':>7}  {'I':>6}{vhead}  {'done':>5}  {'failed':>6}  {'pending':>7}  "
               f"{'total':>5}")
    for row in (SimpleNamespace(**r) for r in table):
        vcol = f"  {row.variant:{width}}" if many else ""
        click.echo(
            f"{_fmt(row.wind_speed_mps):>7}  {_pct(row.turbulence_intensity):>6}{vcol}"
            f"  {row.done:>5}  {row.failed:>6}  {row.missing:>7}  {row.total:>5}"
        )
    vpad = f"  {'':{width}}" if many else ""
    total = {k: sum(r[k] for r in table) for k in ("done", "failed", "missing", "total")}
    click.echo(
        f"{'all':>7}  {'':>6}{vpad}  {total['done']:>5}  {total['failed']:>6}"
        f"  {total['missing']:>7}  {total['total']:>5}"
    )
    _echo_failed(store, many)


def _echo_failed(store, many: bool) -> None:
    failed = store.failed_jobs()
    for row in failed[:20]:
        vtext = f" variant={row['variant']}" if many else ""
        click.echo(f"failed {row['job_id']} U={_fmt(row['wind_speed_mps'])} "
                   f"I={_pct(row['turbulence_intensity'])}{vtext} r={row['realisation']}: "
                   f"{row['error']}")
    if len(failed) > 20:
        click.echo(f"... and {len(failed) - 20} more failed jobs")


COMMANDS = [run_command, status_command]
