"""The buffeting screen of a case or a campaign: a table over its (U, I)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..config import load_toml
from ..errors import ConfigError
from ._analysis import BuffetingResponse, buffeting_response
from ._settings import BuffetingSettings

#: Columns of the table, in order (units in the names; lengths in m).
COLUMNS = ("mean_speed_mps", "turbulence_intensity", "n_modes", "rms_lateral_max_m",
           "rms_vertical_max_m", "rms_lateral_midspan_m", "rms_vertical_midspan_m",
           "mean_blowout_max_m", "peak_factor", "max_lateral_deviation_m",
           "max_lateral_deviation_running_m", "cpu_s")


@dataclass
class BuffetingTable:
    """Rows (one per (U, I), keys :data:`COLUMNS`) and the response per mean speed."""

    rows: list[dict[str, float]]
    responses: dict[float, BuffetingResponse]
    duration: float
    window: tuple[float, float]
    source: str


def read_axes(path: str | Path) -> tuple[Any, tuple[float, ...], tuple[float, ...]]:
    """``(case, mean_speeds, intensities)`` of a campaign file (its default variant) or of a
    simulate case file with ``[wind] mean_speed`` and ``turbulence_intensity``."""
    from ..dynamics import load_case

    path = Path(path)
    data = load_toml(path)
    if "campaign" in data:
        from ..campaign import load_campaign

        c = load_campaign(path)
        case = getattr(c.physics, "case", None)
        if case is None:
            raise ConfigError("the buffeting screen needs a campaign of the dynamics executor",
                              file=str(path), key="campaign.executor")
        case.wind = getattr(c.physics, "wind_settings", None) or case.wind
        return case, tuple(c.axes.mean_speeds), tuple(c.axes.turbulence_intensities)
    case = load_case(path)
    u, i, _ = case.single_wind or (None, None, None)
    if u is None or i is None or case.wind is None:
        raise ConfigError("a case file needs [wind] mean_speed and turbulence_intensity for "
                          "the buffeting screen", file=str(path), key="wind")
    return case, (float(u),), (float(i),)


def buffeting_table(case: Any, mean_speeds: tuple[float, ...], intensities: tuple[float, ...],
                    settings: BuffetingSettings | None = None) -> BuffetingTable:
    """The buffeting response of the case's catenary at every (U, I) of the axes: one converged
    solution per mean speed (the linear response scales with I), rows over the case's evaluation
    window (the whole contact wire if the window holds none of its nodes); the expected maximum
    lateral deviation of the contact wire over the run's duration (its train passage), mean
    blow-out included."""
    from ..dynamics import prepare, run_path
    from ..wind import WindSettings

    speeds = [float(u) for u in mean_speeds if u > 0]
    prepared = prepare(case, mean_wind_speeds=speeds)
    model = prepared.model
    sim = case.simulation
    path = run_path(model, sim, len(case.pantographs))
    duration = path.duration(case.train_speed)
    lo, hi = (float(v) for v in path.evaluation_window)
    xs = np.concatenate([np.asarray(c.x_nodes) for c in model.contact_wires])
    if not np.any((xs >= lo) & (xs <= hi)):  # a stretch too short for the margins: all of it
        lo, hi = float(xs.min()), float(xs.max())
    ra = model.rayleigh_alpha if sim.rayleigh_alpha is None else sim.rayleigh_alpha
    rb = model.rayleigh_beta if sim.rayleigh_beta is None else sim.rayleigh_beta
    wind = case.wind or WindSettings()
    rows, responses = [], {}
    q_rest = np.asarray(prepared.state.q, dtype=float)
    for u in speeds:
        t0 = time.process_time()
        state_u = prepared.mean_wind[u][0]
        r = buffeting_response(model, state_u.q, u, wind, case.aerodynamics,
                               (float(ra or 0), float(rb or 0)), settings)
        responses[u] = r
        cpu = time.process_time() - t0
        for i in intensities:
            rows.append(_row(r, q_rest, float(i), duration, (lo, hi), model, cpu))
    return BuffetingTable(rows, responses, duration, (lo, hi), str(case.file))


def _row(r: BuffetingResponse, q_rest: np.ndarray, intensity: float, duration: float,
         window: tuple[float, float], model: Any, cpu: float) -> dict[str, float]:
    n = r.nodes
    cw = (n.kind == 0) & (n.x >= window[0]) & (n.x <= window[1])
    peak = r.peak_lateral(intensity, duration)
    k = np.flatnonzero(cw)[int(np.argmax(peak[cw]))]
    mid = _midspan_nodes(model, n, cw)
    g = (peak[k] - abs(r.y_mean[k])) / max(intensity * r.rms_lateral[k], 1e-300)
    return {
        "mean_speed_mps": r.mean_speed,
        "turbulence_intensity": intensity,
        "n_modes": r.n_modes,
        "rms_lateral_max_m": float(intensity * r.rms_lateral[cw].max()),
        "rms_vertical_max_m": float(intensity * r.rms_vertical[cw].max()),
        "rms_lateral_midspan_m": float(intensity * np.median(r.rms_lateral[mid])),
        "rms_vertical_midspan_m": float(intensity * np.median(r.rms_vertical[mid])),
        "mean_blowout_max_m": float(np.abs(r.y_mean[cw] - q_rest[n.y_dof[cw]]).max()),
        "peak_factor": float(g),
        "max_lateral_deviation_m": float(peak[k]),
        "max_lateral_deviation_running_m": float(peak[cw & running_wire(model, n, r.z_mean)].max()),
        "cpu_s": cpu,
    }


def running_wire(model: Any, nodes: Any, z_mean: np.ndarray) -> np.ndarray:
    """(n,) bool: the contact-wire nodes of ``nodes`` (a :class:`WireNodes`) on the lowest contact
    wire at their x, i.e. the wire a pantograph meets (``z_mean`` (n,) the nodes' heights [m];
    the other contact wires' heights interpolated linearly at the node's x). Where a single
    contact wire runs, all its nodes; in an overlap, the out-of-running wire rising to its anchor
    is left out."""
    out = nodes.kind == 0
    wires = [np.asarray(c.node_z_dofs) for c in model.contact_wires]
    if len(wires) < 2:
        return out
    pos = {int(d): i for i, d in enumerate(nodes.z_dof)}
    for a, za in enumerate(wires):
        ia = np.array([pos[int(d)] for d in za])
        for b, zb in enumerate(wires):
            if a == b:
                continue
            ib = np.array([pos[int(d)] for d in zb])
            xb = nodes.x[ib]
            order = np.argsort(xb)
            xb, hb = xb[order], z_mean[ib][order]
            inside = (nodes.x[ia] >= xb[0]) & (nodes.x[ia] <= xb[-1])
            above = z_mean[ia] > np.interp(nodes.x[ia], xb, hb)
            out[ia[inside & above]] = False
    return out


def _midspan_nodes(model: Any, nodes: Any, mask: np.ndarray) -> np.ndarray:
    """Indices of the contact-wire nodes (within ``mask``) nearest each span's middle."""
    sx = np.unique(np.asarray(model.support_x, dtype=float))
    mids = 0.5 * (sx[1:] + sx[:-1])
    idx = np.flatnonzero(mask)
    out = [idx[np.argmin(np.abs(nodes.x[idx] - m))] for m in mids
           if nodes.x[idx].min() <= m <= nodes.x[idx].max()]
    return np.array(out or idx[:1], dtype=np.int64)


