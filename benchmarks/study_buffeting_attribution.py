"""Vertical (and lateral) RMS response of the contact wire from the frequency-domain buffeting
model as sigma_w / sigma_u, L_w, the coherence decay of w and the lift slope change, one at a time
from the defaults (docs/case-study.md, "Attribution in the frequency domain").

    OPENBLAS_NUM_THREADS=1 nice .venv/bin/python benchmarks/study_buffeting_attribution.py \\
        [--spans 12] [--speed 30] [--intensity 0.25]

Model: the 12-span tuning copy of chengdu-chongqing (``--spans`` cuts it), mean-wind static state
at ``--speed``; a row per reading: median over the contact-wire mid-span nodes of the RMS
vertical and lateral displacement, and the CPU time of the solution.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from pantowind.aerodynamics import AerodynamicSettings, mean_wind_static_state
from pantowind.buffeting import buffeting_response
from pantowind.wind import WindSettings, load_turbulence_preset

try:  # the cut model of the check
    from bench_buffeting_check import check_points, cut_model
except ImportError:  # pragma: no cover - run from the repository root
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_buffeting_check import check_points, cut_model

TUNING = Path(__file__).resolve().parent.parent / "pantowind/data/validation/tuning"


def readings(base: WindSettings) -> list[tuple[str, WindSettings, AerodynamicSettings]]:
    """The readings, one change at a time from the defaults, then the attribution campaign's
    variants (campaigns/chengdu-chongqing-crosswind-attribution.toml)."""
    aero = AerodynamicSettings()
    lift = AerodynamicSettings(contact_wire_coefficients="contact-wire-lift-slope-1")
    r = dataclasses.replace
    iso = r(base, **load_turbulence_preset("en1991-1-4-isotropic"))
    decay8 = {f"decay_along_track_{c}": 8.0 for c in "uvw"}
    return [
        (f"defaults (sigma_w/sigma_u {base.sigma_w_ratio:g}, L_w {base.length_scale_w:g} m, "
         f"C_x {base.decay_along_track_w:g}, C_L' 0.25 /rad)", base, aero),
        ("sigma_w / sigma_u = 0.8", r(base, sigma_w_ratio=0.8), aero),
        ("sigma_w / sigma_u = 1.0", r(base, sigma_w_ratio=1.0), aero),
        ("L_w = 12.1 m", r(base, length_scale_w=12.1), aero),
        ("L_w = 24.2 m", r(base, length_scale_w=24.2), aero),
        ("C_x = 8 (u, v, w: slower coherence decay along the track)", r(base, **decay8), aero),
        ("C_x,w = 8 (w only)", r(base, decay_along_track_w=8.0), aero),
        ("lift slope C_L'(0) = 1.0 /rad (lift-slope-1)", base, lift),
        ("sigma-isotropic (sigma_v = sigma_w = sigma_u, default scales)",
         r(base, sigma_v_ratio=1.0, sigma_w_ratio=1.0), aero),
        ("paper-reading (preset en1991-1-4-isotropic)", iso, aero),
        ("iso-decay8-lift-slope-1", r(iso, **decay8), lift),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--catenary", default=str(TUNING / "chengdu-chongqing-12span.toml"))
    ap.add_argument("--spans", type=int, default=0)
    ap.add_argument("--speed", type=float, default=30.0)
    ap.add_argument("--intensity", type=float, default=0.25)
    args = ap.parse_args()
    model, state = cut_model(args.catenary, args.spans)
    cw = model.contact_wires[0]
    mids = check_points(model)["mid-span"]
    ray = (model.rayleigh_alpha, model.rayleigh_beta)
    states: dict[str, np.ndarray] = {}
    print("| reading | RMS vertical, mid-span [mm] | ratio | RMS lateral, mid-span [mm] | CPU s |")
    print("|---|---|---|---|---|")
    base_v = None
    for name, wind, aero in readings(WindSettings()):
        key = aero.contact_wire_coefficients
        if key not in states:  # the lift changes the mean-wind state a little
            states[key] = mean_wind_static_state(model, state, args.speed, aero).q
        t0 = time.process_time()
        r = buffeting_response(model, states[key], args.speed, wind, aero, ray)
        cpu = time.process_time() - t0
        node = {int(d): i for i, d in enumerate(r.nodes.z_dof)}
        idx = [node[int(d)] for d in cw.node_z_dofs[mids]]
        v = 1000 * args.intensity * float(np.median(r.rms_vertical[idx]))
        lat = 1000 * args.intensity * float(np.median(r.rms_lateral[idx]))
        base_v = base_v or v
        print(f"| {name} | {v:.2f} | {v / base_v:.3f} | {lat:.2f} | {cpu:.0f} |", flush=True)


if __name__ == "__main__":
    main()
