"""What moves the contact-force statistics under crosswind: one realisation, several model variants.

Usage: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/study_crosswind_sensitivity.py
           [--wind 30] [--intensity 0.25] [--seed 1] [--length 700] [--only NAME ...]

The Chengdu-Chongqing validation case (378 km/h) over the first ``--length`` m of the pantograph's
path (statistics over all but the first 100 m; the catenary model is the whole line), the same
wind realisation for every variant (same seed and spectral settings unless the variant changes
them):

- ``no-wind``: no wind at all; ``mean-only``: the mean wind U without turbulence;
- ``assumed``: the case-study model (contact-wire coefficients ``contact-wire-assumed``);
- ``no-lift``: contact-wire C_L = 0; ``lift-x4`` / ``lift-x8``: the C_L slope 4 / 8 times the
  assumed one (the cubic term scaled as needed to keep C_D + dC_L/dbeta > 0 over +-30 deg);
- ``drag-x1.5``: contact-wire C_D 1.5 times the assumed one;
- ``no-pantograph-gusts``: F_air held at F_air(U) (the pantograph does not feel the gusts);
- ``length-scale-150``: L_u = 150 m (v, w scaled by the same isotropy relations), instead of the
  EN 1991-1-4 terrain-II 48.4 m at 6 m height.

Prints, per variant, the EN 50317 statistics of the contact force (0-20 Hz), the maximum lateral
deviation and head uplift. The variants' coefficient files are written to a temporary directory.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

from pantowind import dynamics
from pantowind.aerodynamics import AerodynamicSettings
from pantowind.assessment import run_statistics
from pantowind.dynamics.pantograph import AerodynamicUplift
from pantowind.wind import WindSettings

#: contact-wire variants: (C_D polynomial, C_L polynomial), beta in rad, over +-30 deg
COEFFICIENTS = {
    "no-lift": ((1.10, 0.0, 0.40, 0.0), (0.0, 0.0, 0.0, 0.0)),
    "lift-x4": ((1.10, 0.0, 0.40, 0.0), (0.0, 1.0, 0.0, -0.30)),
    "lift-x8": ((1.10, 0.0, 0.40, 0.0), (0.0, 2.0, 0.0, -0.60)),
    "drag-x1.5": ((1.65, 0.0, 0.60, 0.0), (0.0, 0.25, 0.0, -0.30)),
}
VARIANTS = ("no-wind", "mean-only", "assumed", *COEFFICIENTS, "no-pantograph-gusts",
            "length-scale-150")
COLUMNS = ("mean_N", "std_N", "stat_max_N", "stat_min_N", "max_lateral_deviation_m",
           "max_head_uplift_m")


def _coefficient_file(directory: Path, name: str) -> str:
    drag, lift = COEFFICIENTS[name]
    path = directory / f"{name}.toml"
    path.write_text(
        f'name = "{name}"\ndescription = "sensitivity variant"\n'
        f"[drag]\npolynomial = {list(drag)}\nbeta_min_deg = -30.0\nbeta_max_deg = 30.0\n"
        f"[lift]\npolynomial = {list(lift)}\nbeta_min_deg = -30.0\nbeta_max_deg = 30.0\n"
    )
    return str(path)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--wind", type=float, default=30.0)
    ap.add_argument("--intensity", type=float, default=0.25)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--length", type=float, default=700.0, help="m of pantograph travel")
    ap.add_argument("--only", nargs="+", default=None, choices=VARIANTS)
    args = ap.parse_args()

    base = dynamics.load_case("pantowind/data/validation/chengdu-chongqing-case.toml")
    base = dataclasses.replace(base, wind=WindSettings(), aerodynamics=AerodynamicSettings())
    tmp = Path(tempfile.mkdtemp(prefix="pantowind-sensitivity-"))
    from pantowind.dynamics.case import _start

    start = float(_start(base, dynamics.prepare(base).state)[0])  # the leading pantograph
    sim = dataclasses.replace(base.simulation, end_x=start + args.length,
                              evaluation_window=(start + 100.0, start + args.length))
    base = dataclasses.replace(base, simulation=sim)
    print(f"U = {args.wind} m/s, I = {args.intensity}, seed {args.seed}, first {args.length} m "
          "(statistics after the first 100 m)")
    print("| variant | " + " | ".join(COLUMNS) + " | CPU s |")
    print("|---|" + "---|" * (len(COLUMNS) + 1))
    for name in args.only or VARIANTS:
        case = base
        if name in COEFFICIENTS:
            aero = AerodynamicSettings(contact_wire_coefficients=_coefficient_file(tmp, name))
            case = dataclasses.replace(case, aerodynamics=aero)
        elif name == "no-pantograph-gusts":
            pantographs = []
            for p in case.pantographs:
                f_mean = float(p.uplift_force(args.wind))
                law = AerodynamicUplift((f_mean, 0.0, 0.0), p.aerodynamic_uplift.train_speed_kmh,
                                        "F_air(U) held")
                pantographs.append(dataclasses.replace(p, aerodynamic_uplift=law))
            case = dataclasses.replace(case, pantographs=pantographs)
        elif name == "length-scale-150":
            ws = dataclasses.replace(case.wind, length_scale_u=150.0, length_scale_v=38.4,
                                     length_scale_w=9.4)
            case = dataclasses.replace(case, wind=ws)
        prep = dynamics.prepare(case)
        if name == "no-wind":
            u, i = 0.0, 0.0
        elif name == "mean-only":
            u, i = args.wind, 0.0
        else:
            u, i = args.wind, args.intensity
        c0 = time.process_time()
        res = dynamics.run(prep, mean_wind_speed=u, turbulence_intensity=i, seed=args.seed)
        cpu = time.process_time() - c0
        s = run_statistics(res)[0]
        print(f"| {name} | " + " | ".join(f"{float(s[c]):.3f}" if c.endswith("_m") else
                                          f"{float(s[c]):.1f}" for c in COLUMNS)
              + f" | {cpu:.0f} |", flush=True)


if __name__ == "__main__":
    main()
