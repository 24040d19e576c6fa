"""Fast methods against the direct Cholesky method: the same second-order statistics (covariance
matrices at several frequencies, within sampling error) and, for separable coherence with the
same noise, the same field (the two-term recursion is the Cholesky factor of that matrix)."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from pantowind.wind import LineGrid, PointSet, generate_field

from .helpers import (
    HEIGHTS,
    coefficients,
    davenport,
    length_of,
    sigma_of,
    von_karman_published,
    z_crit,
)

U, I = 20.0, 0.15
R = 200
BINS = (1, 31, 32, 60)  # frequency cells (0-based among k = 1..K); 31 | 32 straddle the
# circulant method's frequency batches (a known defect elsewhere: a stale matrix at a chunk edge)


@pytest.fixture(scope="module")
def tiny():
    grid = LineGrid(0.0, 22.0, 2.0, HEIGHTS)  # 12 x 4 = 48 points
    s_kw = dict(record_duration=25.6, time_step=0.1, max_frequency=2.5, length_scale_u=10.0,
                length_scale_v=5.0, length_scale_w=2.0, amplitudes="gaussian")
    return grid, s_kw


#: the frequency cells compared and, for the power check, the cell after each
CELLS = BINS + tuple(b + 1 for b in BINS)
_ENSEMBLES: dict = {}


def _normalised_cov(grid, settings, seed0):
    """(len(CELLS), 3, N, N) complex ensemble covariance of the coefficients of R realisations
    (seeds seed0 + r) divided by sqrt(S_i S_j) (the target spectrum times df); cached per
    (settings, seed0) for the power check."""
    key = (repr(grid.points.tobytes()), repr(settings), seed0)
    if key in _ENSEMBLES:
        return _ENSEMBLES[key]
    K = settings.n_frequencies
    acc = np.zeros((len(CELLS), 3, grid.n_points, grid.n_points), dtype=complex)
    for r in range(R):
        c, _ = coefficients(generate_field(grid, U, I, seed0 + r, settings).velocity,
                            settings.time_step)
        sel = c[..., 1:K + 1][..., list(CELLS)]  # (3, N, nb)
        acc += np.einsum("cib,cjb->bcij", sel, sel.conj())
    acc /= R
    freqs = settings.frequency_step * (np.array(CELLS) + 1)
    s_df = np.array([[von_karman_published(comp, f, U, sigma_of(comp, U, I, settings),
                                           length_of(comp, settings)) * settings.frequency_step
                      for comp in "uvw"] for f in freqs])  # (nb, 3) target S df
    _ENSEMBLES[key] = acc / s_df[:, :, None, None]
    return _ENSEMBLES[key]


def _target(grid, settings, freqs, separable):
    pts = grid.points
    out = np.empty((len(freqs), 3, grid.n_points, grid.n_points))
    for ib, f in enumerate(freqs):
        for ic, comp in enumerate("uvw"):
            out[ib, ic] = davenport(f, pts[:, None, 0] - pts[None, :, 0],
                                    pts[:, None, 2] - pts[None, :, 2], U,
                                    settings.decay_along_track(comp),
                                    settings.decay_vertical(comp), separable)
    return out


def _whitened_misfit(a, b, target):
    """sum over cells and components of R / m ||L^-1 (A - B) L^-H||_F^2, L L^H = the target
    matrix, B the target itself (m = 1) or a second independent ensemble (m = 2). With A (and B)
    the mean of R outer products c c^H of vectors c ~ CN(0, target), L^-1 c are i.i.d. standard
    complex normal: the statistic's distribution is the same for any target (``_whitened_null``)."""
    two = b is not target
    out = 0.0
    for ib in range(target.shape[0]):
        for ic in range(3):
            L = np.linalg.cholesky(target[ib, ic])
            d = a[ib, ic] - b[ib, ic]
            w = np.linalg.solve(L, np.linalg.solve(L, d.conj().T).conj().T)
            out += R / (2.0 if two else 1.0) * np.sum(np.abs(w) ** 2)
    return out


@functools.lru_cache
def _whitened_null(n_points, n_blocks, two, n_rep=200):
    """Mean and standard deviation of ``_whitened_misfit`` when the coefficients are what the
    target says (simulated with i.i.d. standard complex normal vectors, fixed seed)."""
    with threadpool_limits(1):  # small products: threads only contend on a shared machine
        return _simulate_null(n_points, n_blocks, two, n_rep)


def _simulate_null(n_points, n_blocks, two, n_rep):
    rng = np.random.default_rng(7)
    eye = np.eye(n_points)

    def block_cov():
        z = (rng.standard_normal((R, n_points)) + 1j * rng.standard_normal((R, n_points)))
        z /= np.sqrt(2.0)
        return z.T @ z.conj() / R

    t = np.empty(n_rep)
    for k in range(n_rep):
        t[k] = sum(R / (2.0 if two else 1.0)
                   * np.sum(np.abs(block_cov() - (block_cov() if two else eye)) ** 2)
                   for _ in range(n_blocks))
    return t.mean(), t.std(ddof=1)


