"""The local Newton phase (pantowind/dynamics/_local.py) against global iterations and against the
step residual recomputed from scratch with the model's public functions."""

from __future__ import annotations

import dataclasses
import types

import numpy as np
import pytest
import scipy.sparse as sp

from pantowind.aerodynamics import AerodynamicSettings, WindLoads
from pantowind.catenary import (
    build_model,
    find_static_state,
    load_design,
    single_wire_model,
    solve_static,
)
from pantowind.dynamics import Pantograph, SimulationSettings, load_pantograph, simulate
from pantowind.errors import SimulationError
from pantowind.wind import LineGrid, WindSettings, generate_field

SPEED = 320.0 / 3.6
TOL = 0.05


@pytest.fixture(scope="module")
def simple():
    model = build_model(load_design("benchmark-simple"))
    return find_static_state(model)


def _settings(**kw):
    base = dict(time_step=1e-3, start_x=60.0, end_x=150.0, residual_tolerance=TOL,
                evaluation_window=(100.0, 150.0))
    base.update(kw)
    return SimulationSettings(**base)


def _pantograph():
    p = load_pantograph("benchmark-3mass")
    return dataclasses.replace(p, static_uplift=169.33) if dataclasses.is_dataclass(p) else p


@pytest.fixture(scope="module")
def both_runs(simple):
    snapshots = []

    def keep(view):
        if view.step % 10 == 0 and view.step > 0:
            snapshots.append((view.time, view.q.copy(), view.v.copy(), view.a.copy()))

    local = simulate(simple, [_pantograph()], SPEED, _settings(), observer=keep)
    glob = simulate(simple, [_pantograph()], SPEED, _settings(local_newton=False))
    return local, glob, snapshots


def test_local_phase_is_used_and_matches_global_iterations(both_runs):
    local, glob, _ = both_runs
    s = local.solver
    assert s["local_iterations_total"] > 0.3 * s["newton_iterations_total"]
    assert glob.solver["local_iterations_total"] == 0
    assert local.dropper_slack_fraction.max() > 0  # slack droppers inside the window
    # two solutions that each meet the residual tolerance: the contact force (N) agrees to it
    assert np.abs(local.contact_force - glob.contact_force).max() < TOL
    assert np.abs(local.support_uplift - glob.support_uplift).max() < 1e-6  # m
    np.testing.assert_array_equal(local.dropper_slack_fraction > 0,
                                  glob.dropper_slack_fraction > 0)


def _worst_scratch_residual(state, run, snapshots, loads=None) -> float:
    """max over the snapshots and the free DOFs of the Newmark residual
    M a + C v + f_int(q) - f_grav (- f_wind(t, q, v)) from the model's (and the loads') public
    functions; the DOFs of the contact-wire elements under the pantograph (where the penalty force
    enters) are left out."""
    model = state.model
    free = model.free_dofs
    mass = sp.csr_matrix(model.mass)
    k0 = sp.csr_matrix(model.tangent_stiffness(state.q))
    damping = model.rayleigh_alpha * mass + model.rayleigh_beta * k0
    f_grav = np.asarray(model.gravity_force) + np.asarray(model.constant_force)
    d = model.contact_wires[0].element_dofs
    x_start = run.attrs["start_x"]
    assert len(snapshots) > 50
    worst = 0.0
    for t, q, v, a in snapshots:
        r = mass @ a + damping @ v + model.internal_force(q) - f_grav
        if loads is not None:
            r -= loads.force(t, q, v)
        near = np.flatnonzero(np.abs(q[d[:, 0]] - (x_start + SPEED * t)) < 3.0)
        skip = np.zeros(model.n_dof, dtype=bool)
        skip[d[near].ravel()] = True
        worst = max(worst, np.abs(r[free[~skip[free]]]).max())
    return worst


def test_every_step_meets_the_tolerance_recomputed_from_scratch(simple, both_runs):
    """The step residual at every 10th accepted step of the local-phase run, recomputed from
    scratch (``_worst_scratch_residual``)."""
    local, _, snapshots = both_runs
    assert _worst_scratch_residual(simple, local, snapshots) <= TOL * (1 + 1e-6)


