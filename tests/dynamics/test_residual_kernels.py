"""Block-storage residual kernels (pantowind.dynamics._residual) against an independent
reference: the HHT/Newmark residual written here with scipy sparse products on the free-DOF
matrices, on random matrices and on the real benchmark-simple catenary (mass, tangent at the
static state). Tolerance: 1e-13 of the summed magnitudes of each entry's terms (rounding)."""

import numpy as np
import pytest
import scipy.sparse as sp

from pantowind.catenary import build_model, find_static_state, load_design
from pantowind.dynamics._residual import ResidualOperator, residual_increment, residual_split

RTOL = 1e-13


def _random_system(seed, n_groups=70):
    """Symmetric M = S (x) I3 (point masses, direction-diagonal) and a symmetric K whose
    entries couple any DOFs within a band (not block-aligned), on a random free set that fixes
    single DOFs, whole groups and leaves the last group incomplete (n_dof not a multiple of 3)."""
    rng = np.random.default_rng(seed)
    n_dof = 3 * n_groups - 1
    s = sp.random(n_groups, n_groups, density=0.06, random_state=rng).toarray()
    s = np.triu(s, 1) * (np.abs(np.subtract.outer(np.arange(n_groups), np.arange(n_groups))) < 6)
    s = s + s.T + np.diag(rng.uniform(1.0, 3.0, n_groups))
    mass = np.kron(s, np.eye(3))[:n_dof, :n_dof]
    k = sp.random(n_dof, n_dof, density=0.05, random_state=rng).toarray() * 1e5
    k = np.triu(k) * (np.abs(np.subtract.outer(np.arange(n_dof), np.arange(n_dof))) < 14)
    k = k + np.triu(k, 1).T - np.diag(rng.uniform(0.0, 2e5, n_dof))
    keep = rng.random(n_dof) > 0.08
    keep[3 * 10 : 3 * 11] = False  # a whole point fixed
    keep[3 * 20 + 1 : 3 * 20 + 3] = False  # y and z fixed, x free
    free = np.flatnonzero(keep)
    m_free = sp.csr_matrix(mass[np.ix_(free, free)])
    k_free = sp.csr_matrix(k[np.ix_(free, free)])
    return m_free, k_free, free, n_dof


@pytest.fixture(scope="module")
def simple_model():
    model = build_model(load_design("benchmark-simple"))
    state = find_static_state(model)
    free = np.asarray(model.free_dofs)
    m_free = sp.csr_matrix(model.mass)[free][:, free]
    k_free = sp.csr_matrix(model.tangent_stiffness(state.q))[free][:, free]
    return m_free, k_free, free, model.n_dof


def _inputs(rng, n, n_dof):
    delta = rng.standard_normal(n) * 1e-4
    a_hat = rng.standard_normal(n) * 10.0
    v_hat = rng.standard_normal(n)
    g_prev = rng.standard_normal(n) * 100.0
    f_int = rng.standard_normal(n_dof) * 1e3
    f_ext = rng.standard_normal(n_dof) * 1e3
    return delta, a_hat, v_hat, g_prev, f_int, f_ext


# step constants of HHT with h = 1 ms, alpha = -0.05 (like simulate)
ALPHA = -0.05
OPA = 1.0 + ALPHA
BETA = 0.25 * (1.0 - ALPHA) ** 2
GAMMA = 0.5 - ALPHA
A0 = 1.0 / (BETA * 1e-6)
A1 = GAMMA / (BETA * 1e-3)


def _reference_split(m, k, free, delta, a_hat, v_hat, g_prev, f_int, f_ext, ra, rb):
    a = A0 * delta + a_hat
    v = A1 * delta + v_hat
    damping = ra * m + rb * k
    r = m @ a + OPA * (damping @ v + f_int[free] - f_ext[free]) - ALPHA * g_prev
    size = (abs(m) @ np.abs(a) + OPA * (abs(damping) @ np.abs(v) + np.abs(f_int[free])
            + np.abs(f_ext[free])) + abs(ALPHA) * np.abs(g_prev))
    return r, size