def covariance_problems(a, b, target, n_tests_alpha=1e-3):
    """What shows that the ensemble covariance ``a`` (normalised, complex, (nb, 3, N, N)) does
    not have the covariance of ``b`` (the target, or a second ensemble): entry by entry, Re a_ij
    has variance (1 + g^2) / (2R) about g (exact for circular Gaussian coefficients; twice that
    for a difference of two ensembles), Bonferroni over all entries; and all together, the
    whitened misfit ``_whitened_misfit`` above its null mean + 6 null standard deviations."""
    problems = []
    two = b is not target
    n = target.shape[-1]
    iu = np.triu_indices(n, 0)
    z = z_crit(n_tests_alpha / (target.shape[0] * 3 * iu[0].size))
    var = (1 + target**2) / (2 * R) * (2.0 if two else 1.0)
    worst = np.abs(((a.real - b.real) / np.sqrt(var))[..., iu[0], iu[1]]).max()
    if worst >= z:
        problems.append(f"entry |z| {worst:.2f} >= {z:.2f}")
    mean, sd = _whitened_null(n, target.shape[0] * 3, two)
    with threadpool_limits(1):
        t = _whitened_misfit(a, b, target)
    if t > mean + 6 * sd:
        problems.append(f"whitened misfit {t:.0f} > {mean:.0f} + 6 x {sd:.0f}")
    return problems


@pytest.mark.parametrize("coherence,fast", [("separable", "markov"), ("davenport", "circulant")])
def test_fast_and_direct_same_covariance(tiny, coherence, fast):
    """The covariance matrices of the coefficients (``covariance_problems``) of the fast method
    and of the direct Cholesky method agree with each other and with the target, at every
    compared frequency and component."""
    grid, kw = tiny
    base = dataclasses.replace(generate_settings(kw), coherence=coherence)
    nb = len(BINS)
    cf = _normalised_cov(grid, dataclasses.replace(base, method=fast), 10_000)[:nb]
    cd = _normalised_cov(grid, dataclasses.replace(base, method="direct"), 20_000)[:nb]
    freqs = base.frequency_step * (np.array(BINS) + 1)
    target = _target(grid, base, freqs, coherence == "separable")
    for a, b, name in ((cf, cd, "fast-direct"), (cf, target, "fast-target"),
                       (cd, target, "direct-target")):
        assert covariance_problems(a, b, target) == [], name


def test_covariance_check_has_power(tiny):
    """``covariance_problems`` refuses Davenport-target comparisons fed with separable coherence
    and with the matrices of the neighbouring frequency cell (k + 1 in place of k): whitened
    misfits about 92600 and 43400 against a refusal threshold of about 29400 (null mean 27650,
    sd 290). The neighbour's refusal comes from cell 1, where k + 1 doubles the frequency: at
    cells 31, 32 and 60 the expected excess R ||L^-1 (G_k+1 - G_k) L^-H||^2 is 1-5 per component,
    below what R = 200 realisations can resolve (a stale matrix at one batch edge alone passes)."""
    grid, kw = tiny
    nb = len(BINS)
    dav = dataclasses.replace(generate_settings(kw), coherence="davenport", method="direct")
    sep = dataclasses.replace(dav, coherence="separable")
    freqs = dav.frequency_step * (np.array(BINS) + 1)
    target = _target(grid, dav, freqs, separable=False)
    separable = _normalised_cov(grid, sep, 20_000)[:nb]
    neighbour = _normalised_cov(grid, dav, 20_000)[nb:]
    right = _normalised_cov(grid, dav, 20_000)[:nb]
    assert covariance_problems(right, target, target) == []
    assert covariance_problems(separable, target, target) != []
    assert covariance_problems(neighbour, target, target) != []


def generate_settings(kw):
    from pantowind.wind import WindSettings

    return WindSettings(**kw)


def test_markov_equals_direct_cholesky_for_same_noise(tiny):
    """Same seed, separable coherence: the recursion reproduces the Cholesky factor of the full
    coherence matrix built by the direct method, so the fields agree to float32 rounding."""
    grid, kw = tiny
    s = generate_settings(kw)
    fm = generate_field(grid, U, I, 7, dataclasses.replace(s, method="markov"))
    fd = generate_field(grid, U, I, 7, dataclasses.replace(s, method="direct"))
    scale = np.abs(fd.velocity).max()
    assert np.abs(fm.velocity - fd.velocity).max() < 2e-6 * scale


def test_markov_equals_direct_across_noise_blocks():
    """The recursion carries its state across the 64-position noise blocks: on a 70-position line
    the markov field equals the direct Cholesky field (same noise) on both sides of x index 64."""
    grid = LineGrid(0.0, 138.0, 2.0, HEIGHTS)  # 70 x 4
    s = generate_settings(dict(record_duration=12.8, time_step=0.1, max_frequency=2.5,
                               length_scale_u=10.0, length_scale_v=5.0, length_scale_w=2.0))
    fm = generate_field(grid, U, I, 11, dataclasses.replace(s, method="markov"))
    fd = generate_field(grid, U, I, 11, dataclasses.replace(s, method="direct"))
    assert np.abs(fm.velocity - fd.velocity).max() < 2e-6 * np.abs(fd.velocity).max()


def test_direct_on_point_set_matches_line_grid_statistics(tiny):
    """A PointSet goes through the direct method; its single-point variance equals the line grid's
    target (same spectra): ensemble mean square within its exact Gaussian sampling error."""
    grid, kw = tiny
    s = generate_settings(kw)
    pts = PointSet([[0.0, 0.0, 5.3], [3.0, 0.0, 5.3], [3.0, 0.0, 6.9]])
    ms = np.array([np.mean(generate_field(pts, U, I, 300 + r, s).velocity[0].astype(float) ** 2,
                           axis=-1) for r in range(100)])
    ref = np.array([np.mean(generate_field(grid, U, I, 900 + r, s).layer("contact_wire")[0, 0]
                            .astype(float) ** 2) for r in range(100)])
    diff = ms.mean(axis=0) - ref.mean()
    sd = np.sqrt(ms.var(axis=0, ddof=1) / 100 + ref.var(ddof=1) / 100)
    assert np.all(np.abs(diff) < z_crit(1e-3 / 3) * sd)