def test_restricted_wind_loads_add_up_to_the_full_loads(simple):
    model = simple.model
    loads = WindLoads(model, None, 25.0, AerodynamicSettings())
    rng = np.random.default_rng(3)
    q = simple.q
    qdot = 0.05 * rng.standard_normal(model.n_dof)
    full = loads.force(0.3, q, qdot)
    n_b = model.beam_dofs.shape[0]
    n_d = model.n_droppers
    beams = rng.permutation(n_b)
    drops = rng.permutation(n_d)
    parts = np.zeros(model.n_dof)
    for b, dd in ((beams[: n_b // 3], drops[: n_d // 2]), (beams[n_b // 3:], drops[n_d // 2:])):
        parts += loads.restrict(b, dd).force(0.3, q, qdot)
    assert np.abs(full).max() > 1.0
    np.testing.assert_allclose(parts, full, rtol=0, atol=1e-12 * np.abs(full).max())


def test_windy_run_local_equals_global():
    model = single_wire_model(40.0, 20e3, 1.35, EA=1.4e7, EI=195.0, diameter=0.012,
                              n_elements=20, ends="balance_weight", gravity=True, height=5.3)
    state = types.SimpleNamespace(model=model, q=solve_static(model))
    grid = LineGrid(-5.0, 45.0, 1.0, (7.0, 6.2, 5.3, 5.3))
    field = generate_field(grid, 20.0, 0.15, 4, dataclasses.replace(WindSettings(), duration=2.0))
    pant = Pantograph("p", (7.0, 6.0, 5.0), (9000.0, 14000.0, 50.0), (0.0, 0.0, 40.0),
                      static_uplift=100.0, working_width=1.0)
    settings = SimulationSettings(time_step=2e-3, start_x=8.0, end_x=20.0,
                                  evaluation_window=(10.0, 20.0), residual_tolerance=1e-3)
    runs = [simulate(state, [pant], 30.0, dataclasses.replace(settings, local_newton=ln),
                     loads=WindLoads(model, field, 20.0, AerodynamicSettings()))
            for ln in (True, False)]
    assert runs[0].solver["local_iterations_total"] > 0
    assert np.abs(runs[0].contact_force - runs[1].contact_force).max() < 1e-3
    assert np.abs(runs[0].contact_y - runs[1].contact_y).max() < 1e-7


_GUSTY: dict = {}


def _gusty_runs(simple, evaluation):
    """benchmark-simple under a 30 m/s, 25 % gust field: local phase with hot cells and tangent
    refreshes against all-global iterations, and snapshots of the local run; the wind loads
    evaluated at every Newton iterate or once per step at the predicted state."""
    from pantowind.aerodynamics import mean_wind_static_state

    if evaluation in _GUSTY:
        return _GUSTY[evaluation]
    model = simple.model
    blown = mean_wind_static_state(model, simple, 30.0)
    grid = LineGrid.for_catenary(model, spacing=WindSettings().grid_spacing)
    field = generate_field(grid, 30.0, 0.25, 7, dataclasses.replace(WindSettings(), duration=1.2))
    loads = WindLoads(model, field, 30.0, AerodynamicSettings(load_evaluation=evaluation))
    settings = _settings(time_step=2e-3, end_x=160.0)
    snapshots = []

    def keep(view):
        if view.step % 10 == 0 and view.step > 0:
            snapshots.append((view.time, view.q.copy(), view.v.copy(), view.a.copy()))

    local = simulate(blown, [_pantograph()], SPEED, settings, loads=loads, observer=keep)
    glob = simulate(blown, [_pantograph()], SPEED,
                    dataclasses.replace(settings, local_newton=False), loads=loads)
    _GUSTY[evaluation] = (blown, loads, local, glob, snapshots)
    return _GUSTY[evaluation]


@pytest.mark.parametrize("evaluation", ["iterate", "predictor"])
def test_gusty_run_with_refreshes_and_hot_cells_matches_global_iterations(simple, evaluation):
    _, _, local, glob, _ = _gusty_runs(simple, evaluation)
    s = local.solver
    assert s["tangent_refreshes"] > 0 and s["hot_cell_iterations"] > 0
    assert glob.solver["tangent_refreshes"] == 0 and glob.solver["local_iterations_total"] == 0
    assert np.abs(local.contact_force - glob.contact_force).max() < TOL
    assert np.abs(local.contact_y - glob.contact_y).max() < 1e-6  # m


def test_gusty_steps_meet_the_tolerance_recomputed_from_scratch(simple):
    """As above with the wind loads (f_wind(t, q, v) of the loads' public ``force``), at every
    10th accepted step of the local run (loads at every iterate: with loads held at the predicted
    state the step's residual is another)."""
    blown, loads, local, _, snapshots = _gusty_runs(simple, "iterate")
    assert _worst_scratch_residual(blown, local, snapshots, loads) <= TOL * (1 + 1e-6)


def test_tangent_refresh_off_keeps_the_constant_matrix(simple):
    """``tangent_refresh = false``: the gusty run (loads held at the predicted state) never
    refactorises, still iterates locally, and agrees with all-global iterations within the
    tolerance."""
    blown, loads, local, glob, _ = _gusty_runs(simple, "predictor")
    settings = _settings(time_step=2e-3, end_x=160.0, tangent_refresh=False)
    const = simulate(blown, [_pantograph()], SPEED, settings, loads=loads)
    s = const.solver
    assert s["tangent_refreshes"] == 0 and s["local_iterations_total"] > 0
    assert s["newton_iterations_mean"] > local.solver["newton_iterations_mean"]
    assert np.abs(const.contact_force - glob.contact_force).max() < TOL


def test_diverging_local_phase_hands_the_step_to_global_corrections(simple, monkeypatch):
    """The local divergence guard (``LOCAL_GROWTH``): with every window correction over-relaxed
    2.5-fold (``S_WW`` solves of the local phase scaled, so local iterations diverge, as the
    constant ``S_WW`` does under strong gusts where it misses the current tangent), the steps
    leave the local phase and converge with global corrections; the run then agrees with
    all-global iterations within the tolerance. Without the guard the same run needs
    refactorisations or fails."""
    from pantowind.dynamics import _local, _newton

    blown, loads, _, glob, _ = _gusty_runs(simple, "predictor")

    class OverRelaxed(_local.SkylineCholesky):
        def solve(self, b):
            return 2.5 * super().solve(b)

    monkeypatch.setattr(_local, "SkylineCholesky", OverRelaxed)
    settings = _settings(time_step=2e-3, end_x=160.0)
    guarded = simulate(blown, [_pantograph()], SPEED, settings, loads=loads)
    s = guarded.solver
    assert s["local_phase_abandoned"] > 0 and s["local_iterations_total"] > 0
    assert np.abs(guarded.contact_force - glob.contact_force).max() < TOL
    assert np.abs(guarded.contact_y - glob.contact_y).max() < 1e-6  # m

    monkeypatch.setattr(_newton, "LOCAL_GROWTH", np.inf)
    try:
        unguarded = simulate(blown, [_pantograph()], SPEED, settings, loads=loads)
    except SimulationError as exc:
        assert "did not converge" in str(exc)
    else:
        assert unguarded.solver["local_phase_abandoned"] == 0
        assert unguarded.solver["refactorisations"] > 0