def _check_split(m, k, free, n_dof, seed, ra=0.0125, rb=1e-4):
    rng = np.random.default_rng(seed)
    delta, a_hat, v_hat, g_prev, f_int, f_ext = _inputs(rng, free.size, n_dof)
    op = ResidualOperator(m, k, free)
    out = np.full(free.size, np.nan)
    rmax = residual_split(*op.split_arrays, delta, a_hat, v_hat, A0, A1, ra, rb, OPA, ALPHA,
                          f_int, f_ext, g_prev, out)
    ref, size = _reference_split(m, k, free, delta, a_hat, v_hat, g_prev, f_int, f_ext, ra, rb)
    assert np.all(np.abs(out - ref) <= RTOL * size)
    assert rmax == np.max(np.abs(out))
    # a second call on the same operator (scratch reused) gives the same
    out2 = np.zeros(free.size)
    rmax2 = residual_split(*op.split_arrays, delta, a_hat, v_hat, A0, A1, ra, rb, OPA, ALPHA,
                           f_int, f_ext, g_prev, out2)
    assert rmax2 == rmax and np.array_equal(out2, out)


def _check_increment(m, k, free, n_dof, seed):
    rng = np.random.default_rng(seed)
    n = free.size
    corr = rng.standard_normal(n) * 1e-4
    r = rng.standard_normal(n) * 10.0
    f_int, f_int_old, f_ext, f_ext_old = (rng.standard_normal(n_dof) * 1e3 for _ in range(4))
    c_m, scale = 4.0 / (1e-3) ** 2, 0.93
    df = f_int[free] - f_int_old[free] - f_ext[free] + f_ext_old[free]
    ref = scale * (r + c_m * (m @ corr)) + OPA * df
    size = scale * (np.abs(r) + c_m * (abs(m) @ np.abs(corr))) + OPA * (
        np.abs(f_int[free]) + np.abs(f_int_old[free]) + np.abs(f_ext[free])
        + np.abs(f_ext_old[free]))
    op = ResidualOperator(m, k, free)
    rmax = residual_increment(*op.increment_arrays, corr, c_m, scale, OPA, f_int, f_int_old,
                              f_ext, f_ext_old, r)
    assert np.all(np.abs(r - ref) <= RTOL * size)
    assert rmax == np.max(np.abs(r))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_split_random(seed):
    m, k, free, n_dof = _random_system(seed)
    _check_split(m, k, free, n_dof, seed)


def test_split_without_stiffness_damping():
    m, k, free, n_dof = _random_system(5)
    _check_split(m, k, free, n_dof, 5, ra=0.3, rb=0.0)


@pytest.mark.parametrize("seed", [0, 3])
def test_increment_random(seed):
    m, k, free, n_dof = _random_system(seed)
    _check_increment(m, k, free, n_dof, seed)


def test_split_and_increment_benchmark_simple(simple_model):
    m, k, free, n_dof = simple_model
    _check_split(m, k, free, n_dof, 11)
    _check_increment(m, k, free, n_dof, 12)


def test_storage_is_smaller_than_csr(simple_model):
    m, k, free, _n_dof = simple_model
    op = ResidualOperator(m, k, free)
    csr_bytes = (m.data.nbytes + k.data.nbytes + 4 * (m.nnz + k.nnz + 2 * free.size))
    assert op.nbytes < 0.5 * csr_bytes


