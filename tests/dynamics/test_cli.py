"""`pantowind simulate`: bad input exits 2 naming file and key; the printed statistics are those of
the written run file."""

from click.testing import CliRunner

from pantowind.assessment import run_statistics
from pantowind.cli import main
from pantowind.dynamics import load_run

CASE = """
[model]
catenary = "benchmark-simple"
pantographs = ["benchmark-3mass"]
train_speed_kmh = 200.0
start_x = 20.0
end_x = 75.0
[simulation]
time_step = 0.002
[record]
evaluation_window = [30.0, 70.0]
"""


def test_bad_case_exits_2_with_file_and_key(tmp_path):
    case = tmp_path / "bad.toml"
    case.write_text(CASE.replace("time_step = 0.002", "time_step = -0.002\nbogus = 1"))
    res = CliRunner().invoke(main, ["simulate", str(case), "--out", str(tmp_path / "r.h5")])
    assert res.exit_code == 2
    assert "bad.toml: [simulation.time_step] expected a positive time step" in res.output
    assert "[simulation.bogus] unknown key" in res.output
    assert "Traceback" not in res.output


def test_printed_statistics_are_those_of_the_written_file(tmp_path):
    case = tmp_path / "case.toml"
    case.write_text(CASE)
    out = tmp_path / "run.h5"
    res = CliRunner().invoke(main, ["simulate", str(case), "--out", str(out), "--no-progress",
                                    "--plot", str(tmp_path / "run.png")])
    assert res.exit_code == 0, res.output
    stats = run_statistics(load_run(out))[0]
    assert f"{stats['std_N']:10.2f} N" in res.output
    assert f"{stats['mean_N']:10.2f} N" in res.output
    assert (tmp_path / "run.png").stat().st_size > 0


def test_simulate_with_a_wind_table_runs_that_wind(tmp_path):
    """A [wind] table of a simulate case (mean speed, intensity, seed and spectral keys): the run
    is the windy run of pantowind.dynamics.run with those inputs, and the printed statistics
    are those of the written file; a bad wind key exits 2 naming it."""
    import numpy as np

    from pantowind import dynamics

    wind = "[wind]\nmean_speed = 20.0\nturbulence_intensity = 0.15\nseed = 7\n"
    case = tmp_path / "windy.toml"
    case.write_text(CASE + wind)
    out = tmp_path / "run.h5"
    res = CliRunner().invoke(main, ["simulate", str(case), "--out", str(out), "--no-progress"])
    assert res.exit_code == 0, res.output
    r = load_run(out)
    assert (r.attrs["mean_wind_speed"], r.attrs["turbulence_intensity"], r.attrs["seed"]) == (
        20.0, 0.15, 7)
    w = r.wind_at_pantograph[0]
    assert abs(w.mean() - 20.0) < 3.0 and w.std() > 0.3  # gusts about the mean at the head
    direct = dynamics.run(dynamics.prepare(dynamics.load_case(case)), mean_wind_speed=20.0,
                          turbulence_intensity=0.15, seed=7)
    assert np.array_equal(direct.contact_force, r.contact_force)
    stats = run_statistics(r)[0]
    assert f"{stats['std_N']:10.2f} N" in res.output
    case.write_text(CASE + wind.replace("seed = 7", "seed = -7"))
    res = CliRunner().invoke(main, ["simulate", str(case), "--out", str(out), "--no-progress"])
    assert res.exit_code == 2
    assert "windy.toml: [wind.seed]" in res.output and "Traceback" not in res.output
