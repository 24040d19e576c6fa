"""The case-study files agree with the paper and with each other: the validated model is the one
the crosswind campaigns assess (paper Sec. 5: "validated against the measurement data in
Table 1"), the stretch is the paper's, and the axes and thresholds are those of Sec. 5."""

from __future__ import annotations

from pathlib import Path

import pytest

from pantowind.campaign import expand_jobs, load_campaign
from pantowind.catenary import load_design
from pantowind.dynamics import load_case
from pantowind.validation import load_reference

REPO = Path(__file__).resolve().parents[2]
CAMPAIGNS = ["chengdu-chongqing-validation", "chengdu-chongqing-crosswind",
             "chengdu-chongqing-crosswind-quick"]


@pytest.fixture(scope="module")
def validation_case():
    case_path, _source, _rows = load_reference("chengdu-chongqing")
    return load_case(case_path)


def _model_of(case):
    return {
        "catenary": case.catenary,
        "pantographs": list(case.pantographs),
        "train_speed_kmh": case.train_speed_kmh,
        "element_length": case.element_length,
        "simulation": case.simulation,
    }


@pytest.mark.parametrize("name", CAMPAIGNS)
def test_campaigns_run_the_validated_model(name, validation_case, monkeypatch):
    monkeypatch.delenv("PANTOWIND_CAMPAIGN_EXECUTOR", raising=False)
    campaign = load_campaign(REPO / "campaigns" / f"{name}.toml")
    assert _model_of(campaign.physics.case) == _model_of(validation_case)


def test_validation_case_is_the_line_test(validation_case):
    # paper Sec. 2.4 / Table 1: 378 km/h, F0 + F_air(0) = 188.22 N with F_air(0) = 131.9 N (Eq. 23)
    assert validation_case.train_speed_kmh == 378.0
    (pantograph,) = validation_case.pantographs
    assert pantograph.static_uplift + pantograph.uplift_force(0.0) == pytest.approx(188.22,
                                                                                    abs=1e-9)
    assert pantograph.uplift_force(0.0) == pytest.approx(131.9, abs=1e-12)
    assert validation_case.single_wind is None


def test_stretch_is_two_tension_sections_of_2888_m():
    # paper Sec. 2.4: two tension sections from km 83.093 to km 85.981 = 2.888 km
    design = load_design("chengdu-chongqing")
    assert len(design.sections) == 2
    assert design.length == pytest.approx(85981.0 - 83093.0, abs=1.0)


@pytest.mark.parametrize("name, realisations", [("chengdu-chongqing-crosswind", 200),
                                                ("chengdu-chongqing-crosswind-quick", 10)])
def test_crosswind_axes_and_thresholds_are_the_papers(name, realisations, monkeypatch):
    monkeypatch.delenv("PANTOWIND_CAMPAIGN_EXECUTOR", raising=False)
    campaign = load_campaign(REPO / "campaigns" / f"{name}.toml")
    axes = campaign.axes
    assert list(axes.mean_speeds) == [20.0, 30.0]
    assert list(axes.turbulence_intensities) == pytest.approx([0.09, 0.13, 0.17, 0.21, 0.25])
    assert axes.realisations == realisations
    assert len(expand_jobs(campaign)) == 10 * realisations
    a = campaign.assessment
    assert (a.stat_max_limit_N, a.stat_min_limit_N) == (450.0, 0.0)       # Sec. 5.1
    assert (a.lateral_deviation_limit_m, a.head_uplift_limit_m) == (0.45, 0.2)  # Sec. 5.3
    assert a.filter_cutoff_hz == 20.0                                      # Sec. 5: 0-20 Hz


def test_quick_jobs_are_the_first_realisations_of_the_full_campaign(monkeypatch):
    monkeypatch.delenv("PANTOWIND_CAMPAIGN_EXECUTOR", raising=False)
    full = load_campaign(REPO / "campaigns" / "chengdu-chongqing-crosswind.toml")
    quick = load_campaign(REPO / "campaigns" / "chengdu-chongqing-crosswind-quick.toml")
    assert quick.fingerprint == full.fingerprint
    full_jobs = {j.job_id: j for j in expand_jobs(full)}
    for job in expand_jobs(quick):
        assert job.realisation < 10
        assert full_jobs[job.job_id].seed == job.seed


def test_12_span_tuning_copy_has_the_presets_values():
    # the parameter study and the preview campaign (docs/case-study.md) run this copy: it must
    # differ from the validated preset only in the number of spans and sections
    import dataclasses

    from pantowind.validation import tuning_path

    full = load_design("chengdu-chongqing")
    short = load_design(tuning_path("chengdu-chongqing-12span.toml"))
    skip = {"name", "file", "sections", "overlap", "layouts"}
    for f in dataclasses.fields(full):
        if f.name not in skip:
            assert getattr(short, f.name) == getattr(full, f.name), f.name
    (section,) = short.sections
    assert section.span_lengths == (full.sections[0].span_lengths[0],) * 12
    assert section.dropper_positions == full.sections[0].dropper_positions


def test_aerodynamic_defaults_are_part_of_the_fingerprint(tmp_path):
    """A campaign without an [aerodynamics] table is fingerprinted with the resolved defaults:
    the same as the table written out with its defaults, another one when a setting differs (so
    a changed default cannot resume a store made under the old one)."""
    text = (REPO / "campaigns" / "chengdu-chongqing-crosswind-quick.toml").read_text()
    plain = load_campaign(REPO / "campaigns" / "chengdu-chongqing-crosswind-quick.toml")
    variants = {}
    for name, table in (("defaults", 'load_evaluation = "predictor"\ngauss_points = 3\n'),
                        ("iterate", 'load_evaluation = "iterate"\n')):
        path = tmp_path / f"{name}.toml"
        path.write_text(text + f"\n[aerodynamics]\n{table}")
        variants[name] = load_campaign(path).fingerprint
    assert variants["defaults"] == plain.fingerprint
    assert variants["iterate"] != plain.fingerprint
