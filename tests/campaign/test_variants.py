"""Model variants as a campaign axis ([variants.NAME.TABLE]): ids, seeds, fingerprints, validation,
prepare once per distinct physics, and bitwise equality of a variant that changes nothing."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from pantowind.campaign import (
    expand_jobs,
    job_seed,
    load_campaign,
    open_store,
    run_campaign,
)
from pantowind.campaign._canonical import content_hash
from pantowind.cli import main

from .toy import ToyExecutor

SERIES = ("time", "contact_force", "head_z", "upper_frame_z", "lower_frame_z", "contact_y",
          "support_uplift")

VARIANTS = """
[variants.stiff.model]
natural_frequency_hz = 2.1

[variants.same.simulation]
time_step = 0.002
"""


def _with(path, extra):
    out = path.with_name(path.stem + "-v.toml")
    out.write_text(path.read_text() + extra)
    return out


def test_no_variant_file_keeps_ids_and_fingerprint(write_campaign):
    """The fingerprint is the hash of the five documented entries; each job id the hash of the
    fingerprint, U, I, realisation and seed (written out here, independently of the code)."""
    c = load_campaign(write_campaign())
    content = {
        "package_version": c.package_version,
        "executor": c.executor_spec,
        "base_seed": c.axes.base_seed,
        "common_random_numbers": c.axes.common_random_numbers,
        "physics": c.resolved,
    }
    assert c.fingerprint == content_hash(content)
    jobs = expand_jobs(c)
    assert len(jobs) == 2 * 2 * 2 and {j.variant for j in jobs} == {"default"}
    for j in jobs:
        expected = content_hash({"fingerprint": c.fingerprint, "wind_speed_mps": j.wind_speed_mps,
                                 "turbulence_intensity": j.turbulence_intensity,
                                 "realisation": j.realisation, "seed": j.seed}, length=16)
        assert j.job_id == expected


def test_adding_variants_keeps_every_job_and_the_fingerprint(write_campaign):
    base_path = write_campaign()
    base = load_campaign(base_path)
    more = load_campaign(_with(base_path, VARIANTS))
    assert more.fingerprint == base.fingerprint
    assert more.variant_names == ("default", "stiff", "same")
    old = {j.job_id: j for j in expand_jobs(base)}
    new = expand_jobs(more)
    assert len(new) == 3 * len(old) and len({j.job_id for j in new}) == len(new)
    assert {j.job_id: j for j in new if j.variant == "default"} == old
    # realisation k has the same seed under every variant
    for j in new:
        assert j.seed == job_seed(more.axes, j.wind_speed_mps, j.turbulence_intensity,
                                  j.realisation)
    seeds = {}
    for j in new:
        seeds.setdefault((j.wind_speed_mps, j.turbulence_intensity, j.realisation), set()).add(
            j.seed)
    assert all(len(s) == 1 for s in seeds.values())
    # the variant's physics is the file's with its override
    assert more.variant("stiff").physics.natural_frequency_hz == 2.1
    assert more.variant("same").physics == base.physics


@pytest.mark.parametrize("extra,key", [
    ("[variants.bad.model]\nnatural_frequency_hz = -1.0\n",
     "variants.bad.model.natural_frequency_hz"),
    ("[variants.bad.model]\nno_such_key = 1\n", "variants.bad.model.no_such_key"),
    ("[variants.bad.wind]\nrealisations = 4\n", "variants.bad.wind.realisations"),
    ("[variants.bad.campaign]\nname = 'x'\n", "variants.bad.campaign"),
    ("[variants.default.model]\ndamping_ratio = 0.1\n", "variants.default"),
])
def test_bad_variant_exits_2_naming_the_key_and_writes_nothing(write_campaign, tmp_path, extra,
                                                               key):
    path = _with(write_campaign(), extra)
    out = tmp_path / "store"
    res = CliRunner().invoke(main, ["run", str(path), "--out", str(out), "--no-progress"])
    assert res.exit_code == 2, res.output
    assert f"[{key}]" in res.output
    assert not out.exists()


def test_unchanged_variant_is_bitwise_the_default_and_prepare_once_per_physics(
    write_campaign, tmp_path, monkeypatch
):
    calls = []
    original = ToyExecutor.prepare

    def counting(self, config, speeds):
        calls.append(config)
        return original(self, config, speeds)

    monkeypatch.setattr(ToyExecutor, "prepare", counting)
    path = _with(write_campaign(realisations=1), VARIANTS)
    campaign = load_campaign(path)
    summary = run_campaign(campaign, tmp_path / "store", n_jobs=1, progress=False)
    assert summary.done == summary.total == 12
    # default and "same" share one prepared state; "stiff" has its own
    assert len(calls) == 2
    assert {c.natural_frequency_hz for c in calls} == {1.3, 2.1}
    store = open_store(tmp_path / "store")
    jobs = store.jobs()
    assert list(jobs.columns[:4]) == ["job_id", "wind_speed_mps", "turbulence_intensity",
                                      "variant"]
    by = {(r.variant, r.wind_speed_mps, r.turbulence_intensity, r.realisation): r.job_id
          for r in jobs.itertuples()}
    n_differ = 0
    for (variant, u, i, r), jid in by.items():
        if variant == "default":
            continue
        a = store.load_result(by[("default", u, i, r)])
        b = store.load_result(jid)
        same = all(np.array_equal(getattr(a, k), getattr(b, k)) for k in SERIES)
        if variant == "same":
            assert same
            assert store.load_statistics(jid) == store.load_statistics(by[("default", u, i, r)])
        else:
            n_differ += not same
    assert n_differ == 4  # the stiffer oscillator responds differently at every (U, I)
    table = store.status_table()
    assert len(table) == 12 // 1 and set(table["variant"]) == {"default", "stiff", "same"}
    res = CliRunner().invoke(main, ["status", str(tmp_path / "store")])
    assert res.exit_code == 0 and "variants: default, stiff, same" in res.output


def test_real_executor_names_the_variant_key(monkeypatch, tmp_path):
    """With the dynamics executor: a bad turbulence preset and a bad coefficient set in variants
    are reported under their variant's key; the file's own tables are not blamed."""
    from .conftest import REPO

    monkeypatch.delenv("PANTOWIND_CAMPAIGN_EXECUTOR")
    text = (REPO / "campaigns" / "smoke-variants.toml").read_text()
    text += ('\n[variants.bad.wind]\nturbulence = "no-such-preset"\n'
             '[variants.bad.aerodynamics]\ncontact_wire_coefficients = "no-such-set"\n')
    path = tmp_path / "bad.toml"
    path.write_text(text)
    res = CliRunner().invoke(main, ["run", str(path), "--out", str(tmp_path / "o"),
                                    "--no-progress"])
    assert res.exit_code == 2, res.output
    assert "[variants.bad.wind.turbulence]" in res.output
    assert "[variants.bad.aerodynamics.contact_wire_coefficients]" in res.output
    assert "[wind.turbulence]" not in res.output.replace("variants.bad.wind.turbulence", "")
    assert not (tmp_path / "o").exists()


def test_run_of_one_variant_runs_its_jobs_only_then_the_rest_resumes(write_campaign, tmp_path):
    """``--variant NAME``: only that variant's jobs run (e.g. one just added to a stored
    campaign); a later run without it runs the rest, and the store ends as one full run."""
    path = _with(write_campaign(realisations=1), VARIANTS)
    out = tmp_path / "store"
    res = CliRunner().invoke(main, ["run", str(path), "--out", str(out), "--variant", "stiff",
                                    "-j", "1", "--backend", "serial", "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "4/4 done" in res.output
    jobs = open_store(out).jobs()
    done = jobs[jobs["status"] == "done"]
    assert set(done["variant"]) == {"stiff"} and len(done) == 4
    assert set(jobs[jobs["status"] != "done"]["status"]) == {"missing"}
    dry = CliRunner().invoke(main, ["run", str(path), "--out", str(out), "--dry-run"])
    assert "4 done, 0 failed, 8 pending" in dry.output
    res = CliRunner().invoke(main, ["run", str(path), "--out", str(out), "--backend", "serial",
                                    "--no-progress"])
    assert res.exit_code == 0 and "12/12 done" in res.output and "ran 8 job(s)" in res.output
    full = tmp_path / "full"
    run_campaign(load_campaign(path), full, n_jobs=1, backend="serial", progress=False)
    a, b = open_store(out), open_store(full)
    assert set(a.jobs()["status"]) == {"done"}
    assert sorted(a.jobs()["job_id"]) == sorted(b.jobs()["job_id"])
    for jid in a.jobs()["job_id"]:
        assert a.load_statistics(jid) == b.load_statistics(jid)


def test_unknown_variant_exits_2_naming_the_variants_and_writes_nothing(write_campaign, tmp_path):
    path = _with(write_campaign(realisations=1), VARIANTS)
    out = tmp_path / "store"
    for extra in ([], ["--dry-run"]):
        res = CliRunner().invoke(main, ["run", str(path), "--out", str(out), "--variant", "stif",
                                        "--no-progress", *extra])
        assert res.exit_code == 2, res.output
        assert "[--variant]" in res.output and "default, stiff, same" in res.output
        assert not out.exists()
