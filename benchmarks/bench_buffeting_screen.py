"""CPU time of the buffeting screen at one mean speed, where it goes, and the answer against a
baseline revision run in the same process (docs/buffeting.md, "Cost"; docs/performance.md).

    nice .venv/bin/python benchmarks/bench_buffeting_screen.py \\
        [--source pantowind/data/validation/tuning/crosswind-preview-12span.toml] [--speed 30] \\
        [--baseline 131f913] [--no-baseline]

Both solutions run on one BLAS thread (``threadpool_limits``) under cProfile, after a warm-up that
compiles each package's numba kernels (a baseline extracted from git has no numba cache); the
time is split
into: modes (shift-invert Lanczos), K_a (differences of the loads along the modes), S_F (modal
gust cross-spectra, Q Coh Q^T), G (``R S_F R^H``), state-space eig, W (closed-form integration),
nodes (modal covariance to the wire nodes). Printed: CPU s per part, total CPU and wall, the
ratio, and the largest change of a contact-wire RMS (lateral, vertical, relative to the largest).
"""

from __future__ import annotations

import argparse
import cProfile
import importlib
import pstats
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _git_baseline import package_from_git  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SOURCE = ROOT / "pantowind/data/validation/tuning/crosswind-preview-12span.toml"

#: part -> function names whose cumulative time it is (the G part is reduced by S_F below).
PARTS = {
    "modes": ("modes_below",),
    "K_a": ("_aerodynamic_stiffness",),
    "S_F": ("modal_load_spectrum",),
    "G": ("projected_load_spectra", "point_products"),
    "eig": ("of",),
    "W": ("modal_covariance", "_accumulate_paired", "_accumulate_full"),
    "nodes": ("_rms",),
}


def _parts(stats: pstats.Stats) -> dict[str, float]:
    out = dict.fromkeys(PARTS, 0.0)
    inside_g = 0.0
    for (file, _, func), (_, _, _, ct, callers) in stats.stats.items():
        if "buffeting" not in file:
            continue
        for part, names in PARTS.items():
            if func in names and not (func == "of" and "_response" not in file):
                out[part] += ct
        if func == "modal_load_spectrum":
            inside_g += sum(v[3] for k, v in callers.items() if k[2] == "projected_load_spectra")
    out["G"] -= inside_g
    return out


def solve(package: str, model, q, speed, wind, aero, rayleigh):
    """``(response, cpu_s, wall_s, parts)`` of one solution with the package ``package``."""
    buffeting = importlib.import_module(f"{package}.buffeting")
    system = importlib.import_module(f"{package}.buffeting._system")
    prof = cProfile.Profile(timer=time.process_time)
    with threadpool_limits(limits=1, user_api="blas"):
        # warm-up: the package's numba kernels (the loads) compiled before the clock starts
        system.modal_system(model, q, speed, wind, aero, rayleigh, 1.0, 1000)
        t0, w0 = time.process_time(), time.perf_counter()
        prof.enable()
        r = buffeting.buffeting_response(model, q, speed, wind, aero, rayleigh)
        prof.disable()
        cpu, wall = time.process_time() - t0, time.perf_counter() - w0
    return r, cpu, wall, _parts(pstats.Stats(prof))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", default=str(DEFAULT_SOURCE))
    ap.add_argument("--speed", type=float, default=30.0)
    ap.add_argument("--baseline", default="131f913")
    ap.add_argument("--no-baseline", action="store_true")
    args = ap.parse_args()

    from pantowind.buffeting import read_axes
    from pantowind.dynamics import prepare

    case, _, _ = read_axes(args.source)
    prepared = prepare(case, mean_wind_speeds=[args.speed])
    model, sim = prepared.model, case.simulation
    ra = model.rayleigh_alpha if sim.rayleigh_alpha is None else sim.rayleigh_alpha
    rb = model.rayleigh_beta if sim.rayleigh_beta is None else sim.rayleigh_beta
    q = prepared.mean_wind[args.speed][0].q
    inputs = (model, q, args.speed, case.wind, case.aerodynamics, (float(ra), float(rb)))
    runs = [("this tree", "pantowind")]
    if not args.no_baseline:
        runs.insert(0, (f"baseline {args.baseline}", package_from_git(args.baseline)))
    print(f"{args.source}: U = {args.speed:g} m/s, {len(model.free_dofs)} free DOFs")
    results = []
    for label, package in runs:
        r, cpu, wall, parts = solve(package, *inputs)
        results.append((r, cpu))
        print(f"{label}: {r.n_modes} modes to {r.cutoff_hz:g} Hz, {r.spectrum_points} points, "
              f"errors {100 * r.error_modes:.2f} % / {100 * r.error_grid:.2f} %; "
              f"CPU {cpu:.1f} s, wall {wall:.1f} s")
        print("   " + ", ".join(f"{k} {v:.1f}" for k, v in parts.items()) + " (CPU s)")
    if len(results) == 2:
        (a, ca), (b, cb) = results
        cw = b.nodes.kind == 0
        d = max(float(np.abs(getattr(b, k)[cw] - getattr(a, k)[cw]).max()
                      / np.abs(getattr(a, k)[cw]).max()) for k in ("rms_lateral", "rms_vertical"))
        print(f"CPU ratio baseline / this tree: {ca / cb:.2f}; largest change of a contact-wire "
              f"RMS: {100 * d:.3f} % of the largest")


if __name__ == "__main__":
    main()
