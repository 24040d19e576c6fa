"""One time step: predictor, residual, global and local corrections, tangent refresh
(:class:`Stepper`).

A step starts from the Newmark predictor (linearly extrapolated acceleration, ``_step.py``) and
corrects it by modified Newton until the max-norm of the residual of every free DOF (catenary and
pantographs) is at most the tolerance:

* residual (:meth:`Stepper.evaluate`): internal forces, external loads and contact at the current
  iterate; the catenary part by the block kernels of ``_residual.py``, after a global correction
  with the constant matrix S by the exact increment that reads M only;
* local correction (``_local.py``): on a window around the pantographs (or a hot cell) while the
  residual outside it is within the tolerance, and while the local corrections do not make the
  residual grow (``LOCAL_GROWTH``; else the step goes on with global corrections);
* global correction: ``-S^-1 r`` with the factor of the set-up (``_system.py``), or of the
  refreshed tangent (``_refresh.py``); the pantographs with their own small inverses;
* after ``max_iterations`` (or a residual growing 1000-fold) the effective matrix is
  refactorised with the tangent at the current iterate and the step goes on; if that fails too,
  :class:`SimulationError` is raised. Non-finite values raise it at once.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import SimulationError
from . import _kernels as kern
from . import _residual
from ._contact import Contact
from ._local import LocalPhase, supports_local_phase
from ._pantographs import PantographSet
from ._refresh import TangentRefresh
from ._settings import LOCAL_GROWTH, REFRESH_MAX_STEPS, REFRESH_MIN_STEPS, SimulationSettings
from ._step import newmark_predict, newmark_update, newmark_velocity
from ._system import System

perf = time.process_time  # CPU time: the split stays meaningful on a loaded machine


def crosswind(loads: Any, t: float, x_p: np.ndarray) -> np.ndarray:
    """(n_p,) crosswind speed [m/s] of ``loads`` at the pantographs at ``x_p`` (zero without)."""
    n_p = x_p.shape[0]
    if loads is None or n_p == 0:
        return np.zeros(n_p)
    return np.asarray(loads.pantograph_wind(t, x_p), dtype=float).reshape(n_p)


class Stepper:
    """The state of a run and the solution of its time steps.

    Catenary state ``q``, ``v``, ``a`` (n_dof,), forces ``f_int``, ``f_ext`` (n_dof,) [N] of the
    last evaluation, the free-DOF residual ``r`` (n_free,); ``pantographs`` (their state) and
    ``contact`` (its state). ``loads``: the external loads or None; ``base_force`` (n_dof,)
    gravity + constant forces. Counters and CPU times of the run are in :meth:`statistics`.
    """

    def __init__(self, system: System, pantographs: PantographSet, contact: Contact,
                 loads: Any, settings: SimulationSettings, q: np.ndarray, q_static: np.ndarray,
                 positions: Callable[[float], np.ndarray]):
        model = system.model
        self.system, self.model, self.nm = system, model, system.nm
        self.pantographs, self.contact, self.loads = pantographs, contact, loads
        self.positions = positions  # t -> (n_p,) pantograph positions [m]
        self.tol = float(settings.residual_tolerance)
        self.max_iterations = int(settings.max_iterations)
        n, n_free = model.n_dof, system.free.size
        self.q = q
        self.v, self.a = np.zeros(n), np.zeros(n)
        self.f_int, self.f_int_old = np.zeros(n), np.zeros(n)
        self.f_ext, self.f_ext_old = np.zeros(n), np.zeros(n)
        self.base_force = (np.asarray(model.gravity_force, float)
                           + np.asarray(model.constant_force, float))
        self.r = np.zeros(n_free)
        self.delta, self.corr = np.zeros(n_free), np.zeros(n_free)
        self.a_prev, self.a_hat, self.v_hat = np.zeros(n_free), np.zeros(n_free), np.zeros(n_free)
        self.g_prev = np.zeros(n_free)
        active = loads is not None and loads.active
        # loads evaluated once per step at its predicted state (ExternalLoads.evaluation)
        self.frozen = active and loads.evaluation == "predictor"
        self.f_aero = np.zeros(n)
        self.frozen_t: float | None = None
        # the wire velocity of an iterate is needed only where the loads are evaluated there
        self.set_v = loads is not None and not self.frozen
        self.solver = system.solver
        self.solver_is_s = True  # the factor is of S (the residual may be updated incrementally)
        self.local = None
        if (settings.local_newton and pantographs.n_p and n_free
                and supports_local_phase(model, loads)):
            nm = self.nm
            self.local = LocalPhase(
                model, system.free, system.free_index, system.s_mat,
                (system.c_m * system.mass + (system.c_k - nm.opa) * system.k0).tocsr(),
                None if self.frozen else loads, q_static, hot_spots=active)
        self.refresher = None
        if (settings.tangent_refresh and self.local is not None and active
                and system.method == "skyline"):
            self.refresher = TangentRefresh(model, system.d_mat, self.nm.opa)
        self.last_refresh = 0
        self.n_global_prev = 0
        self.x_p = positions(0.0)
        self.w_p = np.zeros(pantographs.n_p)
        self.f_air = np.zeros(pantographs.n_p)
        self.iterations_total = self.iterations_max = 0
        self.refactorisations = self.refreshes = self.local_abandoned = 0
        self.t_fint = self.t_solve = self.t_contact = self.t_local = self.t_refresh = 0.0

    # ------------------------------------------------------------------ forces and residual
    def wind(self, t: float) -> None:
        """Crosswind at the pantographs and their uplift at time ``t`` (positions ``x_p``)."""
        self.w_p = crosswind(self.loads, t, self.x_p)
        self.f_air = self.pantographs.uplift(self.w_p)

    def add_contact(self, f: np.ndarray) -> None:
        """Add the contact forces at the current iterate into ``f`` (n_dof,)."""
        self.contact.add_forces(self.q, self.x_p, self.pantographs.heads(), f)

    def external(self, t: float) -> None:
        """``f_ext`` (gravity, constant, external loads, contact) at the current iterate."""
        if self.frozen:
            if self.frozen_t != t:
                self.f_aero[:] = 0.0
                self.loads.add_force(t, self.q, self.v, self.f_aero)
                self.frozen_t = t
            np.add(self.base_force, self.f_aero, out=self.f_ext)
        else:
            self.f_ext[:] = self.base_force
            if self.loads is not None:
                self.loads.add_force(t, self.q, self.v, self.f_ext)
        if self.pantographs.n_p:
            self.add_contact(self.f_ext)

    def start(self, w_p: np.ndarray, f_air: np.ndarray) -> None:
        """The state at t = 0 (static equilibrium, zero velocity and acceleration) with the
        crosswind ``w_p`` and uplift ``f_air`` (n_p,) at the pantographs."""
        self.w_p, self.f_air = w_p, f_air
        self.model.internal_force(self.q, self.f_int)
        self.external(0.0)
        self.g_prev = (self.f_int - self.f_ext)[self.system.free]  # C v + f_int - f_ext (v = 0)
        self.pantographs.start_residual(self.contact.force, f_air)

    def evaluate(self, t: float, it: int) -> tuple[float, float]:
        """Forces and residual at the current iterate; (max |r| catenary, pantographs) [N]."""
        sy, nm = self.system, self.nm
        if self.loads is not None and (not self.frozen or it == 0):
            newmark_velocity(sy.free, self.delta, self.v_hat, nm.a1, self.v)
        incremental = it > 0 and self.solver_is_s and sy.free.size
        if incremental:
            self.f_int, self.f_int_old = self.f_int_old, self.f_int
            self.f_ext_old[:] = self.f_ext
        t0 = perf()
        self.model.internal_force(self.q, self.f_int)
        t1 = perf()
        self.external(t)
        t2 = perf()
        self.t_fint += t1 - t0
        self.t_contact += t2 - t1
        op = sy.residual
        if op is None:
            rmax = 0.0
        elif incremental:
            # exact update from the last correction: reads M only, not K0 (docs/dynamics.md)
            rmax = _residual.residual_increment(
                *op.increment_arrays, self.corr, sy.c_m, nm.opa / sy.c_k, nm.opa, self.f_int,
                self.f_int_old, self.f_ext, self.f_ext_old, self.r)
        else:
            rmax = _residual.residual_split(
                *op.split_arrays, self.delta, self.a_hat, self.v_hat, nm.a0, nm.a1, sy.ra, sy.rb,
                nm.opa, nm.alpha, self.f_int, self.f_ext, self.g_prev, self.r)
        rpmax = self.pantographs.residual(self.contact.force, self.f_air)
        return rmax, rpmax

    # ------------------------------------------------------------------ the step
    def predict(self, n: int) -> None:
        """Start of step ``n``: the predictor, and a tangent refresh when one is due."""
        sy, nm = self.system, self.nm
        newmark_predict(sy.free, self.v, self.a, self.a_prev, self.q, self.a_hat, self.v_hat,
                        self.delta, nm.h, nm.beta, nm.c_hat_v, nm.c_hat_a, nm.c_ahat_v,
                        nm.c_ahat_a, n == 1)
        self.pantographs.predict()
        due = n - self.last_refresh >= REFRESH_MAX_STEPS or (
            self.n_global_prev >= 2 and n - self.last_refresh >= REFRESH_MIN_STEPS)
        if self.refresher is not None and due:
            # windy runs: the effective matrix with the tangent at the current state
            t0 = perf()
            self.solver = self.refresher.factor(self.q)
            self.solver_is_s = False
            self.refreshes += 1
            self.last_refresh = n
            self.t_refresh += perf() - t0

    def solve(self, n: int, t: float) -> int:
        """Correct the predicted step ``n`` (time ``t`` [s]) until it converges; returns the
        number of iterations."""
        self.x_p = self.positions(t)
        self.wind(t)
        tol = self.tol
        it = n_global = 0
        rmax0 = None
        refactored = False
        max_it = self.max_iterations
        evaluated = False  # True when a local correction has already updated the residual
        window = None  # window of the last local correction
        outside_ok = False  # whether the residual outside it is known to be within tol
        local_best = math.inf  # smallest residual after a local correction since a global one
        local_on = self.local is not None
        while True:
            if not evaluated:
                window, outside_ok = None, False
                rmax, rpmax = self.evaluate(t, it)
            if not (math.isfinite(rmax) and math.isfinite(rpmax)):
                raise SimulationError(
                    f"non-finite residual at t = {t:.6f} s (step {n}, iteration {it})")
            r_all = max(rmax, rpmax)
            if r_all <= tol:
                break
            if rmax0 is None:
                rmax0 = r_all
            if it >= max_it or (it > 3 and r_all > 1e3 * rmax0):
                if refactored:
                    raise SimulationError(
                        f"modified Newton did not converge at t = {t:.6f} s (step {n}): residual "
                        f"{r_all:.3g} N > {tol:g} N after {it} iterations and a refactorisation")
                self.refactorise()
                refactored = True
                max_it = it + self.max_iterations
            w = None
            if local_on and not refactored:
                w = self.local.select(self.x_p, self.r, tol, it > 0, window, outside_ok, t)
            if w is not None:
                rmax, rpmax, outside_ok = self.local_correction(w, window, t, rpmax)
                window = w if w.cell is None else None
                evaluated = True
                r_local = max(rmax, rpmax)
                if r_local > LOCAL_GROWTH * local_best:
                    local_on = False  # diverging on the window: global corrections from here
                    self.local_abandoned += 1
                local_best = min(local_best, r_local)
            else:
                self.global_correction()
                n_global += 1
                evaluated = False
                local_best = math.inf
            it += 1
        self.iterations_total += it
        self.iterations_max = max(self.iterations_max, it)
        self.n_global_prev = n_global
        return it

    def local_correction(self, w: Any, current: Any, t: float,
                         rpmax: float) -> tuple[float, float, bool]:
        """One correction on window ``w`` (``_local.py``); returns the max-norms of the residual
        (catenary, pantographs) and whether the residual outside ``w`` is within tol."""
        local, nm, p = self.local, self.nm, self.pantographs
        t0 = perf()
        if w.cell is not None:
            # places outside the pantograph window: hot cells (one sweep over them counts as one
            # iteration; the corrections are counted in hot_cell_iterations)
            rmax, _n_cells = local.correct_cells(t, self.q, self.v, self.delta, self.v_hat, nm.a1,
                                                 nm.opa, self.r, self.f_int, self.f_ext,
                                                 self.tol, self.set_v)
            self.t_local += perf() - t0
            return rmax, rpmax, False
        if w is not current:
            local.begin(w, t, self.q, self.v, self.add_contact)
        p.correct(self.contact.touch)
        rmax, rmax_out = local.iterate(w, t, self.q, self.v, self.delta, self.v_hat, nm.a1,
                                       nm.opa, self.r, self.f_int, self.f_ext, self.add_contact,
                                       self.set_v)
        rpmax = p.residual(self.contact.force, self.f_air)
        self.t_local += perf() - t0
        return rmax, rpmax, rmax_out <= self.tol

    def global_correction(self) -> None:
        """``delta += -S^-1 r`` on the catenary, and the pantographs' own correction."""
        t0 = perf()
        free = self.system.free
        if free.size:
            self.corr = -self.solver.solve(self.r)
        if self.pantographs.n_p:
            self.pantographs.correct(self.contact.touch)
        self.t_solve += perf() - t0
        if free.size:
            self.delta += self.corr
            kern.scatter_add(free, self.corr, self.q)

    def refactorise(self) -> None:
        """Refactorise the effective matrix with the tangent at the current iterate."""
        if self.system.free.size:
            self.solver = self.system.tangent_factor(self.q)
            self.solver_is_s = False
        self.refactorisations += 1

    def finish(self) -> None:
        """End of a converged step: velocity, acceleration (and the HHT terms of the next)."""
        sy, nm = self.system, self.nm
        newmark_update(sy.free, self.delta, self.a_hat, self.v_hat, nm.a0, nm.a1, self.a, self.v)
        self.pantographs.finish_step()
        if nm.alpha != 0.0:
            self.g_prev = (self.f_int - self.f_ext)[sy.free] + sy.damping @ self.v[sy.free]

    def statistics(self) -> dict[str, Any]:
        """Counters and CPU times [s] of the steps so far."""
        local = self.local
        return {
            "bandwidth": int(self.solver.bandwidth) if self.solver is not None else 0,
            "newton_iterations_total": int(self.iterations_total),
            "newton_iterations_max": int(self.iterations_max),
            "refactorisations": int(self.refactorisations),
            "internal_force_time_s": self.t_fint,
            "contact_and_loads_time_s": self.t_contact,
            "solve_time_s": self.t_solve,
            "local_phase_time_s": self.t_local,
            "local_iterations_total": int(local.iterations) if local is not None else 0,
            "local_window_setups": int(local.setups + local.hot_setups) if local else 0,
            "hot_cell_iterations": int(local.cell_iterations) if local is not None else 0,
            "local_phase_abandoned": int(self.local_abandoned),
            "tangent_refreshes": int(self.refreshes),
            "tangent_refresh_time_s": self.t_refresh,
        }
