"""Where a campaign's CPU time went: the solver records of every done job of a store, summed.

Usage: .venv/bin/python benchmarks/study_campaign_profile.py STORE [--by wind_speed_mps variant]

Each job record keeps the run's solver counters (``run/solver`` attributes: CPU and wall time, the
time in internal forces, linear solves, the local Newton phase, contact and wind loads, tangent
refreshes and factorisations, Newton iterations, refreshes, hot-cell iterations). This prints, per
group (default: per U and variant) and for the whole store:

- jobs, CPU s per job (median, min-max), wall s per job, and CPU s per simulated second;
- the share of the CPU time in each measured phase and the rest ("other": the Newton loop's own
  Python and the residual assembly outside the timed kernels, recording, set-up);
- Newton iterations per step, tangent refreshes and hot-cell iterations per job.

Reads only (safe while the store is being written). Run it on a production store rather than on a
short benchmark stretch: the split of whole jobs at the campaign's own load is what a throughput
change has to move.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import h5py
import numpy as np
import pandas as pd

PHASES = (
    ("internal_force_time_s", "internal forces"),
    ("solve_time_s", "global solves"),
    ("local_phase_time_s", "local phase"),
    ("contact_and_loads_time_s", "contact + wind loads"),
    ("tangent_refresh_time_s", "tangent refreshes"),
    ("factorisation_time_s", "factorisations"),
)


def read_records(store: Path) -> pd.DataFrame:
    rows = []
    for path in sorted((store / "jobs").glob("*.h5")):
        try:
            with h5py.File(path, "r") as fh:
                if fh.attrs.get("status") not in ("done", b"done") or "run/solver" not in fh:
                    continue
                a, s = fh.attrs, fh["run/solver"].attrs
                time = fh["run/time"][()]
                row = {
                    "job_id": path.stem,
                    "wind_speed_mps": float(a["wind_speed_mps"]),
                    "turbulence_intensity": float(a["turbulence_intensity"]),
                    "variant": str(a.get("variant", "default")),
                    "job_cpu_s": float(a["cpu_s"]),
                    "job_wall_s": float(a["elapsed_s"]),
                    "simulated_s": float(time[-1] - time[0]) if time.size > 1 else np.nan,
                }
                row.update({k: float(s[k]) for k in s if np.ndim(s[k]) == 0
                            and np.issubdtype(np.asarray(s[k]).dtype, np.number)})
                rows.append(row)
        except OSError:  # a record being renamed into place, or damaged: skip it
            continue
    return pd.DataFrame(rows)


def profile_rows(df: pd.DataFrame, label: str) -> str:
    cpu = df["cpu_time_s"].sum()
    shares = [100 * df[k].sum() / cpu for k, _ in PHASES if k in df]
    other = 100 - sum(shares)
    steps = df["n_steps"].sum()
    return (f"| {label} | {len(df)} | {df.job_cpu_s.median():.0f} ({df.job_cpu_s.min():.0f}-"
            f"{df.job_cpu_s.max():.0f}) | {df.job_wall_s.median():.0f} "
            f"| {df.cpu_time_s.sum() / df.simulated_s.sum():.2f} | "
            + " | ".join(f"{x:.0f} %" for x in shares) + f" | {other:.0f} % "
            f"| {df.newton_iterations_total.sum() / steps:.2f} "
            f"| {df.tangent_refreshes.median():.0f} | {df.hot_cell_iterations.median():.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("store", type=Path)
    ap.add_argument("--by", nargs="+", default=["wind_speed_mps", "variant"])
    args = ap.parse_args()
    df = read_records(args.store)
    if df.empty:
        raise SystemExit(f"{args.store}: no done job with solver counters")
    print(f"{args.store}: {len(df)} done jobs")
    print("| group | jobs | CPU s per job, median (range) | wall s per job "
          "| CPU s per simulated s | " + " | ".join(name for k, name in PHASES if k in df)
          + " | other | Newton it. per step | refreshes per job | hot-cell it. per job |")
    print("|---|" + "---|" * (8 + sum(k in df for k, _ in PHASES)))
    for key, g in df.groupby(args.by, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        print(profile_rows(g, ", ".join(f"{k}" if isinstance(k, str) else f"{k:g}" for k in key)))
    print(profile_rows(df, "all"))


if __name__ == "__main__":
    main()