def test_non_finite_inputs_give_inf():
    m, k, free, n_dof = _random_system(7)
    op = ResidualOperator(m, k, free)
    rng = np.random.default_rng(7)
    base = _inputs(rng, free.size, n_dof)
    out = np.zeros(free.size)
    for which, pos, value in [(4, free[17], np.nan), (0, 30, np.inf), (2, 3, np.nan),
                              (3, free.size - 1, -np.inf), (5, free[-1], np.inf)]:
        args = [x.copy() for x in base]
        args[which][pos] = value
        delta, a_hat, v_hat, g_prev, f_int, f_ext = args
        rmax = residual_split(*op.split_arrays, delta, a_hat, v_hat, A0, A1, 0.0125, 1e-4, OPA,
                              ALPHA, f_int, f_ext, g_prev, out)
        assert rmax == np.inf
    # overflow of finite inputs
    delta, a_hat, v_hat, g_prev, f_int, f_ext = [x.copy() for x in base]
    a_hat[5] = 1e308
    assert residual_split(*op.split_arrays, delta, a_hat, v_hat, A0, A1, 0.0125, 1e-4, OPA,
                          ALPHA, f_int, f_ext, g_prev, out) == np.inf
    # a NaN force on a fixed DOF is never read (as in the CSR kernel)
    fixed = np.setdiff1d(np.arange(n_dof), free)
    delta, a_hat, v_hat, g_prev, f_int, f_ext = [x.copy() for x in base]
    f_int[fixed] = np.nan
    rmax = residual_split(*op.split_arrays, delta, a_hat, v_hat, A0, A1, 0.0125, 1e-4, OPA, ALPHA,
                          f_int, f_ext, g_prev, out)
    ref, size = _reference_split(m, k, free, delta, a_hat, v_hat, g_prev, f_int, f_ext, 0.0125,
                                 1e-4)
    assert np.isfinite(rmax) and np.all(np.abs(out - ref) <= RTOL * size)
    # increment
    corr = rng.standard_normal(free.size)
    r = rng.standard_normal(free.size)
    f4 = [rng.standard_normal(n_dof) for _ in range(4)]
    corr[9] = np.nan
    assert residual_increment(*op.increment_arrays, corr, 10.0, 0.9, OPA, *f4, r) == np.inf
    corr[9] = 0.0
    f4[1][free[4]] = np.inf
    assert residual_increment(*op.increment_arrays, corr, 10.0, 0.9, OPA, *f4, r) == np.inf


def test_no_free_dofs():
    op = ResidualOperator(sp.csr_matrix((0, 0)), sp.csr_matrix((0, 0)), np.zeros(0, int))
    e = np.zeros(0)
    f = np.ones(6)
    assert residual_split(*op.split_arrays, e, e, e, A0, A1, 0.1, 0.1, OPA, ALPHA, f, f, e,
                          e.copy()) == 0.0
    assert residual_increment(*op.increment_arrays, e, 1.0, 1.0, OPA, f, f, f, f, e.copy()) == 0.0


def test_rejects_matrices_it_cannot_store():
    m, k, free, _n_dof = _random_system(9)
    k_lil = k.tolil()
    i, j = 4, 5 if k_lil[4, 5] != 0 else 6
    k_lil[i, j] = k_lil[i, j] + 1.0
    with pytest.raises(ValueError, match="k0_free is not symmetric"):
        ResidualOperator(m, k_lil.tocsr(), free)
    # different x and y mass in a point block
    d = m.toarray()
    g = free[0] // 3
    slots = [i for i, f in enumerate(free) if f // 3 == g]
    d[slots[0], slots[0]] *= 1.5
    with pytest.raises(ValueError, match="x, y, z"):
        ResidualOperator(sp.csr_matrix(d), k, free)
    # a mass entry coupling x of one point with y of another
    d = m.toarray()
    i = int(np.flatnonzero(free % 3 == 0)[3])
    j = int(np.flatnonzero(free % 3 == 1)[4])
    d[i, j] = d[j, i] = 0.1
    with pytest.raises(ValueError, match="directions"):
        ResidualOperator(sp.csr_matrix(d), k, free)
    # an entry missing in one direction of a block (it would be taken as m, not 0)
    d = m.toarray()
    full_groups = [g for g in range(free.max() // 3) if np.all(np.isin(3 * g + np.arange(3), free))]
    g = full_groups[2]
    s = np.searchsorted(free, 3 * g)
    d[s + 1, s + 1] = 0.0
    with pytest.raises(ValueError, match="x, y, z"):
        ResidualOperator(sp.csr_matrix(d), k, free)
    with pytest.raises(ValueError, match="shape"):
        ResidualOperator(m[:-1, :-1], k, free)
