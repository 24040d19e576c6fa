"""A newcomer's first hour: each trap as the user meets it (the command, its exit status and the
line printed), on the shipped smoke campaign and a one-job campaign of the real executor."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from click.testing import CliRunner

from pantowind.cli import main

REPO = Path(__file__).resolve().parents[2]
SMOKE = REPO / "campaigns" / "smoke.toml"
SMOKE_VARIANTS = REPO / "campaigns" / "smoke-variants.toml"

#: One job of the real executor that costs seconds: 20 m of run over a steady arm, no wind.
TINY = """\
[campaign]
name = "tiny"

[model]
catenary = "benchmark-short"
pantographs = ["benchmark-3mass"]
train_speed_kmh = 300.0
start_x = 45.0
end_x = 65.0

[simulation]
time_step = 0.002

[record]
evaluation_window = [50.0, 60.0]

[wind]
mean_speeds = [0.0]
turbulence_intensities = [0.0]
realisations = 1
base_seed = 1

[assessment]
stat_max_limit_N = 350.0
"""


def cli(*args: str | Path):
    """The command as a user types it; its exit status and what it printed."""
    return CliRunner().invoke(main, [str(a) for a in args])


def smoke_with(tmp_path: Path, old: str, new: str, name: str = "smoke.toml") -> Path:
    text = SMOKE.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


def error_lines(output: str) -> list[str]:
    return [line for line in output.splitlines() if line.startswith("error:")]


# ------------------------------------------------------------ 1. caught before a store is written
@pytest.mark.parametrize("dry", [True, False])
def test_end_x_beyond_the_catenary_exits_2_with_nothing_written(tmp_path, dry):
    path = smoke_with(tmp_path, "end_x = 200.0", "end_x = 2000.0")
    out = tmp_path / "store"
    res = cli("run", path, "--out", out, "--backend", "serial", "--no-progress",
              *(["--dry-run"] if dry else []))
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    # benchmark-short: 4 spans of 55 m, so the contact wire ends at 220 m
    assert "[model.end_x]" in line and "2000.00" in line and "<= 220.00 m" in line
    assert not out.exists()


def test_train_speed_above_the_wave_speed_is_refused_by_dry_run(tmp_path):
    design = tomllib.loads((REPO / "pantowind/data/catenaries/benchmark-short.toml").read_text())
    cw = design["contact_wire"]
    wave_kmh = 3.6 * math.sqrt(cw["tension"] / cw["mass_per_length"])  # sqrt(T / rho_A)
    path = smoke_with(tmp_path, "train_speed_kmh = 300.0", "train_speed_kmh = 600.0")
    out = tmp_path / "store"
    res = cli("run", path, "--out", out, "--dry-run")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    assert "[model.train_speed_kmh]" in line
    assert f"give a train_speed_kmh below {wave_kmh:.1f}" in line  # says what to do, not cut off
    assert not out.exists()


def test_evaluation_window_without_samples_is_refused_by_dry_run(tmp_path):
    # the default window leaves 2 spans out at each end: nothing is left of 4 spans
    path = tmp_path / "tiny.toml"
    path.write_text(TINY.replace("evaluation_window = [50.0, 60.0]", ""))
    res = cli("run", path, "--out", tmp_path / "store", "--dry-run")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    assert "[record.evaluation_margin_spans]" in line and "evaluation_window" in line


# ------------------------------------------------------------------------ 2. errors that are true
@pytest.mark.parametrize(("old", "new", "key"), [
    ("time_step = 0.001", "time_step = -0.001", "[simulation.time_step]"),
    ("interval = 0.002 ", "interval = 0.0025", "[record.interval]"),
])
def test_a_bad_setting_does_not_blame_the_uplift_law(tmp_path, old, new, key):
    path = smoke_with(tmp_path, old, new)
    res = cli("run", path, "--out", tmp_path / "store", "--dry-run")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)  # the file sets allow_uplift_law_at_other_speed = true
    assert key in line
    assert "allow_uplift_law_at_other_speed" not in res.output


# ---------------------------------------------------------------- 3. refusals that say what next
@pytest.fixture(scope="module")
def tiny_store(tmp_path_factory):
    """A store of one real job (a few seconds)."""
    folder = tmp_path_factory.mktemp("tiny")
    path = folder / "tiny.toml"
    path.write_text(TINY)
    out = folder / "store"
    res = cli("run", path, "--out", out, "--backend", "serial", "--no-progress")
    assert res.exit_code == 0, res.output
    return path, out


def test_only_the_assessment_changed_points_to_report(tiny_store, tmp_path):
    path, out = tiny_store
    changed = tmp_path / "tiny.toml"
    changed.write_text(TINY.replace("stat_max_limit_N = 350.0", "stat_max_limit_N = 300.0"))
    res = cli("run", changed, "--out", out, "--no-progress")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    assert "physics.assessment.stat_max_limit_N: was 350.0, now 300.0" in line
    assert f"`pantowind report {out} --assessment {changed}`" in line
    # and that command does what the user wants, with the campaign file as it is
    csv = tmp_path / "jobs.csv"
    res = cli("report", out, "--assessment", changed, "--csv", csv)
    assert res.exit_code == 0, res.output
    assert csv.exists()


def test_a_model_change_does_not_point_to_report(tiny_store, tmp_path):
    path, out = tiny_store
    changed = tmp_path / "tiny.toml"
    changed.write_text(TINY.replace("time_step = 0.002", "time_step = 0.001"))
    res = cli("run", changed, "--out", out, "--dry-run")
    assert res.exit_code == 2
    assert "simulation.time_step" in res.output and "--assessment" not in res.output


@pytest.mark.parametrize("dry", [True, False])
def test_a_store_of_another_campaign_says_so(tiny_store, dry):
    _path, out = tiny_store
    res = cli("run", SMOKE_VARIANTS, "--out", out, *(["--dry-run"] if dry else []))
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    assert "this is the store of another campaign ('tiny', not 'smoke-variants')" in line
    assert "another --out" in line


@pytest.mark.parametrize("dry", [True, False])
def test_a_folder_that_is_not_a_store_is_refused_by_dry_run_too(tmp_path, dry):
    out = tmp_path / "notes"
    out.mkdir()
    (out / "readme.txt").write_text("mine")
    res = cli("run", SMOKE, "--out", out, "--no-progress", *(["--dry-run"] if dry else []))
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    assert "not a pantowind campaign store (contains readme.txt); choose another --out" in line
    assert sorted(p.name for p in out.iterdir()) == ["readme.txt"]


def test_simulate_a_campaign_file_names_run(tmp_path):
    res = cli("simulate", SMOKE, "--out", tmp_path / "run.h5")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    assert "this is a campaign file" in line and f"`pantowind run {SMOKE}`" in line
    assert "unknown key" not in res.output


@pytest.mark.parametrize("command", [
    ["simulate", "case.toml", "--out", "run.h5"],
    ["wind", "export", "case.toml", "--wind-speed", "20", "--ti", "0.1", "--seed", "1",
     "--out", "w.h5"],
])
def test_a_missing_case_lists_the_shipped_ones(tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    shipped = sorted(p.stem for p in (REPO / "pantowind/data/cases").glob("*.toml"))
    res = cli(*command)
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    assert "file not found: case.toml" in line and ", ".join(shipped) in line


# --------------------------------------------------------------- 5. one rule for U, I and seeds
def campaign_line(tmp_path: Path, old: str, new: str) -> str:
    res = cli("run", smoke_with(tmp_path, old, new), "--out", tmp_path / "s", "--dry-run")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    return line


def export(tmp_path: Path, *args: str):
    return cli("wind", "export", SMOKE, "--out", tmp_path / "w.h5", *args)


def test_wind_speed_above_100_is_refused_by_export_as_by_a_campaign(tmp_path):
    res = export(tmp_path, "--wind-speed", "300", "--ti", "0.1", "--seed", "1")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    rule = "expected mean wind speeds in m/s (0 <= U <= 100)"
    assert line == f"error: [--wind-speed] {rule}, got 300.0"
    assert rule in campaign_line(tmp_path, "mean_speeds = [15.0, 25.0]", "mean_speeds = [300.0]")
    assert not (tmp_path / "w.h5").exists()


def test_intensity_as_a_percentage_names_the_option_and_the_unit(tmp_path):
    res = export(tmp_path, "--wind-speed", "20", "--ti", "17", "--seed", "1")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    rule = "expected fractions 0 <= I < 1 (0.15 for 15 %)"
    assert line == f"error: [--ti] {rule}, got 17.0"
    assert rule in campaign_line(tmp_path, "turbulence_intensities = [0.10, 0.20]",
                                 "turbulence_intensities = [10.0, 20.0]")


def test_intensity_zero_is_explained_by_export_and_accepted_by_a_campaign(tmp_path):
    res = export(tmp_path, "--wind-speed", "20", "--ti", "0", "--seed", "1")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    assert line.startswith("error: [--ti] expected I > 0: I = 0 is a run without turbulence, "
                           "which has no field")
    path = smoke_with(tmp_path, "turbulence_intensities = [0.10, 0.20]",
                      "turbulence_intensities = [0.0, 0.20]")
    assert cli("run", path, "--out", tmp_path / "s", "--dry-run").exit_code == 0


def test_negative_seed_names_the_option_not_numpy(tmp_path):
    res = export(tmp_path, "--wind-speed", "20", "--ti", "0.1", "--seed", "-1")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    assert line == "error: [--seed] expected an integer 0 <= seed < 2**63, got -1"
    assert "SeedSequence" not in res.output
    assert campaign_line(tmp_path, "base_seed = 20261212", "base_seed = -1").endswith(
        "[wind.base_seed] expected an integer 0 <= seed < 2**63, got -1")


# ------------------------------------------------------------------------------ status display
def test_status_shows_intensities_as_the_report_does(tmp_path, monkeypatch):
    # a store with I = 10 % and 20 % needs wind: the toy executor writes one in milliseconds
    from tests.campaign.conftest import TOY, campaign_text

    monkeypatch.setenv("PANTOWIND_CAMPAIGN_EXECUTOR", TOY)
    path = tmp_path / "toy.toml"
    path.write_text(campaign_text(speeds=(20.0,), intensities=(0.1, 0.2), realisations=1))
    out = tmp_path / "store"
    assert cli("run", path, "--out", out, "--backend", "serial", "--no-progress").exit_code == 0
    res = cli("status", out)
    assert res.exit_code == 0
    rows = [line.split() for line in res.output.splitlines() if re.match(r"\s+20\s", line)]
    assert [r[1:3] for r in rows] == [["10", "%"], ["20", "%"]]


# -------------------------------------------------------- 7. nothing heavy where nothing is run
@pytest.mark.parametrize("args", [
    ["run", str(SMOKE), "--dry-run", "--out", "{tmp}/store"],
    ["status", "{store}"],
])
def test_dry_run_and_status_load_no_numba_scipy_matplotlib_or_pandas(tiny_store, tmp_path, args):
    _path, store = tiny_store
    argv = [a.format(tmp=tmp_path, store=store) for a in args]
    code = (
        "import sys\n"
        "from pantowind.cli import main\n"
        f"try:\n    main({argv!r})\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
        "finally:\n"
        "    heavy = [m for m in ('numba', 'scipy', 'matplotlib', 'pandas') if m in sys.modules]\n"
        "    print('heavy:', heavy)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=REPO, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "heavy: []" in res.stdout


# ------------------------------------------- 1. what every turbulent job would find, found first
@pytest.mark.parametrize(("extra", "line_end"), [
    ("record_duration = 1.0", "[wind.record_duration] the run lasts 2.16 s (its path at 300 km/h) "
     "but the wind record only 1 s: give a record_duration longer than the run"),
    ("grid_spacing = 50.0", "[wind.grid_spacing] a spacing of 50 m cannot resolve max_frequency = "
     "2.5 Hz at U = 15 m/s: the gust wavelength U/f = 6 m needs spacing <= 3 m (reduce the "
     "spacing or wind.max_frequency)"),
    ('coherence = "davenport"\nmethod = "markov"', "[wind.method] method 'markov' is exact only "
     "for coherence = 'separable'; use 'circulant' or 'direct' for 'davenport'"),
])
def test_a_wind_setting_no_job_could_use_is_refused_by_dry_run(tmp_path, extra, line_end):
    # smoke: 180 m at 300 km/h = 2.16 s (with the two extra steps of 1 ms), U = 15 and 25 m/s,
    # max_frequency 2.5 Hz (pantowind/data/wind/generator.toml): spacing <= 15 / 5 = 3 m
    path = smoke_with(tmp_path, "common_random_numbers = false",
                      f"common_random_numbers = false\n{extra}")
    res = cli("run", path, "--out", tmp_path / "store", "--dry-run")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    assert line.endswith(line_end)


def test_dry_run_refuses_the_options_a_run_refuses(tmp_path):
    res = cli("run", SMOKE, "--out", tmp_path / "store", "--dry-run", "--scheduler", "tcp://h:1")
    assert res.exit_code == 2
    assert "Error: --scheduler needs --backend dask" in res.output


def test_a_record_interval_too_coarse_for_the_filter_is_refused_by_dry_run(tmp_path):
    # 0.025 s samples at 40 Hz: Nyquist 20 Hz, not above the 20 Hz cut-off (EN 50317)
    path = smoke_with(tmp_path, "interval = 0.002 ", "interval = 0.025 ")
    res = cli("run", path, "--out", tmp_path / "store", "--dry-run")
    assert res.exit_code == 2
    (line,) = error_lines(res.output)
    assert "[record.interval] a record interval of 0.025 s samples at 40 Hz" in line
    assert "give an interval below 1 / (2 x 20 Hz) = 0.025 s" in line
    path = smoke_with(tmp_path, "interval = 0.002 ", "interval = 0.02  ", name="ok.toml")
    assert cli("run", path, "--out", tmp_path / "store", "--dry-run").exit_code == 0
