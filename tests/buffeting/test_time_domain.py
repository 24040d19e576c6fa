"""The frequency-domain buffeting model against time-domain runs of the dynamics (the catenary
alone under a generated turbulent field, wire loads of Eqs. 13-18, Newmark) on a 4-span cut of
the chengdu-chongqing wires: RMS lateral and vertical displacement of the contact wire at the
interior mid-spans and steady arms, U = 30 m/s, I = 25 %.

The tolerance is three times the random error of an RMS estimated from one record of a Gaussian
process with the record's own spectrum (``record_sampling_error``, Bendat & Piersol; from the
time-domain record alone, so that a wrong frequency-domain model cannot widen it; the points
pooled over the spans can only have less) plus the second-order drag term the linear model leaves
out (std ~ I^2 / 4 = 1.6 %); the
frequency-domain value is the one expected for a record of the run's length (the variance of the
record's mean removed, ``BuffetingResponse.record_rms``). The full check (12 spans, 20 and 30 m/s,
9 % and 25 %, long records) is ``benchmarks/bench_buffeting_check.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pantowind.aerodynamics import mean_wind_static_state
from pantowind.buffeting import (
    batch_std,
    buffeting_response,
    record_sampling_error,
    wire_response_time_domain,
)
from pantowind.catenary import build_model, find_static_state, read_design
from pantowind.config import TableReader, load_toml
from pantowind.wind import WindSettings

TUNING = Path(__file__).resolve().parents[2] / "pantowind/data/validation/tuning"
U, I, SEED, RECORD, SPIN_UP, BATCHES = 30.0, 0.25, 11, 100.0, 5.0, 5


@pytest.fixture(scope="module")
def runs():
    path = TUNING / "chengdu-chongqing-12span.toml"
    data = load_toml(path)
    data["section"][0]["n_spans"] = 4
    model = build_model(read_design(TableReader(data, file=str(path))))
    q_u = mean_wind_static_state(model, find_static_state(model), U).q
    wind = WindSettings()
    fd = buffeting_response(model, q_u, U, wind, None, (model.rayleigh_alpha,
                                                         model.rayleigh_beta))
    cw = model.contact_wires[0]
    sx = np.unique(model.support_x)
    x = np.asarray(cw.x_nodes)
    mids = [int(np.argmin(np.abs(x - 0.5 * (a + b)))) for a, b in zip(sx[:-1], sx[1:],
                                                                        strict=True)]
    arms = [int(np.argmin(np.abs(x - a))) for a in sx]
    points = {"mid-span": np.array(mids), "steady arm": np.array(arms)}
    dofs = {(p, c): (cw.node_y_dofs if c == "lateral" else cw.node_z_dofs)[idx]
            for p, idx in points.items() for c in ("lateral", "vertical")}
    all_dofs = np.concatenate(list(dofs.values()))
    t, rec = wire_response_time_domain(model, q_u, U, I, SEED, SPIN_UP + RECORD, all_dofs,
                                       wind=wind, time_step=0.005)
    rec = rec[t >= SPIN_UP][None]
    return fd, dofs, rec


@pytest.mark.parametrize("point", ["mid-span", "steady arm"])
@pytest.mark.parametrize("direction", ["lateral", "vertical"])
def test_rms_agrees_with_time_domain(runs, point, direction):
    fd, dofs, rec = runs
    k = 0
    for key, d in dofs.items():
        if key == (point, direction):
            sl = slice(k, k + d.size)
            break
        k += d.size
    td, _ = batch_std(rec[:, :, sl], BATCHES)
    d = dofs[(point, direction)]
    expected = np.sqrt(np.mean([fd.record_rms(int(x), I, RECORD) ** 2 for x in d]))
    err = max(record_sampling_error(rec[0, :, k], 0.005) for k in range(sl.start, sl.stop))
    assert td == pytest.approx(expected, rel=3 * err + 0.25 * I**2)
