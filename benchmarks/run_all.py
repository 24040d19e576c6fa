"""Run the benchmark scripts one after the other (``make bench``), each printing its own figures.

Usage: ``.venv/bin/python benchmarks/run_all.py [--list] [--only NAME ...]``. Each script runs in
its own process with one BLAS thread; the figures to record go to docs/performance.md with the
date and the machine. Long studies (``bench_dynamics_studies.py``, ``bench_casestudy.py``) are
not run here: see their docstrings.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: (script, arguments): the default, minutes-long set
BENCHMARKS = (
    ("bench_catenary.py", []),
    ("bench_wind.py", []),
    ("bench_kernels.py", []),
    ("bench_residual.py", []),
    ("bench_windkernel.py", []),
    ("bench_dynamics.py", ["--length", "300"]),
    ("bench_aerodynamics.py", []),
    ("bench_windy_step.py", []),
    ("bench_campaign.py", []),
    ("bench_report.py", []),
)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--list", action="store_true", help="print the scripts and stop")
    ap.add_argument("--only", nargs="+", default=None, help="script names (with or without .py)")
    args = ap.parse_args()
    chosen = [(s, a) for s, a in BENCHMARKS
              if args.only is None or s in args.only or s.removesuffix(".py") in args.only]
    if args.list:
        for script, extra in chosen:
            print(script, " ".join(extra))
        return 0
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    failed = []
    for script, extra in chosen:
        print(f"==== {script} {' '.join(extra)}", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call([sys.executable, str(HERE / script), *extra], env=env)
        print(f"==== {script}: exit {rc}, {time.perf_counter() - t0:.0f} s wall", flush=True)
        if rc:
            failed.append(script)
    if failed:
        print("failed: " + ", ".join(failed), file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
