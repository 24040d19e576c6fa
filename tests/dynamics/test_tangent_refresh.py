"""The tangent refresh of windy runs (pantowind/dynamics/_refresh.py): its skyline factor solves
the effective matrix assembled independently with scipy from the model's public tangent."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from pantowind.aerodynamics import mean_wind_static_state
from pantowind.catenary import build_model, find_static_state, load_design
from pantowind.dynamics._refresh import TangentRefresh, available


def test_refreshed_factor_solves_the_scipy_assembled_matrix():
    model = build_model(load_design("benchmark-simple"))
    state = find_static_state(model)
    assert available(model)
    blown = mean_wind_static_state(model, state, 30.0)  # a state away from the one of the pattern
    free = np.asarray(model.free_dofs)
    h, beta, gamma, opa = 2e-3, 0.25, 0.5, 1.0
    mass = sp.csr_matrix(model.mass)[free][:, free]
    k0 = sp.csr_matrix(model.tangent_stiffness(state.q))[free][:, free]
    d_mat = (mass / (beta * h * h) + gamma / (beta * h) * (0.5 * mass + 1e-4 * k0)).tocsr()
    refresh = TangentRefresh(model, d_mat, opa)
    rng = np.random.default_rng(3)
    b = rng.standard_normal(free.size)
    for q in (state.q, blown.q):
        kt = sp.csr_matrix(model.tangent_stiffness(q))[free][:, free]
        expected = spsolve(sp.csc_matrix(d_mat + opa * kt), b)
        got = refresh.factor(q).solve(b)
        assert np.abs(got - expected).max() <= 1e-9 * np.abs(expected).max()
    # the two states' matrices differ: the refresh is not returning a stale factor
    kt0 = sp.csr_matrix(model.tangent_stiffness(state.q))[free][:, free]
    x0 = spsolve(sp.csc_matrix(d_mat + opa * kt0), b)
    assert np.abs(refresh.factor(blown.q).solve(b) - x0).max() > 1e-6 * np.abs(x0).max()
