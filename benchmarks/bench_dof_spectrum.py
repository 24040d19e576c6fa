"""CPU of the spectrum of one DOF (``pantowind.buffeting`` ``dof_spectrum``, behind
``BuffetingResponse.spectrum``, ``record_rms`` and ``sampling_error``) against a baseline
revision's, in one process.

Usage: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_dof_spectrum.py
           [--catenary benchmark-short] [--frequencies 4000] [--baseline 8dfe8a4] [--repeats 5]

Builds the modal system of ``--catenary`` under a 30 m/s mean wind (modes up to 6 Hz), its
state space, spectral grid and projected load spectra once, then evaluates the spectrum of the
DOF at a third of the free DOFs on ``--frequencies`` log-spaced points of the grid's band, with
this tree's ``dof_spectrum`` and with the one of ``--baseline`` (the package as of that
revision, ``_git_baseline.package_from_git``; 8dfe8a4 evaluates one frequency at a time),
interleaved. Prints the CPU s of each (median of the repeats), their ratio and the largest
relative difference of the two spectra.
"""

from __future__ import annotations

import argparse
import importlib
import time

import numpy as np
from _git_baseline import package_from_git

from pantowind.aerodynamics import mean_wind_static_state
from pantowind.buffeting import StateSpace, modal_system, projected_load_spectra, spectral_grid
from pantowind.buffeting._response import dof_spectrum, refine_grid
from pantowind.catenary import build_model, find_static_state, load_design
from pantowind.wind import WindSettings


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--catenary", default="benchmark-short")
    ap.add_argument("--frequencies", type=int, default=4000)
    ap.add_argument("--baseline", default="8dfe8a4")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    model = build_model(load_design(args.catenary))
    q = mean_wind_static_state(model, find_static_state(model), 30.0).q
    system = modal_system(model, q, 30.0, WindSettings(), None,
                          (model.rayleigh_alpha, model.rayleigh_beta), 6.0, 1000)
    ss = StateSpace.of(system)
    grid = refine_grid(spectral_grid(system, 12))
    gs = projected_load_spectra(system, ss, grid)
    row = system.phi[system.phi.shape[0] // 3]
    f = np.geomspace(grid[0], grid[-1], args.frequencies)
    base = importlib.import_module(package_from_git(args.baseline) + ".buffeting._response")
    old = base.dof_spectrum  # this tree's state space and spectra go in (the same arrays)

    times: dict[str, list[float]] = {"this tree": [], args.baseline: []}
    out = {}
    for _ in range(args.repeats):
        for label, fn in (("this tree", dof_spectrum), (args.baseline, old)):
            t0 = time.process_time()
            out[label] = fn(row, ss, gs, grid, f)
            times[label].append(time.process_time() - t0)
    new_s, base_s = (float(np.median(times[k])) for k in ("this tree", args.baseline))
    diff = np.abs(out["this tree"] - out[args.baseline]).max() / np.abs(out[args.baseline]).max()
    print(f"{args.catenary}: {system.n_modes} modes, {grid.size} spectral points, "
          f"{args.frequencies} frequencies, {args.repeats} repeats")
    print(f"  this tree {new_s:.4f} CPU s, {args.baseline} {base_s:.4f} CPU s: "
          f"{base_s / new_s:.1f}x; largest relative difference {diff:.1e}")


if __name__ == "__main__":
    main()
