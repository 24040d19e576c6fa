"""Time integration of the pantograph-catenary system: :func:`simulate`.

Equations (free DOFs of the catenary ``q``, pantograph mass displacements ``u``)::

    M q'' + C q' + f_int(q) = f_gravity + f_constant + f_contact(q, u) + f_aero(t, q, q')
    Mp u'' + Cp u' + Kp u   = F0 e_last + (F_air(W) - Fc) e_head

with Rayleigh damping ``C = alpha M + beta K0`` (``K0`` the tangent at the static state) and penalty
contact ``Fc = kc max(0, z_head - z_cw)`` (the paper's Eq. 10; exactly zero when the gap opens).

Integrator: Newmark average acceleration (``integrator = "newmark"``) or HHT-alpha (``"hht"``,
``-1/3 <= hht_alpha <= 0``, beta = (1 - alpha)^2 / 4, gamma = 1/2 - alpha), which damps spurious
high frequencies. Each step is solved by a **modified Newton** iteration: the effective matrix
``S = M / (beta h^2) + (1 + alpha) (gamma / (beta h) C + K0)`` of the catenary is factorised once by
banded Cholesky (LAPACK ``dpbtrf``), the residual uses the exact nonlinear internal forces (ANCF
wires, droppers that go slack), the contact forces and the external loads at the current iterate.
The pantographs are solved with their own small effective matrices (their head carries ``kc`` while
in contact); catenary and pantographs are coupled through the residual (block Jacobi), which
converges because ``kc`` is small against the mass terms ``m / (beta h^2)``.

A step has converged when the max-norm of the residual of every free DOF (catenary and pantograph)
is at most ``residual_tolerance`` [N]. If ``max_iterations`` are not enough (or the residual grows),
the effective matrix is refactorised with the tangent at the current iterate and the step goes on;
if that fails too, :class:`SimulationError` is raised. Non-finite values raise it at once.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lapack

from ..errors import ConfigError, SimulationError
from . import _kernels as kern
from . import _refresh, _residual
from ._local import LocalPhase, supports_local_phase
from ._step import newmark_predict, newmark_update, newmark_velocity
from .pantograph import Pantograph
from .result import RunResult

# Windy runs: the effective matrix is refactorised with the current tangent (_refresh.py) after a
# step that needed two or more global corrections, at most every REFRESH_MIN_STEPS steps, and at
# least every REFRESH_MAX_STEPS (measured: docs/dynamics.md, "Windy runs").
REFRESH_MIN_STEPS = 8
REFRESH_MAX_STEPS = 50
__all__ = ["SimulationSettings", "ExternalLoads", "StepView", "simulate", "static_contact_state"]


@dataclass
class SimulationSettings:
    """Options of one simulation (SI units).

    time_step : s. integrator : ``"newmark"`` (average acceleration) or ``"hht"``.
    hht_alpha : HHT parameter in [-1/3, 0] (only for ``"hht"``).
    residual_tolerance : N, max-norm of the step residual at convergence.
    max_iterations : modified-Newton iterations before refactorising (and then failing).
    contact_stiffness : kc [N/m] of the penalty contact.
    rayleigh_alpha, rayleigh_beta : [1/s], [s]; None takes the catenary model's values.
    pantograph_spacing : m between consecutive pantographs (the first one leads).
    start_x : m, position of the *last* pantograph at t = 0 (None: middle of the first span).
    end_x : m, the run ends when the *leading* pantograph reaches it (None: middle of the last
        span).
    record_interval : s between recorded samples, a multiple of time_step (None: every step).
    evaluation_window : (x0, x1) m, or None to leave out ``evaluation_margin_spans`` spans at
        each end of the modelled stretch.
    exact_contact_jacobian : add the contact stiffness and remove the stiffness of slack droppers
        in the Newton matrix by a low-rank (Woodbury) update each step (see ``_contact_coupling``);
        False leaves the constant matrix alone (block-Jacobi coupling, more iterations).
    """

    time_step: float = 2.0e-3
    integrator: str = "newmark"
    hht_alpha: float = -0.05
    residual_tolerance: float = 5.0e-2
    max_iterations: int = 30
    contact_stiffness: float = 50.0e3
    rayleigh_alpha: float | None = None
    rayleigh_beta: float | None = None
    pantograph_spacing: float = 200.0
    start_x: float | None = None
    end_x: float | None = None
    record_interval: float | None = None
    evaluation_window: tuple[float, float] | None = None
    evaluation_margin_spans: float = 2.0
    allow_uplift_law_at_other_speed: bool = False
    exact_contact_jacobian: bool = False
    tangent_update_interval: int = 0
    extrapolate_predictor: bool = True
    linear_solver: str = "auto"

    def check(self) -> None:
        """Raise ConfigError for values no run can use."""
        problems = []
        if not (self.time_step > 0 and math.isfinite(self.time_step)):
            problems.append(("time_step", f"expected a positive time step, got {self.time_step!r}"))
        if self.linear_solver not in ("auto", "band", "skyline"):
            problems.append(("linear_solver", "expected 'auto', 'band' or 'skyline'"))
        if self.integrator not in ("newmark", "hht"):
            problems.append(("integrator", f"expected 'newmark' or 'hht', got {self.integrator!r}"))
        if self.integrator == "hht" and not (-1.0 / 3.0 <= self.hht_alpha <= 0.0):
            problems.append(("hht_alpha", f"expected -1/3 <= hht_alpha <= 0, got {self.hht_alpha}"))
        if not self.residual_tolerance > 0:
            problems.append(("residual_tolerance", "expected a positive tolerance [N]"))
        if not self.contact_stiffness > 0:
            problems.append(("contact_stiffness", "expected a positive kc [N/m]"))
        if problems:
            from ..errors import Problem

            raise ConfigError([Problem("", "simulation." + k, m) for k, m in problems])


class ExternalLoads(Protocol):
    """What :func:`simulate` asks of an external-load provider (e.g. the wind loads)."""

    def add_force(self, t: float, q: np.ndarray, qdot: np.ndarray, f: np.ndarray) -> None:
        """Add nodal forces [N] at time ``t`` for state ``q, qdot`` (n_dof,) into ``f`` (n_dof,)."""

    def pantograph_wind(self, t: float, x: np.ndarray) -> np.ndarray:
        """Crosswind speed W [m/s] at the pantographs at positions ``x`` (n_p,) -> (n_p,)."""

    # optional: ``evaluation = "predictor"`` asks for one add_force per time step, at t_{n+1} and
    # the step's predicted (q, qdot), held during the Newton iterations; otherwise ("iterate")
    # add_force is called at every Newton iterate.


@dataclass
class StepView:
    """State handed to an ``observer`` after every accepted step (arrays are live: copy them)."""

    step: int
    time: float
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    pantograph_u: np.ndarray
    pantograph_v: np.ndarray
    contact_force: np.ndarray
    f_ext: np.ndarray
    iterations: int


# ---------------------------------------------------------------------------------------- helpers
def _csr_to_upper_band(a: sp.csr_matrix) -> np.ndarray:
    """Upper band storage (kd + 1, n) of a symmetric matrix (LAPACK 'U' layout)."""
    coo = sp.triu(a).tocoo()
    kd = int(np.max(coo.col - coo.row)) if coo.nnz else 0
    ab = np.zeros((kd + 1, a.shape[0]))
    ab[kd + coo.row - coo.col, coo.col] = coo.data
    return ab


class BandCholesky:
    """Factorised symmetric positive definite matrix in band storage (LAPACK dpbtrf/dpbtrs)."""

    def __init__(self, a: sp.spmatrix):
        ab = _csr_to_upper_band(sp.csr_matrix(a))
        self.bandwidth = ab.shape[0] - 1
        self.factor, info = lapack.dpbtrf(np.asfortranarray(ab), lower=0, overwrite_ab=1)
        if info != 0:
            raise SimulationError(
                f"effective matrix is not positive definite (dpbtrf info={info}); check the "
                "catenary's supports and the time step"
            )

    def solve(self, b: np.ndarray) -> np.ndarray:
        x, info = lapack.dpbtrs(self.factor, b, lower=0)
        if info != 0:  # pragma: no cover - only on invalid arguments
            raise SimulationError(f"band solve failed (dpbtrs info={info})")
        return x


class SkylineCholesky:
    """Factorised SPD matrix in envelope (skyline) storage, numba kernels.

    Reads only the profile inside the band: on chengdu-chongqing (39k free DOF, half-bandwidth 65)
    the envelope is 28 % of the band, and a solve reads that much less memory than LAPACK's
    ``dpbtrs`` (see docs/dynamics.md for the measured choice).
    """

    def __init__(self, a: sp.spmatrix):
        low = sp.tril(sp.csr_matrix(a)).tocsr()
        low.sort_indices()
        n = low.shape[0]
        starts = low.indices[low.indptr[:-1]]
        first = np.minimum(starts, np.arange(n)).astype(np.int64)
        lengths = np.arange(n) - first + 1
        ptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(lengths, out=ptr[1:])
        vals = np.zeros(ptr[-1])
        rows = np.repeat(np.arange(n), np.diff(low.indptr))
        vals[ptr[rows] + low.indices - first[rows]] = low.data
        info = kern.skyline_factor(first, ptr, vals)
        if info != 0:
            raise SimulationError(
                f"effective matrix is not positive definite (pivot {info}); check the "
                "catenary's supports and the time step"
            )
        self.first, self.ptr, self.vals = first, ptr, vals
        coo = sp.triu(a).tocoo()
        self.bandwidth = int(np.max(coo.col - coo.row)) if coo.nnz else 0
        self.envelope = int(ptr[-1])

    @classmethod
    def from_factor(cls, first: np.ndarray, ptr: np.ndarray, vals: np.ndarray,
                    bandwidth: int) -> SkylineCholesky:
        """A factor already computed in the profile ``first``/``ptr`` (``skyline_factor``)."""
        self = cls.__new__(cls)
        self.first, self.ptr, self.vals = first, ptr, vals
        self.bandwidth = int(bandwidth)
        self.envelope = int(ptr[-1])
        return self

    def solve(self, b: np.ndarray) -> np.ndarray:
        if b.ndim == 1:
            x = np.empty_like(b)
            kern.skyline_solve(self.first, self.ptr, self.vals, b, x)
            return x
        out = np.empty_like(b)
        for j in range(b.shape[1]):
            col = np.ascontiguousarray(b[:, j])
            kern.skyline_solve(self.first, self.ptr, self.vals, col, col)
            out[:, j] = col
        return out


def _choose_solver(a: sp.csr_matrix, requested: str) -> str:
    """"band" or "skyline": "auto" takes the skyline unless the envelope nearly fills the band
    (measured with the session-2 skyline kernel: chengdu-chongqing, envelope 28 % of the band,
    skyline 0.94 ms vs band 5.2 ms per solve; benchmark-simple, 81 %, skyline 0.13 ms vs band
    0.23 ms; benchmarks/bench_kernels.py)."""
    if requested in ("band", "skyline"):
        return requested
    low = sp.tril(a).tocsr()
    low.sort_indices()
    n = low.shape[0]
    first = np.minimum(low.indices[low.indptr[:-1]], np.arange(n))
    envelope = float(np.sum(np.arange(n) - first + 1))
    coo = low.tocoo()
    kd = int(np.max(coo.row - coo.col)) if coo.nnz else 0
    return "skyline" if envelope < 0.95 * n * (kd + 1) else "band"


def _factorise(a: sp.spmatrix, method: str):
    """Factorise the effective matrix with ``method`` ("band": LAPACK, "skyline": numba)."""
    return SkylineCholesky(a) if method == "skyline" else BandCholesky(a)


def _model_attr(model: Any, name: str, default: Any) -> Any:
    v = getattr(model, name, None)
    return default if v is None else v


def _chains(model: Any) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    out = []
    for ch in _model_attr(model, "contact_wires", []):
        out.append(
            (
                np.ascontiguousarray(ch.element_dofs, dtype=np.int64),
                np.ascontiguousarray(ch.element_L0, dtype=float),
                np.asarray(ch.x_nodes, dtype=float),
            )
        )
    return out


def _contact(q, chains, x_p, head_abs, kc, guesses, f, force, y, gap):
    """Contact of all pantographs with all chains; returns the number of wires touched (n_p,)."""
    force[:] = 0.0
    n_touch = np.zeros(x_p.shape[0], dtype=np.int64)
    y_best = np.full(x_p.shape[0], np.nan)
    gap_best = np.full(x_p.shape[0], np.inf)
    for c, (dofs, length, _x) in enumerate(chains):
        yc = np.zeros(x_p.shape[0])
        gc = np.zeros(x_p.shape[0])
        kern.contact_chain(q, dofs, length, x_p, head_abs, kc, guesses[c], f, force, yc, gc)
        n_touch += gc < 0.0
        closer = gc < gap_best
        y_best[closer] = yc[closer]
        gap_best[closer] = gc[closer]
    y[:] = y_best
    gap[:] = gap_best
    return n_touch


def _free_dofs(model: Any) -> np.ndarray:
    free = getattr(model, "free_dofs", None)
    if free is not None:
        return np.asarray(free, dtype=np.int64)
    mask = np.ones(model.n_dof, dtype=bool)
    mask[np.asarray(model.fixed_dofs, dtype=np.int64)] = False
    return np.flatnonzero(mask).astype(np.int64)


def _static_pantograph(p: Pantograph, f_air: float) -> np.ndarray:
    """Mass displacements (n_m,) of a pantograph in static contact (contact force F0 + F_air):
    the roof spring carries nothing, every spring above it is compressed by F0."""
    n = p.n_masses
    u = np.zeros(n)
    for i in range(n - 2, -1, -1):
        u[i] = u[i + 1] - p.static_uplift / p.stiffness[i]
    del f_air  # the aerodynamic uplift and its share of the contact force cancel on the head
    return u


# -------------------------------------------------------------------------------- static contact
def static_contact_state(
    model: Any,
    q_static: np.ndarray,
    x_p: np.ndarray,
    forces: np.ndarray,
    kc: float,
    *,
    f_extra: np.ndarray | None = None,
    tolerance: float = 1e-5,
    max_iterations: int = 60,
) -> tuple[np.ndarray, np.ndarray]:
    """Static equilibrium of the catenary with every pantograph pressing with ``forces`` [N].

    Each head's absolute height ``H`` is found so that the penalty forces ``kc max(0, H - z_k)``
    on the wires under it sum to its force; the catenary is brought to equilibrium under those
    forces (and ``f_extra``, e.g. a mean wind load) by full Newton with a line search
    (``pantowind.catenary.solve_static``; the contact force's dependence on q through the contact
    point is left out of its matrix). ``tolerance`` [N] bounds the max-norm of the final residual.
    Returns ``(q, head_heights)``.
    """
    chains = _chains(model)
    free = _free_dofs(model)
    n_p = x_p.shape[0]
    guesses = [np.zeros(n_p, dtype=np.int64) for _ in chains]
    extra_const = np.zeros(model.n_dof) if f_extra is None else np.asarray(f_extra, float)

    def heads_at(q: np.ndarray) -> np.ndarray:
        heads = np.zeros(n_p)
        z = np.full((len(chains), n_p), np.nan)
        s = np.empty(4)
        for c, (dofs, length, _x) in enumerate(chains):
            for p in range(n_p):
                e, xi = kern.locate(q, dofs, length, x_p[p], guesses[c][p])
                if e >= 0:
                    guesses[c][p] = e
                    kern.hermite(xi, length[e], s)
                    z[c, p] = s @ q[dofs[e, [2, 5, 8, 11]]]
        for p in range(n_p):
            zs = np.sort(z[~np.isnan(z[:, p]), p])
            if zs.size == 0:
                raise ConfigError(
                    f"pantograph {p} at x = {x_p[p]:.3f} m is not under any contact wire",
                    key="model.start_x",
                )
            # kc * sum(max(0, H - z_k)) = F is piecewise linear in H
            for n_act in range(1, zs.size + 1):
                h = (forces[p] / kc + zs[:n_act].sum()) / n_act
                if n_act == zs.size or h <= zs[n_act]:
                    heads[p] = h
                    break
        return heads

    def contact_force(q: np.ndarray) -> np.ndarray:
        f = extra_const.copy()
        force, y, gap = np.zeros(n_p), np.zeros(n_p), np.zeros(n_p)
        _contact(q, chains, x_p, heads_at(q), kc, guesses, f, force, y, gap)
        return f

    q = np.array(q_static, dtype=float)
    fi = np.zeros(model.n_dof)
    base = np.asarray(model.gravity_force, float) + np.asarray(model.constant_force, float)
    try:
        from ..catenary import solve_static
    except ImportError:  # pragma: no cover
        solve_static = None
    if solve_static is not None and free.size:
        # its criterion is the 2-norm relative to the 2-norm of the load; ask for the max-norm
        # tolerance in absolute terms (2-norm >= max-norm)
        ref = max(float(np.linalg.norm((base + contact_force(q))[free])), 1.0)
        q = solve_static(model, q0=q, extra_force=contact_force, tol=tolerance / ref,
                         max_iter=max_iterations)
    rmax = math.inf
    for _ in range(10):  # full Newton polish on the max-norm criterion (rarely needed)
        model.internal_force(q, fi)
        r = (fi - base - contact_force(q))[free]
        rmax = float(np.max(np.abs(r))) if r.size else 0.0
        if not math.isfinite(rmax):
            raise SimulationError("static contact solve produced non-finite forces")
        if rmax <= tolerance:
            return q, heads_at(q)
        from scipy.sparse.linalg import splu

        q[free] -= splu(sp.csc_matrix(model.tangent_stiffness(q)[free][:, free])).solve(r)
    raise SimulationError(
        f"static contact solve did not converge (residual {rmax:.3g} N > {tolerance:g} N)"
    )


# ------------------------------------------------------------------------------------ simulation
def _supports(model: Any) -> tuple[np.ndarray, np.ndarray]:
    sx = np.asarray(_model_attr(model, "support_x", np.zeros(0)), dtype=float)
    sz = np.asarray(_model_attr(model, "support_z_dof", np.zeros(0, np.int64)), dtype=np.int64)
    return sx, sz


def _default_path(model: Any, chains, settings: SimulationSettings, n_p: int):
    sx, _ = _supports(model)
    ux = np.unique(sx)
    lo = min(ch[2][0] for ch in chains) if chains else 0.0
    hi = max(ch[2][-1] for ch in chains) if chains else 0.0
    if ux.size >= 2:
        first_mid, last_mid = 0.5 * (ux[0] + ux[1]), 0.5 * (ux[-2] + ux[-1])
        span = float(np.mean(np.diff(ux)))
    else:
        first_mid, last_mid = lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)
        span = 0.0
    start = settings.start_x if settings.start_x is not None else first_mid
    end = settings.end_x if settings.end_x is not None else last_mid
    if settings.evaluation_window is not None:
        window = np.array(settings.evaluation_window, dtype=float)
    elif ux.size >= 2:
        m = settings.evaluation_margin_spans * span
        window = np.array([ux[0] + m, ux[-1] - m])
    else:
        window = np.array([start, end])
    return start, end, window, (lo, hi)


class _Coupling:
    """Exact linearised contact coupling (and slack-dropper correction) for one step."""

    def __init__(self, solver, cols, vals, pant, w_mat, h_mat, kc_eff):
        self.solver = solver
        self.cols = cols  # free-DOF indices (k, 6) of the update vectors (-1: unused / fixed)
        self.vals = vals  # their values (k, 6)
        self.pant = pant  # pantograph of each contact column, -1 for a dropper column (k,)
        self.w = w_mat  # S^-1 U (n_free, k)
        self.h = h_mat  # (C^-1 + U^T W)^-1 (k, k)
        self.kc = kc_eff

    def _ut(self, x):
        """U^T x (k,)."""
        xs = np.where(self.cols >= 0, x[np.maximum(self.cols, 0)], 0.0)
        return np.sum(xs * self.vals, axis=1)

    def correction(self, r_free, rp, u, du, p_inv, touch, n_mass):
        """Newton correction of the free catenary DOFs (returned) and of the pantographs (applied
        to ``u`` and ``du`` in place) for residuals ``r_free``, ``rp``."""
        kc = self.kc
        n_p = rp.shape[0]
        inv = [p_inv[p, min(touch[p], 2), : n_mass[p], : n_mass[p]] for p in range(n_p)]
        b = -r_free.copy()
        for i, p in enumerate(self.pant):
            if p < 0:
                continue
            s_i = (inv[p] @ rp[p, : n_mass[p]])[0]
            ok = self.cols[i] >= 0
            np.add.at(b, self.cols[i][ok], -kc * s_i * self.vals[i][ok])
        y = self.solver.solve(b)
        dq = y - self.w @ (self.h @ self._ut(y))
        nt_dq = self._ut(dq)
        for p in range(n_p):
            n = n_mass[p]
            rhs = -rp[p, :n].copy()
            rhs[0] += kc * nt_dq[self.pant == p].sum()
            dup = inv[p] @ rhs
            du[p, :n] += dup
            u[p, :n] += dup
        return dq


def _contact_coupling(c_elem, c_xi, dofs_all, length_all, free_index, solver, p_inv, touch,
                      kc_eff, shape_buf, slack=None):
    """Woodbury data for the contacts active now (and the slack droppers), or None.

    With ``U = [N_1 .. N_k]`` the shape vectors of the k wire points in contact and the pantographs
    eliminated (Schur complement), the contact Jacobian of the catenary is ``S + U C U^T`` with
    ``C = kc I - kc^2 G`` (``G_ij`` the head entry of the pantograph's inverse effective matrix when
    contacts i, j belong to the same pantograph). ``slack`` = (cols (m, 6), vals (m, 6),
    stiffness (m,)) removes the axial stiffness ``EA / L0`` that the factorised matrix carries for
    each slack dropper (a rank-one term each). Costs k + m extra solves per step and makes the
    modified Newton iteration exact in the contact and the slack droppers, the two changes of
    the tangent that otherwise dominate its convergence.
    """
    if solver is None:
        return None
    contacts = [(c, p) for c in range(c_elem.shape[0]) for p in range(c_elem.shape[1])
                if c_elem[c, p] >= 0]
    n_slack = 0 if slack is None else len(slack[2])
    k = len(contacts) + n_slack
    if k == 0:
        return None
    cols = np.full((k, 6), -1, dtype=np.int64)
    vals = np.zeros((k, 6))
    pant = np.full(k, -1, dtype=np.int64)
    c_mat = np.zeros((k, k))
    for i, (c, p) in enumerate(contacts):
        e = c_elem[c, p]
        kern.hermite(c_xi[c, p], length_all[e], shape_buf)
        cols[i, :4] = free_index[dofs_all[e, [2, 5, 8, 11]]]
        vals[i, :4] = shape_buf
        pant[i] = p
        c_mat[i, i] = kc_eff
    for i in range(len(contacts)):
        for j in range(len(contacts)):
            if pant[i] == pant[j]:
                p = pant[i]
                c_mat[i, j] -= kc_eff**2 * p_inv[p, min(touch[p], 2), 0, 0]
    if n_slack:
        o = len(contacts)
        cols[o:] = slack[0]
        vals[o:] = slack[1]
        c_mat[o:, o:] = np.diag(-slack[2])
    n_free = free_index[free_index >= 0].size
    u_dense = np.zeros((n_free, k))
    for i in range(k):
        ok = cols[i] >= 0
        u_dense[cols[i][ok], i] = vals[i][ok]
    w = solver.solve(u_dense)
    if w.ndim == 1:
        w = w[:, None]
    h = np.linalg.inv(np.linalg.inv(c_mat) + u_dense.T @ w)
    return _Coupling(solver, cols, vals, pant, w, h, kc_eff)


def _single_threaded_blas():
    """A context limiting BLAS/LAPACK to one thread: the band solves are memory-bound, and a
    threaded OpenBLAS on a loaded 2-core machine was measured 100-1000x slower (docs/dynamics.md).
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional; set OPENBLAS_NUM_THREADS=1 instead
        import contextlib

        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


