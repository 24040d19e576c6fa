"""``pantowind buffeting`` on a simulate case file: the table, the CSV and the figure; bad input
exits 2 naming the key."""

from __future__ import annotations

import csv

import pytest
from click.testing import CliRunner

from pantowind.buffeting import COLUMNS
from pantowind.cli import main

CASE = """
[model]
catenary = "benchmark-short"
pantographs = ["benchmark-3mass"]
train_speed_kmh = 250.0

[simulation]
time_step = 0.002

[record]
evaluation_window = [85.0, 135.0]

[wind]
mean_speed = 25.0
turbulence_intensity = {i}
"""


def test_buffeting_command_writes_table(tmp_path):
    case = tmp_path / "case.toml"
    case.write_text(CASE.format(i=0.2))
    out_csv, out_png = tmp_path / "b.csv", tmp_path / "b.png"
    res = CliRunner().invoke(main, ["buffeting", str(case), "--csv", str(out_csv), "--figure",
                                    str(out_png)])
    assert res.exit_code == 0, res.output
    rows = list(csv.DictReader(out_csv.open()))
    assert len(rows) == 1 and tuple(rows[0]) == COLUMNS
    row = {k: float(v) for k, v in rows[0].items()}
    assert row["mean_speed_mps"] == 25.0 and row["turbulence_intensity"] == 0.2
    # the expected maximum deviation is the mean position plus g sigma at the same node
    assert row["max_lateral_deviation_m"] > row["peak_factor"] * row["rms_lateral_midspan_m"]
    assert row["rms_lateral_max_m"] >= row["rms_lateral_midspan_m"] > 0
    assert out_png.stat().st_size > 0
    assert "modes up to" in res.output


@pytest.mark.parametrize("text, key", [
    (CASE.replace("turbulence_intensity = {i}\n", ""), "wind"),
    (CASE.format(i=-0.1), "wind.turbulence_intensity"),
])
def test_buffeting_command_bad_input(tmp_path, text, key):
    case = tmp_path / "case.toml"
    case.write_text(text)
    res = CliRunner().invoke(main, ["buffeting", str(case), "--csv", str(tmp_path / "b.csv")])
    assert res.exit_code == 2
    assert key in res.output and "Traceback" not in res.output
