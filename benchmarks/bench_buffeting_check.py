"""The frequency-domain buffeting model against time-domain runs of the same catenary under the
same wind, without pantographs (docs/validation.md, "Buffeting").

    OPENBLAS_NUM_THREADS=1 nice .venv/bin/python benchmarks/bench_buffeting_check.py \\
        [--spans 12] [--speeds 20 30] [--intensities 0.09 0.25] [--seeds 1 2 3] \\
        [--duration 300] [--spin-up 10] [--time-step 0.005] [--batches 10] [--figure FILE]

Model: the 12-span tuning copy of chengdu-chongqing (``--spans`` cuts it shorter). For each U the
mean-wind static state and :func:`pantowind.buffeting.buffeting_response`; for each (U, I) and
seed a run of :func:`pantowind.buffeting.wire_response_time_domain` (the dynamics' integrator, the
wire loads of Eqs. 13-18, a generated field). Points: the contact wire at the middle of every
interior span and at every interior steady arm; their variances pooled. Prints per (U, I), point
and direction the time-domain std with its sampling error (batch means over the records, and the
random error of one point's RMS for a Gaussian process with the frequency-domain spectrum, Bendat
& Piersol, over the seeds), the frequency-domain RMS (also as expected from a record of the
run's length), the ratio, and the CPU time of both.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from pantowind.aerodynamics import mean_wind_static_state
from pantowind.buffeting import (
    BuffetingSettings,
    batch_std,
    buffeting_response,
    wire_response_time_domain,
)
from pantowind.catenary import build_model, find_static_state, read_design
from pantowind.config import TableReader, load_toml
from pantowind.wind import WindSettings

TUNING = Path(__file__).resolve().parent.parent / "pantowind/data/validation/tuning"


def cut_model(path: str, spans: int):
    """The design of ``path`` (one tension section) with ``spans`` spans (0: as it is), built,
    and its no-wind static state."""
    data = load_toml(path)
    if spans:
        data["section"][0]["n_spans"] = int(spans)
        data["section"][0].pop("span_lengths", None)
    design = read_design(TableReader(data, file=str(path)), name_default=Path(path).stem)
    model = build_model(design)
    return model, find_static_state(model)


def check_points(model) -> dict[str, np.ndarray]:
    """Contact-wire node indices (along ``model.contact_wires[0]``) at the interior mid-spans and
    the interior steady arms."""
    cw = model.contact_wires[0]
    sx = np.unique(np.asarray(model.support_x, dtype=float))
    x = np.asarray(cw.x_nodes)
    mids = 0.5 * (sx[1:-2] + sx[2:-1]) if sx.size > 3 else 0.5 * (sx[:-1] + sx[1:])
    arms = sx[1:-1]
    return {"mid-span": np.array([np.argmin(np.abs(x - m)) for m in mids]),
            "steady arm": np.array([np.argmin(np.abs(x - a)) for a in arms])}


def run(args) -> list[dict]:
    model, state = cut_model(args.catenary, args.spans)
    print(f"model: {np.unique(model.support_x).size + 1} spans, {model.n_dof} DOF", flush=True)
    wind = WindSettings()
    cw = model.contact_wires[0]
    pts = check_points(model)
    ray = (model.rayleigh_alpha, model.rayleigh_beta)
    rows, spectra = [], {}
    for u in args.speeds:
        q_u = mean_wind_static_state(model, state, u).q
        t0 = time.process_time()
        fd = buffeting_response(model, q_u, u, wind, None, ray,
                                BuffetingSettings(sampled_field=args.sampled_field))
        cpu_fd = time.process_time() - t0
        print(f"U = {u:g} m/s: frequency domain {cpu_fd:.1f} CPU s, {fd.n_modes} modes up to "
              f"{fd.cutoff_hz:g} Hz (halving: {100 * fd.error_modes:.2f} %, grid "
              f"{100 * fd.error_grid:.2f} %)", flush=True)
        node_of = {int(d): i for i, d in enumerate(fd.nodes.y_dof)}
        dofs = {(name, c): (cw.node_y_dofs if c == "lateral" else cw.node_z_dofs)[idx]
                for name, idx in pts.items() for c in ("lateral", "vertical")}
        all_dofs = np.concatenate(list(dofs.values()))
        for i in args.intensities:
            t0 = time.process_time()
            recs = []
            for seed in args.seeds:
                t, x = wire_response_time_domain(model, q_u, u, i, seed,
                                                 args.spin_up + args.duration, all_dofs,
                                                 wind=wind, time_step=args.time_step)
                recs.append(x[t >= args.spin_up])
            cpu_td = time.process_time() - t0
            recs = np.array(recs)
            k = 0
            for (name, c), d in dofs.items():
                sl = slice(k, k + d.size)
                k += d.size
                std, err = batch_std(recs[:, :, sl], args.batches)
                idx = [node_of[int(y)] for y in cw.node_y_dofs[pts[name]]]
                rms = fd.rms_lateral[idx] if c == "lateral" else fd.rms_vertical[idx]
                fd_rms = float(i * np.sqrt(np.mean(rms**2)))
                fd_rec = float(np.sqrt(np.mean([fd.record_rms(int(dd), i, args.duration) ** 2
                                                for dd in d])))
                err_g = max(fd.sampling_error(int(dd), args.duration) for dd in d) / np.sqrt(
                    len(args.seeds))
                rows.append({"U": u, "I": i, "point": name, "direction": c, "td": std,
                             "err": err, "err_g": err_g, "fd": fd_rms, "fd_rec": fd_rec,
                             "ratio": std / fd_rec,
                             "cpu_td": cpu_td, "cpu_fd": cpu_fd})
                if name == "mid-span":
                    spectra[(u, i, c)] = (recs[:, :, sl], fd, d)
            _print_rows(rows[-4:], args)
    if args.figure:
        _figure(spectra, args)
    return rows


def _print_rows(rows, args) -> None:
    for r in rows:
        print(f"| {r['U']:g} | {100 * r['I']:g} % | {r['point']} | {r['direction']} | "
              f"{1000 * r['td']:.2f} | {100 * r['err']:.1f} % | {100 * r['err_g']:.1f} % | "
              f"{1000 * r['fd']:.2f} | "
              f"{1000 * r['fd_rec']:.2f} | "
              f"{r['ratio']:.3f} | {r['cpu_td']:.0f} / {r['cpu_fd']:.0f} |", flush=True)


def _figure(spectra, args) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.signal import welch

    keys = sorted({k[:2] for k in spectra})
    fig, axes = plt.subplots(2, len(keys), figsize=(4.5 * len(keys), 7), squeeze=False)
    for (u, i, c), (x, fd, ydofs) in spectra.items():
        ax = axes[0 if c == "lateral" else 1][keys.index((u, i))]
        f, p = welch(x, fs=1.0 / args.time_step, nperseg=min(4096, x.shape[1]), axis=1,
                     detrend="constant")
        p = p.mean(axis=(0, 2))
        keep = (f > 0) & (f <= 5.0)
        fg = f[keep]
        s_fd = np.mean([fd.spectrum(int(d), fg, i) for d in ydofs], axis=0)
        ax.loglog(fg, p[keep], lw=0.8, label="time domain (Welch)")
        ax.loglog(fg, s_fd, lw=1.2, label="frequency domain")
        ax.set_title(f"U = {u:g} m/s, I = {100 * i:g} %: mid-span, {c}", fontsize=9)
        ax.set_xlabel("f [Hz]")
        ax.set_ylabel("PSD [m^2/Hz]")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.figure, dpi=120)
    print(f"wrote {args.figure}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--catenary", default=str(TUNING / "chengdu-chongqing-12span.toml"))
    ap.add_argument("--spans", type=int, default=0, help="cut the section to this many spans")
    ap.add_argument("--speeds", type=float, nargs="+", default=[20.0, 30.0])
    ap.add_argument("--intensities", type=float, nargs="+", default=[0.09, 0.25])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--duration", type=float, default=300.0, help="s recorded per run")
    ap.add_argument("--spin-up", type=float, default=10.0, help="s discarded at the start")
    ap.add_argument("--time-step", type=float, default=0.005)
    ap.add_argument("--batches", type=int, default=10, help="batches per run (sampling error)")
    ap.add_argument("--figure", default=None)
    ap.add_argument("--sampled-field", action=argparse.BooleanOptionalAction, default=True,
                    help="frequency domain with the spectra of the sampled, linearly "
                         "interpolated field (default) or the target spectra")
    args = ap.parse_args()
    print("| U [m/s] | I | point | direction | time domain std [mm] | sampling error, batch "
          "means | sampling error, Gaussian (one point) | frequency domain RMS [mm] | frequency "
          "domain, record of the run's length [mm] | ratio TD / FD (record) | CPU s TD / FD |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    run(args)


if __name__ == "__main__":
    main()
