"""`pantowind wind export`: the HDF5 layout, attributes, the plot, and bad input (exit 2)."""

from __future__ import annotations

import h5py
import numpy as np
from click.testing import CliRunner

from pantowind.cli import main

CASE = """
[grid]
x_start = 0.0
x_end = 60.0
spacing = 2.0
messenger_height = 6.9
dropper_height = 6.1
contact_wire_height = 5.3
pantograph_height = 4.5

[model]
train_speed_kmh = 216.0
pantographs = 1

[wind]
record_duration = 120.0
length_scale_u = 30.0
length_scale_u_source = "test"
mean_speeds = [20.0]
"""


def _run(tmp_path, text, *args):
    case = tmp_path / "case.toml"
    case.write_text(text)
    return CliRunner().invoke(main, ["wind", "export", str(case), *args])


def test_export_writes_layout_and_attributes(tmp_path):
    out, png = tmp_path / "wind.h5", tmp_path / "wind.png"
    res = _run(tmp_path, CASE, "--wind-speed", "20", "--ti", "0.15", "--seed", "4", "--out",
               str(out), "--plot", str(png))
    assert res.exit_code == 0, res.output
    with h5py.File(out) as h5:
        t, p, v = h5["time"][()], h5["points"][()], h5["velocity"][()]
        a = dict(h5.attrs)
    assert p.shape == (124, 3) and v.shape == (3, 124, t.size)
    # window = run length 60 m / 60 m/s = 1 s
    assert t[0] == 0.0 and t[-1] == np.float64(1.0)
    assert a["mean_speed"] == 20.0 and a["turbulence_intensity"] == 0.15
    assert a["seed_entropy"] == "4" and a["length_scale_u"] == 30.0
    for key in ("length_scale_v", "decay_along_track_u", "decay_vertical_w", "sigma_v_ratio",
                "coherence", "record_duration", "time_step", "max_frequency", "amplitudes"):
        assert key in a
    assert png.stat().st_size > 10_000
    from pantowind.wind import LineGrid, WindSettings, generate_field

    s = WindSettings(record_duration=120.0, length_scale_u=30.0, duration=1.0)
    ref = generate_field(LineGrid(0.0, 60.0, 2.0, [6.9, 6.1, 5.3, 4.5]), 20.0, 0.15, 4, s)
    assert np.array_equal(ref.velocity, v)


def test_export_bad_input_exit_2(tmp_path):
    out = tmp_path / "w.h5"
    res = _run(tmp_path, CASE, "--wind-speed", "0", "--ti", "0.15", "--seed", "4", "--out",
               str(out))
    assert res.exit_code == 2 and "[--wind-speed]" in res.output
    res = _run(tmp_path, CASE.replace("length_scale_u = 30.0", "length_scale_uu = 30.0"),
               "--wind-speed", "20", "--ti", "0.15", "--seed", "4", "--out", str(out))
    assert res.exit_code == 2 and "wind.length_scale_uu" in res.output
    res = _run(tmp_path, CASE.replace("[grid]", "[gird]"), "--wind-speed", "20", "--ti", "0.15",
               "--seed", "4", "--out", str(out))
    assert res.exit_code == 2 and "grid" in res.output
    assert not out.exists()


def test_export_from_catenary_preset(tmp_path):
    from pantowind import catenary

    text = ('[model]\ncatenary = "benchmark-simple"\ntrain_speed_kmh = 300\n'
            'pantographs = ["dsa380"]\n\n[wind]\nrecord_duration = 60.0\n')
    out = tmp_path / "w.h5"
    res = _run(tmp_path, text, "--wind-speed", "25", "--ti", "0.2", "--seed", "1", "--out",
               str(out), "--duration", "2")
    assert res.exit_code == 0, res.output
    design = catenary.load_design("benchmark-simple")
    with h5py.File(out) as h5:
        p = h5["points"][()]
        assert h5["velocity"].shape == (3, p.shape[0], 21)
    assert p[:, 0].min() == design.x_start and np.isclose(p[:, 2].max(), design.messenger_height)