def simulate(*args: Any, **kwargs: Any) -> RunResult:
    """Run a simulation (arguments of :func:`_simulate`, documented there), BLAS single-threaded."""
    with _single_threaded_blas():
        return _simulate(*args, **kwargs)


def _simulate(
    state: Any,
    pantographs: Sequence[Pantograph],
    train_speed: float,
    settings: SimulationSettings | None = None,
    loads: ExternalLoads | None = None,
    *,
    initial: tuple[np.ndarray, np.ndarray] | None = None,
    observer: Callable[[StepView], None] | None = None,
    progress: bool = False,
    attrs: dict[str, Any] | None = None,
    local_newton: bool = True,
    tangent_refresh: bool = True,
) -> RunResult:
    """Run the pantographs along the catenary at ``train_speed`` [m/s] and record the run.

    Parameters
    ----------
    state : a static state (``state.model`` the catenary model, ``state.q`` (n_dof,) its static
        configuration; :class:`pantowind.catenary.StaticState`, or any object with these).
    pantographs : one or more; the first leads, the others follow at ``pantograph_spacing``.
    train_speed : m/s, constant.
    settings : :class:`SimulationSettings`.
    loads : optional :class:`ExternalLoads` (wind): ``add_force`` is called at every Newton iterate,
        or once per step at the predicted state when ``loads.evaluation == "predictor"``;
        ``pantograph_wind`` once per step (at t_{n+1}); the head gets ``F_air(W)``.
    initial : optional ``(q0, head_heights)`` of a precomputed static contact state
        (:func:`static_contact_state`) for these pantographs and start position.
    observer : called with a :class:`StepView` after every accepted step (and once at t = 0).
    progress : show a tqdm progress bar.
    local_newton : after the first global correction of a step, iterate on a window around the
        pantographs only, while the residual outside it is within the tolerance (``_local.py``;
        same convergence test, fewer operations). False: every iteration is global.
    tangent_refresh : with active wind loads and the local phase, refactorise the effective matrix
        with the current tangent when a step needed two global corrections (``_refresh.py``;
        changes the iteration matrix, not the convergence test). False: the constant matrix.
    """
    settings = settings or SimulationSettings()
    settings.check()
    model = state.model
    q_static = np.asarray(state.q, dtype=float)
    n_p = len(pantographs)
    if n_p == 0 and loads is None:
        raise ConfigError("no pantograph and no loads: nothing moves", key="model.pantographs")
    chains = _chains(model)
    if n_p and not chains:
        raise ConfigError("the catenary model has no contact wire", key="model.catenary")
    h = float(settings.time_step)
    V = float(train_speed)
    if not (V >= 0 and math.isfinite(V)):
        raise ConfigError(f"train speed must be >= 0, got {V}", key="model.train_speed_kmh")
    speed_kmh = V * 3.6
    for p in pantographs:
        p.check_speed(speed_kmh, allow_other_speed=settings.allow_uplift_law_at_other_speed,
                      key="model.pantographs")
    kc = float(settings.contact_stiffness)
    start, end, window, (lo, hi) = _default_path(model, chains, settings, n_p)
    offsets = -settings.pantograph_spacing * np.arange(n_p)  # leading pantograph first
    lead0 = start + settings.pantograph_spacing * max(n_p - 1, 0)
    if n_p:
        if start < lo or lead0 > hi:
            raise ConfigError(
                f"pantographs start at x = {start:.2f} .. {lead0:.2f} m, outside the contact wire "
                f"({lo:.2f} .. {hi:.2f} m)",
                key="model.start_x",
            )
        if end > hi or end <= lead0:
            raise ConfigError(
                f"end_x = {end:.2f} m must lie after the leading pantograph's start "
                f"({lead0:.2f} m) and inside the contact wire (<= {hi:.2f} m)",
                key="model.end_x",
            )
    if V <= 0 and settings.end_x is not None:
        raise ConfigError("a stationary run cannot reach end_x", key="model.end_x")
    duration = (end - lead0) / V if V > 0 else 0.0
    n_steps = int(math.ceil(duration / h - 1e-9))
    if settings.record_interval is None:
        every = 1
    else:
        ratio = settings.record_interval / h
        every = int(round(ratio))
        if every < 1 or abs(ratio - every) > 1e-6 * max(1.0, ratio):
            raise ConfigError(
                f"record interval {settings.record_interval} s is not a multiple of the time step "
                f"{h} s",
                key="record.interval",
            )

    # ---------------------------------------------------------------- matrices (free DOFs)
    free = _free_dofs(model)
    mass = sp.csr_matrix(model.mass)[free][:, free]
    k0 = sp.csr_matrix(model.tangent_stiffness(q_static))[free][:, free]
    ra = model.rayleigh_alpha if settings.rayleigh_alpha is None else settings.rayleigh_alpha
    rb = model.rayleigh_beta if settings.rayleigh_beta is None else settings.rayleigh_beta
    ra, rb = float(ra or 0.0), float(rb or 0.0)
    damping = (ra * mass + rb * k0).tocsr()
    alpha = float(settings.hht_alpha) if settings.integrator == "hht" else 0.0
    opa = 1.0 + alpha
    beta = 0.25 * (1.0 - alpha) ** 2
    gamma = 0.5 - alpha
    a0 = 1.0 / (beta * h * h)
    a1 = gamma / (beta * h)
    d_mat = (a0 * mass + opa * a1 * damping).tocsr()
    d_mat.sort_indices()
    # M and K0 as int32-indexed CSR for the residual kernel
    m_csr = sp.csr_matrix(mass)
    m_csr.sum_duplicates()
    k_csr = sp.csr_matrix(k0)
    k_csr.sum_duplicates()
    m_ptr, m_idx = m_csr.indptr.astype(np.int32), m_csr.indices.astype(np.int32)
    k_ptr, k_idx = k_csr.indptr.astype(np.int32), k_csr.indices.astype(np.int32)
    try:  # symmetric 3x3 block storage (_residual.py); the CSR kernels work for any M, K0
        res_op = _residual.ResidualOperator(m_csr, k_csr, free) if free.size else None
    except ValueError:
        res_op = None
    t_setup = _time.perf_counter()
    s_mat = (d_mat + opa * k0).tocsr()
    method = _choose_solver(s_mat, settings.linear_solver) if free.size else "band"
    solver = _factorise(s_mat, method) if free.size else None
    factor_time = _time.perf_counter() - t_setup
    c_m = a0 + opa * a1 * ra  # S = c_m M + c_k K0; linear part of the residual c_m M + (c_k-opa) K0
    c_k = opa * a1 * rb + opa

    # ---------------------------------------------------------------- pantographs
    # state arrays (n_p, 3), masses head first; a 2-mass pantograph leaves its third row unused
    pm = np.zeros((n_p, 3, 3))
    pc = np.zeros((n_p, 3, 3))
    pk = np.zeros((n_p, 3, 3))
    n_mass = np.array([p.n_masses for p in pantographs], dtype=np.int64)
    p_inv = np.zeros((n_p, 3, 3, 3))  # [pantograph, wires touched 0..2, i, j]
    for i, p in enumerate(pantographs):
        n = p.n_masses
        pm[i, :n, :n], pc[i, :n, :n], pk[i, :n, :n] = p.matrices()
        for touched in range(3):
            s_ = a0 * pm[i, :n, :n] + opa * (a1 * pc[i, :n, :n] + pk[i, :n, :n])
            s_[0, 0] += opa * kc * touched
            p_inv[i, touched, :n, :n] = np.linalg.inv(s_)
    f0 = np.array([p.static_uplift for p in pantographs], dtype=float)

    def x_at(t: float) -> np.ndarray:
        return lead0 + offsets + V * t

    def wind_at(t: float, x: np.ndarray) -> np.ndarray:
        if loads is None or n_p == 0:
            return np.zeros(n_p)
        return np.asarray(loads.pantograph_wind(t, x), dtype=float).reshape(n_p)

    def f_air(w: np.ndarray) -> np.ndarray:
        return np.array([float(p.uplift_force(w[i])) for i, p in enumerate(pantographs)])

    # ---------------------------------------------------------------- initial state
    base_force = np.asarray(model.gravity_force, float) + np.asarray(model.constant_force, float)
    x_p = x_at(0.0)
    w_p = wind_at(0.0, x_p)
    fair = f_air(w_p)
    if initial is not None:
        q = np.array(initial[0], dtype=float)
        heads_abs0 = np.asarray(initial[1], dtype=float)
    elif n_p:
        f_extra = None
        if loads is not None:
            f_extra = np.zeros(model.n_dof)
            loads.add_force(0.0, q_static, np.zeros(model.n_dof), f_extra)
        q, heads_abs0 = static_contact_state(model, q_static, x_p, f0 + fair, kc, f_extra=f_extra,
                                             tolerance=max(0.1 * settings.residual_tolerance, 1e-6))
    else:
        q = q_static.copy()
        heads_abs0 = np.zeros(0)
    u = np.zeros((n_p, 3))
    for i, p in enumerate(pantographs):
        u[i, : p.n_masses] = _static_pantograph(p, fair[i])
    u_static = u.copy()
    head_ref = heads_abs0 - u[:, 0]  # absolute head height = head_ref + u[:, 0]
    v = np.zeros(model.n_dof)
    a = np.zeros(model.n_dof)
    up_v = np.zeros((n_p, 3))
    up_a = np.zeros((n_p, 3))

    if chains:
        dofs_all = np.ascontiguousarray(np.concatenate([c[0] for c in chains]), dtype=np.int64)
        length_all = np.ascontiguousarray(np.concatenate([c[1] for c in chains]))
        chain_ptr = np.cumsum([0] + [len(c[1]) for c in chains]).astype(np.int64)
    else:
        dofs_all = np.zeros((0, 12), dtype=np.int64)
        length_all = np.zeros(0)
        chain_ptr = np.zeros(1, dtype=np.int64)
    guess = np.zeros((len(chains), n_p), dtype=np.int64)
    for c, (_d, _l, xn) in enumerate(chains):
        guess[c] = np.clip(np.searchsorted(xn, x_p) - 1, 0, len(xn) - 2)
    fc = np.zeros(n_p)
    cy = np.zeros(n_p)
    gap = np.zeros(n_p)
    touch = np.zeros(n_p, dtype=np.int64)
    fp = np.zeros((n_p, 3))
    rp = np.zeros((n_p, 3))
    f_int = np.zeros(model.n_dof)
    f_ext = np.zeros(model.n_dof)
    head_abs = np.zeros(n_p)
    c_elem = np.full((len(chains), n_p), -1, dtype=np.int64)
    c_xi = np.zeros((len(chains), n_p))
    free_index = np.full(model.n_dof, -1, dtype=np.int64)
    free_index[free] = np.arange(free.size)
    kc_eff = opa * kc
    shape_buf = np.empty(4)
    # slack droppers: rank-one removal of the axial stiffness K0 carries for them
    dropper_dofs = getattr(model, "dropper_dofs", None)
    slack_data = None
    if dropper_dofs is not None and len(dropper_dofs) and hasattr(model, "dropper_forces"):
        dd = np.asarray(dropper_dofs, dtype=np.int64)
        n_d = dd.shape[0]
        ea = np.asarray(model.bar_EA[:n_d], dtype=float)
        l0 = np.asarray(model.dropper_L0, dtype=float)
        chord = q_static[dd[:, :3]] - q_static[dd[:, 3:]]
        nvec = chord / np.linalg.norm(chord, axis=1)[:, None]
        slack_data = (free_index[dd], np.hstack([nvec, -nvec]), opa * ea / l0)

    # loads evaluated once per step at its predicted state (ExternalLoads.evaluation)
    frozen = (loads is not None and getattr(loads, "evaluation", "iterate") == "predictor"
              and bool(getattr(loads, "active", True)))
    f_aero = np.zeros(model.n_dof)
    frozen_t = [None]

    def external(t: float, qq: np.ndarray, vv: np.ndarray, uu: np.ndarray) -> None:
        """Fill f_ext (catenary) and the contact force, touched counts, lateral position, gap."""
        if frozen:
            if frozen_t[0] != t:
                f_aero[:] = 0.0
                loads.add_force(t, qq, vv, f_aero)
                frozen_t[0] = t
            np.add(base_force, f_aero, out=f_ext)
        else:
            f_ext[:] = base_force
            if loads is not None:
                loads.add_force(t, qq, vv, f_ext)
        if n_p:
            np.add(head_ref, uu[:, 0], out=head_abs)
            kern.contact_all(qq, dofs_all, length_all, chain_ptr, x_at(t), head_abs, kc, guess,
                             f_ext, fc, cy, gap, touch, c_elem, c_xi)

    # at t = 0: static equilibrium (zero velocity and acceleration)
    model.internal_force(q, f_int)
    external(0.0, q, v, u)
    g_prev = (f_int - f_ext)[free]  # C v + f_int - f_ext at t_n (v = 0)
    zeros_p = np.zeros((n_p, 3))
    gp_prev = np.zeros((n_p, 3))
    kern.pantograph_residual(pm, pc, pk, n_mass, zeros_p, u, zeros_p, fc, f0, fair, zeros_p,
                             0.0, 0.0, 1.0, 0.0, fp, rp)
    gp_prev[:] = rp  # K u - fp

    # ---------------------------------------------------------------- recording
    n_rec = n_steps // every + 1
    sx, sz = _supports(model)
    dropper_x = np.asarray(_model_attr(model, "dropper_x", np.zeros(0)), dtype=float)
    has_droppers = dropper_x.size > 0 and hasattr(model, "dropper_forces")
    rec_t = np.zeros(n_rec)
    rec = {k: np.zeros((n_p, n_rec)) for k in (
        "pantograph_x", "contact_force", "head_z", "upper_frame_z", "lower_frame_z", "contact_y",
        "wind_at_pantograph")}
    rec_support = np.zeros((sx.size, n_rec))
    slack_count = np.zeros(dropper_x.size)
    n_slack_events = 0
    min_dropper_force = math.inf
    q_sup0 = q_static[sz] if sz.size else np.zeros(0)
    last = n_mass - 1
    rows = np.arange(n_p)

    def record(k: int, t: float) -> None:
        nonlocal n_slack_events, min_dropper_force
        rec_t[k] = t
        if n_p:
            rec["pantograph_x"][:, k] = x_at(t)
            rec["contact_force"][:, k] = fc
            du_ = u - u_static
            rec["head_z"][:, k] = du_[:, 0]
            rec["lower_frame_z"][:, k] = du_[rows, last]
            rec["upper_frame_z"][:, k] = np.where(n_mass == 3, du_[:, 1], 0.0)
            rec["contact_y"][:, k] = cy
            rec["wind_at_pantograph"][:, k] = w_p
        if sz.size:
            rec_support[:, k] = q[sz] - q_sup0
        if has_droppers:
            df = np.asarray(model.dropper_forces(q))
            slack = df <= 0.0
            slack_count[:] += slack
            n_slack_events += int(np.count_nonzero(slack))
            min_dropper_force = min(min_dropper_force, float(df.min()))

    record(0, 0.0)
    if observer is not None:
        observer(StepView(0, 0.0, q, v, a, u, up_v, fc, f_ext, 0))

    # ---------------------------------------------------------------- time loop
    tol = float(settings.residual_tolerance)
    n_free = free.size
    r_free = np.zeros(n_free)
    delta = np.zeros(n_free)
    work_a = np.zeros(n_free)
    work_v = np.zeros(n_free)
    iters_total = 0
    iters_max = 0
    refactorisations = 0
    t_fint = t_solve = t_contact = t_local = 0.0
    pbar = None
    if progress:
        from tqdm import tqdm

        pbar = tqdm(total=n_steps, unit="step", desc="simulate", mininterval=0.5)
    wall0 = _time.perf_counter()
    cpu0 = _time.process_time()
    exact = bool(settings.exact_contact_jacobian)
    solver_is_s = True  # the factorised matrix is S = c_m M + c_k K0 (enables residual updates)
    inc_scale = opa / c_k
    f_int_old = np.zeros(model.n_dof)
    f_ext_old = np.zeros(model.n_dof)
    corr = np.zeros(free.size)
    extrapolate = bool(settings.extrapolate_predictor)
    a_prev = np.zeros(free.size)
    a_hat = np.zeros(free.size)
    v_hat = np.zeros(free.size)
    mass.sort_indices()
    damping.sort_indices()
    c_hat_v = (1.0 - gamma / beta)
    c_hat_a = h * (1.0 - 0.5 * gamma / beta)
    c_ahat_v = -1.0 / (beta * h)
    c_ahat_a = -(0.5 / beta - 1.0)
    bp = np.zeros((n_p, 3))
    k_rec = 1
    local = None
    if (local_newton and n_p and free.size and not exact and not settings.tangent_update_interval
            and supports_local_phase(model, loads)):
        local = LocalPhase(model, free, free_index, s_mat, (c_m * mass + (c_k - opa) * k0).tocsr(),
                           None if frozen else loads, q_static,
                           hot_spots=loads is not None and bool(getattr(loads, "active", True)))

    refreshes = 0
    last_refresh = 0
    n_global_prev = 0
    t_refresh = 0.0
    refresher = None
    if (tangent_refresh and local is not None and loads is not None
            and bool(getattr(loads, "active", True))
            and method == "skyline" and _refresh.available(model)):
        refresher = _refresh.TangentRefresh(model, d_mat, opa)
    def contact_into(f: np.ndarray) -> None:
        np.add(head_ref, u[:, 0], out=head_abs)
        kern.contact_all(q, dofs_all, length_all, chain_ptr, x_p, head_abs, kc, guess, f, fc, cy,
                         gap, touch, c_elem, c_xi)

    # the wire velocity of an iterate is needed only where the loads are evaluated there
    set_v = loads is not None and not frozen
    perf = _time.process_time  # CPU time: the split stays meaningful on a loaded machine
    for n in range(1, n_steps + 1):
        t = n * h
        # Newmark quantities depending only on step n, and the predictor (constant acceleration,
        # or linearly extrapolated acceleration): a_hat, v_hat, delta, q += delta
        newmark_predict(free, v, a, a_prev, q, a_hat, v_hat, delta, h, beta, c_hat_v, c_hat_a,
                        c_ahat_v, c_ahat_a, extrapolate, n == 1)
        up_ahat = c_ahat_v * up_v + c_ahat_a * up_a
        up_vhat = c_hat_v * up_v + c_hat_a * up_a
        bp = np.einsum("pij,pj->pi", pm, up_ahat) + opa * np.einsum("pij,pj->pi", pc, up_vhat)
        du = h * up_v + 0.5 * h * h * up_a
        u = u + du
        if refresher is not None and (n - last_refresh >= REFRESH_MAX_STEPS or (
                n_global_prev >= 2 and n - last_refresh >= REFRESH_MIN_STEPS)):
            # windy runs: the effective matrix with the tangent at the current state
            t4 = perf()
            solver = refresher.factor(q)
            solver_is_s = False
            refreshes += 1
            last_refresh = n
            t_refresh += perf() - t4
        tui = settings.tangent_update_interval
        if tui and n % tui == 0 and free.size:
            kt = sp.csr_matrix(model.tangent_stiffness(q))[free][:, free]
            solver = _factorise(d_mat + opa * kt, method)
            solver_is_s = False
            refactorisations += 1
        x_p = x_at(t)
        w_p = wind_at(t, x_p)
        fair = f_air(w_p)
        it = 0
        n_global = 0
        rmax0 = None
        refactored = False
        refactor_coupling = False
        coupling = None
        max_it = int(settings.max_iterations)
        evaluated = False  # True when a local iteration has already updated the residual
        w_cur = None  # window of the last local correction
        outside_ok = False
        while True:
            if not evaluated:
                outside_ok = False
                w_cur = None
                if loads is not None and (not frozen or it == 0):
                    newmark_velocity(free, delta, v_hat, a1, v)
                incremental = it > 0 and solver_is_s and coupling is None and free.size
                if incremental:
                    f_int, f_int_old = f_int_old, f_int
                    f_ext_old[:] = f_ext
                t0 = perf()
                model.internal_force(q, f_int)
                t1 = perf()
                external(t, q, v, u)
                t2 = perf()
                t_fint += t1 - t0
                t_contact += t2 - t1
                if incremental:
                    # exact update from the last correction: reads M only, not K0 (docs/dynamics.md)
                    if res_op is not None:
                        rmax = _residual.residual_increment(
                            *res_op.increment_arrays, corr, c_m, inc_scale, opa, f_int,
                            f_int_old, f_ext, f_ext_old, r_free)
                    else:
                        rmax = kern.residual_increment(m_ptr, m_idx, m_csr.data, free, corr,
                                                       c_m, inc_scale, opa, f_int, f_int_old,
                                                       f_ext, f_ext_old, r_free)
                else:
                    if res_op is not None:
                        rmax = _residual.residual_split(
                            *res_op.split_arrays, delta, a_hat, v_hat, a0, a1, ra, rb, opa,
                            alpha, f_int, f_ext, g_prev, r_free)
                    else:
                        rmax = kern.residual_split(m_ptr, m_idx, m_csr.data, k_ptr, k_idx,
                                                   k_csr.data, free, delta, a_hat, v_hat, a0, a1,
                                                   ra, rb, opa, alpha, f_int, f_ext, g_prev,
                                                   work_a, work_v, r_free)
                rpmax = kern.pantograph_residual(pm, pc, pk, n_mass, du, u, bp, fc, f0, fair,
                                                 gp_prev, a0, a1, opa, alpha, fp, rp)
            if not (math.isfinite(rmax) and math.isfinite(rpmax)):
                raise SimulationError(
                    f"non-finite residual at t = {t:.6f} s (step {n}, iteration {it})"
                )
            r_all = max(rmax, rpmax)
            if r_all <= tol:
                break
            if exact and (it == 0 or refactor_coupling):
                slack = None
                if slack_data is not None and not refactored:
                    idx = np.flatnonzero(np.asarray(model.dropper_forces(q)) <= 0.0)
                    if idx.size:
                        slack = (slack_data[0][idx], slack_data[1][idx], slack_data[2][idx])
                coupling = _contact_coupling(c_elem, c_xi, dofs_all, length_all, free_index,
                                             solver, p_inv, touch, kc_eff, shape_buf, slack)
                refactor_coupling = False
            if rmax0 is None:
                rmax0 = r_all
            if it >= max_it or (it > 3 and r_all > 1e3 * rmax0):
                if refactored:
                    raise SimulationError(
                        f"modified Newton did not converge at t = {t:.6f} s (step {n}): residual "
                        f"{r_all:.3g} N > {tol:g} N after {it} iterations and a refactorisation"
                    )
                if free.size:
                    kt = sp.csr_matrix(model.tangent_stiffness(q))[free][:, free]
                    solver = _factorise(d_mat + opa * kt, method)
                    solver_is_s = False
                refactorisations += 1
                refactored = True
                refactor_coupling = True
                max_it = it + int(settings.max_iterations)
            if local is not None and coupling is None and not refactored:
                w = local.select(x_p, r_free, tol, it > 0, w_cur, outside_ok, t)
                if w is not None:
                    # the rest of the residual lies in the window: iterate there only (_local.py)
                    t3 = perf()
                    if w.cell is not None:
                        # places outside the pantograph window: hot cells (_local.py)
                        # (one sweep over them counts as one iteration; the corrections are
                        # counted in hot_cell_iterations)
                        rmax, _n_cells = local.correct_cells(t, q, v, delta, v_hat, a1, opa,
                                                             r_free, f_int, f_ext, tol, set_v)
                        t_local += perf() - t3
                        evaluated = True
                        w_cur = None
                        it += 1
                        continue
                    if w is not w_cur:
                        local.begin(w, t, q, v, contact_into)
                        w_cur = w
                    kern.pantograph_update(p_inv, n_mass, touch, rp, du, u)
                    rmax, rmax_out = local.iterate(w, t, q, v, delta, v_hat, a1, opa, r_free,
                                                   f_int, f_ext, contact_into, set_v)
                    rpmax = kern.pantograph_residual(pm, pc, pk, n_mass, du, u, bp, fc, f0, fair,
                                                     gp_prev, a0, a1, opa, alpha, fp, rp)
                    outside_ok = rmax_out <= tol
                    t_local += perf() - t3
                    evaluated = True
                    it += 1
                    continue
            evaluated = False
            t3 = perf()
            if coupling is not None:
                # exact contact Jacobian: Schur complement of the pantographs + Woodbury update
                corr = coupling.correction(r_free, rp, u, du, p_inv, touch, n_mass)
            elif free.size:
                corr = -solver.solve(r_free)
                n_global += 1
                if n_p:
                    kern.pantograph_update(p_inv, n_mass, touch, rp, du, u)
            else:
                corr = np.zeros(0)
                if n_p:
                    kern.pantograph_update(p_inv, n_mass, touch, rp, du, u)
            t_solve += perf() - t3
            if free.size:
                delta += corr
                kern.scatter_add(free, corr, q)
            it += 1
        iters_total += it
        n_global_prev = n_global
        iters_max = max(iters_max, it)
        newmark_update(free, delta, a_hat, v_hat, a0, a1, a, v)
        up_a = a0 * du + up_ahat
        up_v = a1 * du + up_vhat
        if alpha != 0.0:
            g_prev = (f_int - f_ext)[free] + damping @ v[free]
            gp_prev = (np.einsum("pij,pj->pi", pc, up_v) + np.einsum("pij,pj->pi", pk, u) - fp)
        if n % every == 0:
            record(k_rec, t)
            k_rec += 1
        if observer is not None:
            observer(StepView(n, t, q, v, a, u, up_v, fc, f_ext, it))
        if pbar is not None and n % 200 == 0:
            pbar.update(200)
    wall = _time.perf_counter() - wall0
    cpu = _time.process_time() - cpu0
    if pbar is not None:
        pbar.update(n_steps - pbar.n)
        pbar.close()

    solver_stats = {
        "n_steps": n_steps,
        "n_dof": int(model.n_dof + int(n_mass.sum())),
        "n_free_dof": int(n_free),
        "bandwidth": int(solver.bandwidth) if solver is not None else 0,
        "newton_iterations_total": int(iters_total),
        "newton_iterations_mean": iters_total / max(n_steps, 1),
        "newton_iterations_max": int(iters_max),
        "refactorisations": int(refactorisations),
        "residual_tolerance": tol,
        "wall_time_s": wall,
        "cpu_time_s": cpu,
        "factorisation_time_s": factor_time,
        "internal_force_time_s": t_fint,
        "contact_and_loads_time_s": t_contact,
        "solve_time_s": t_solve,
        "local_phase_time_s": t_local,
        "local_iterations_total": int(local.iterations) if local is not None else 0,
        "local_window_setups": int(local.setups + local.hot_setups) if local is not None else 0,
        "hot_cell_iterations": int(local.cell_iterations) if local is not None else 0,
        "tangent_refreshes": int(refreshes),
        "tangent_refresh_time_s": t_refresh,
        "dropper_slack_samples": int(n_slack_events),
        "min_dropper_force_N": float(min_dropper_force) if has_droppers else 0.0,
    }
    n_rec_done = k_rec
    meta = {
        "train_speed": V,
        "train_speed_kmh": speed_kmh,
        "time_step": h,
        "record_interval": h * every,
        "integrator": settings.integrator,
        "linear_solver": method,
        "residual_storage": "block3-symmetric" if res_op is not None else "csr",
        "hht_alpha": alpha,
        "contact_stiffness": kc,
        "rayleigh_alpha": ra,
        "rayleigh_beta": rb,
        "pantographs": [p.name for p in pantographs],
        "pantograph_spacing": float(settings.pantograph_spacing),
        "static_uplift": [float(x) for x in f0],
        "start_x": float(start),
        "end_x": float(end),
    }
    if attrs:
        meta.update(attrs)
    result = RunResult(
        time=rec_t[:n_rec_done],
        pantograph_x=rec["pantograph_x"][:, :n_rec_done],
        contact_force=rec["contact_force"][:, :n_rec_done],
        head_z=rec["head_z"][:, :n_rec_done],
        upper_frame_z=rec["upper_frame_z"][:, :n_rec_done],
        lower_frame_z=rec["lower_frame_z"][:, :n_rec_done],
        contact_y=rec["contact_y"][:, :n_rec_done],
        wind_at_pantograph=rec["wind_at_pantograph"][:, :n_rec_done],
        support_x=sx.copy(),
        support_uplift=rec_support[:, :n_rec_done],
        dropper_x=dropper_x.copy(),
        dropper_slack_fraction=slack_count / max(n_rec_done, 1),
        evaluation_window=np.asarray(window, dtype=float),
        solver=solver_stats,
        attrs=meta,
    )
    try:
        result.validate()
    except ValueError as exc:
        raise SimulationError(f"run produced an invalid result: {exc}") from None
    return result