def write_table_csv(table: BuffetingTable, path: str | Path) -> None:
    """The rows as CSV (header :data:`COLUMNS`)."""
    import csv

    with Path(path).open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        for row in table.rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})


def plot_table(table: BuffetingTable, path: str | Path) -> None:
    """Figure: RMS lateral and vertical displacement of the contact wire along the line per mean
    speed (I = the largest of the axes), and the expected maximum lateral deviation against I."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.2))
    i_max = max(r["turbulence_intensity"] for r in table.rows)
    for u, r in table.responses.items():
        cw = r.nodes.kind == 0
        x = r.nodes.x[cw]
        a1.plot(x, 1000 * i_max * r.rms_lateral[cw], lw=0.8, label=f"lateral, U = {u:g} m/s")
        a1.plot(x, 1000 * i_max * r.rms_vertical[cw], lw=0.8, ls="--",
                label=f"vertical, U = {u:g} m/s")
        rows = [row for row in table.rows if row["mean_speed_mps"] == u]
        a2.plot([100 * row["turbulence_intensity"] for row in rows],
                [row["max_lateral_deviation_m"] for row in rows], "o-", label=f"U = {u:g} m/s")
    a1.set_xlabel("x [m]")
    a1.set_ylabel(f"RMS displacement of the contact wire [mm], I = {100 * i_max:g} %")
    a1.legend(fontsize=8)
    a2.set_xlabel("turbulence intensity I [%]")
    a2.set_ylabel("expected max lateral deviation [m]")
    a2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
