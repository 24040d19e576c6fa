"""Convergence study and EN 50318:2002 comparison of the dynamics (results go to docs/dynamics.md).

``--study convergence``: benchmark-simple + benchmark-3mass at 320 km/h (F0 = 169.33 N), the
defaults against a halved time step and a halved element length; prints the EN 50317 quantities
and the relative changes of the standard deviation and statistical maximum.
``--study en50318``: benchmark-simple + benchmark-3mass at 250, 275, 300, 320 km/h with
F0 = 120 N (the EN 50318:2002 reference setting, see the preset), all quantities.
Evaluation window: spans 5 and 6 (x = 220-330 m), as the benchmark evaluates.
Usage: ``.venv/bin/python benchmarks/bench_dynamics_studies.py --study convergence``
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

KEYS = ["mean_N", "std_N", "stat_max_N", "stat_min_N", "actual_max_N", "actual_min_N",
        "contact_loss_pct", "max_support_uplift_m"]


def _run(speed_kmh, f0, time_step=None, element_length=None, tol=None):
    from pantowind.assessment import run_statistics
    from pantowind.config import TableReader
    from pantowind.dynamics import read_case_tables
    from pantowind.dynamics.case import prepare, run

    model = {"catenary": "benchmark-simple", "pantographs": ["benchmark-3mass"],
             "train_speed_kmh": speed_kmh, "static_uplift": [f0]}
    if element_length:
        model["element_length"] = element_length
    sim = {}
    if time_step:
        sim["time_step"] = time_step
    if tol:
        sim["residual_tolerance"] = tol
    r = TableReader({"model": model, "simulation": sim,
                     "record": {"evaluation_window": [220.0, 330.0]}}, file="study")
    case = read_case_tables(r)
    r.finish()
    t0 = time.perf_counter()
    c0 = time.process_time()
    prepared = prepare(case)
    result = run(prepared)
    st = run_statistics(result)[0]
    st["wall_s"] = time.perf_counter() - t0
    st["cpu_s"] = time.process_time() - c0
    st["n_dof"] = result.solver["n_dof"]
    st["dt"] = result.attrs["time_step"]
    st["iters"] = result.solver["newton_iterations_mean"]
    st["slack"] = float((result.dropper_slack_fraction > 0).sum())
    return st


def _row(label, st):
    vals = " | ".join(f"{st[k] * 1000:.1f}" if k.endswith("_m") else f"{st[k]:.2f}" for k in KEYS)
    return (f"| {label} | {st['n_dof']} | {st['dt']:g} | {vals} | {st['iters']:.2f} | "
            f"{st['slack']:.0f} | {st['cpu_s']:.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--study", choices=["convergence", "en50318"], required=True)
    args = ap.parse_args()
    head = ("| run | DOF | dt [s] | mean | std | stat max | stat min | act max | act min | "
            "loss % | uplift mm | iters | slack droppers | CPU s |")
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    if args.study == "convergence":
        from pantowind.dynamics import SimulationSettings

        dt = SimulationSettings().time_step
        base = _run(320.0, 169.33)
        print(_row(f"default (dt {dt * 1e3:g} ms, element 1 m)", base), flush=True)
        half_dt = _run(320.0, 169.33, time_step=dt / 2)
        print(_row("dt / 2", half_dt), flush=True)
        half_h = _run(320.0, 169.33, element_length=0.5)
        print(_row("element length / 2", half_h), flush=True)
        quarter_dt = _run(320.0, 169.33, time_step=dt / 4)
        print(_row("dt / 4 (reference)", quarter_dt), flush=True)
        for label, st in (("dt / 2", half_dt), ("element / 2", half_h), ("dt / 4", quarter_dt)):
            d_std = (st["std_N"] - base["std_N"]) / base["std_N"]
            d_max = (st["stat_max_N"] - base["stat_max_N"]) / base["stat_max_N"]
            print(f"{label}: change of std {100 * d_std:+.2f} %, of stat max {100 * d_max:+.2f} %")
    else:
        for v in (250.0, 275.0, 300.0, 320.0):
            print(_row(f"{v:g} km/h", _run(v, 120.0)), flush=True)


if __name__ == "__main__":
    main()
