"""Benchmark of the quasi-steady wire wind-load kernel, old vs new in the same process.

Builds the real case (``pantowind/data/validation/chengdu-chongqing-case.toml``: chengdu-chongqing
catenary, ~6,500 beam elements + 440 droppers, 39,705 DOF), a real turbulent field
(``LineGrid.for_catenary`` + ``generate_field``, U = 30 m/s, I = 0.25, 5 s window) and the
:class:`WindLoads` of the run, and times ``WindLoads.add_force`` per call with the old kernels
(copied below as of commit 1d3427b, the baseline) and with the current ones
(``pantowind.aerodynamics._kernels``: ``add_wire_loads``, bitwise equal to the old one, and
``add_wire_loads_fast``, same arguments, attack angle from a vectorised atan2), in the same
process, on the same state:

* ``add_force``: all wires at a fixed time (gusts already interpolated in time: the 2nd and later
  Newton iterates of a step);
* ``per step``: three ``add_force`` calls per time value, time advancing by 1 ms (the first call
  also interpolates the gust field in time, ``gusts_at_time``);
* ``local``: ``WindLoads.restrict`` to the elements within 30 m of x = 1200 m (what the local
  Newton phase of the dynamics passes; the ~8 us of Python + numba dispatch included).

State: the mean-wind static state (U = 30 m/s) plus random perturbations (2 cm on half the DOFs)
and random velocities (0.1 m/s). CPU time of this process (``time.process_time``, best of
``--repeat``; a nice-19 background campaign may share the machine), compilation excluded.

Run: ``.venv/bin/python benchmarks/bench_windkernel.py [--calls 200] [--repeat 7]``
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import math
import os
import platform
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402


# ------------------------------------------------------------------ baseline (old) kernels
@njit(cache=True, error_model="numpy")
def old_gusts_at_time(velocity, k, a, out):
    """Linear interpolation in time of the gust field: ``out[p, c] = velocity[c, p, k..k+1]``.

    velocity : (3, n_points, nt) m/s (u, v, w); k : index with time[k] <= t; a : weight of k+1.
    out : (n_points, 3) written.
    """
    n_points = velocity.shape[1]
    k1 = min(k + 1, velocity.shape[2] - 1)
    for p in range(n_points):
        for c in range(3):
            out[p, c] = (1.0 - a) * velocity[c, p, k] + a * velocity[c, p, k1]


@njit(cache=True, inline="always", error_model="numpy")
def _old_normal_wind(vx, vy, vz, tx, ty, tz):
    """Part of the relative wind (vx, vy, vz) normal to the unit axis t, and its square norm.

    The axial part carries no load (independence principle / cosine law).
    """
    va = vx * tx + vy * ty + vz * tz
    nx = vx - va * tx
    ny = vy - va * ty
    nz = vz - va * tz
    return nx, ny, nz, nx * nx + ny * ny + nz * nz


@njit(cache=True, inline="always", error_model="numpy")
def _old_section_frame(tx, ty, tz):
    """Section axes (Eq. 13): e_y horizontal normal to the axis t, e_z = t x e_y ("up")."""
    h = math.sqrt(tx * tx + ty * ty)
    if h > 1e-9:
        ey0 = -ty / h
        ey1 = tx / h
        ey2 = 0.0
    else:  # axis vertical: global y made normal to the axis
        ey0 = -ty * tx
        ey1 = 1.0 - ty * ty
        ey2 = -ty * tz
        hn = math.sqrt(ey0 * ey0 + ey1 * ey1 + ey2 * ey2)
        ey0 /= hn
        ey1 /= hn
        ey2 /= hn
    ez0 = ty * ey2 - tz * ey1
    ez1 = tz * ey0 - tx * ey2
    ez2 = tx * ey1 - ty * ey0
    return ey0, ey1, ey2, ez0, ez1, ez2


@njit(cache=True, error_model="numpy")
def old_add_wire_loads(
    q,
    qdot,
    f,
    mean_speed,
    gust,
    half_rho,
    beam_dofs,
    beam_L0,
    beam_diameter,
    beam_set,
    beam_cd,
    beam_i0,
    beam_i1,
    beam_wx,
    drop_dofs,
    drop_diameter,
    drop_cd,
    drop_i0,
    drop_i1,
    drop_wx,
    gp_xi,
    gp_w,
    kind,
    poly,
    bmin,
    bmax,
    tab_x,
    tab_y,
    tab_n,
):
    """Add the consistent nodal wind loads of all wire elements into ``f`` (n_dof,) [N, N m].

    q, qdot : (n_dof,) positions/slopes and their rates. mean_speed : U [m/s] along +y.
    gust : (n_points, 3) gusts (u, v, w) [m/s] at the current time; an element's Gauss point g
    takes ``(1 - wx) gust[i0] + wx gust[i1]`` (``beam_i0[e, g]`` etc., precomputed from the
    reference x of the point along its wind layer). half_rho : 0.5 rho [kg/m^3].
    beam_* : (n_b, ...) ANCF elements; drop_* : (n_d, ...) droppers. gp_xi, gp_w : Gauss points
    and weights on [0, 1]. Coefficient curves: see module docstring.
    """
    n_g = gp_xi.shape[0]
    n_poly = poly.shape[1]
    p = np.empty(3)
    for e in range(beam_dofs.shape[0]):
        d = beam_dofs[e]
        L0 = beam_L0[e]
        half_rho_d = half_rho * beam_diameter[e]
        s = beam_set[e]
        for g in range(n_g):
            xi = gp_xi[g]
            xi2 = xi * xi
            xi3 = xi2 * xi
            s1 = 1.0 - 3.0 * xi2 + 2.0 * xi3
            s2 = L0 * (xi - 2.0 * xi2 + xi3)
            s3 = 3.0 * xi2 - 2.0 * xi3
            s4 = L0 * (xi3 - xi2)
            # d/dchi = (d/dxi) / L0
            d1 = (-6.0 * xi + 6.0 * xi2) / L0
            d2 = 1.0 - 4.0 * xi + 3.0 * xi2
            d3 = (6.0 * xi - 6.0 * xi2) / L0
            d4 = 3.0 * xi2 - 2.0 * xi
            rp0 = d1 * q[d[0]] + d2 * q[d[3]] + d3 * q[d[6]] + d4 * q[d[9]]
            rp1 = d1 * q[d[1]] + d2 * q[d[4]] + d3 * q[d[7]] + d4 * q[d[10]]
            rp2 = d1 * q[d[2]] + d2 * q[d[5]] + d3 * q[d[8]] + d4 * q[d[11]]
            jac = math.sqrt(rp0 * rp0 + rp1 * rp1 + rp2 * rp2)
            if jac == 0.0:
                continue
            v0 = s1 * qdot[d[0]] + s2 * qdot[d[3]] + s3 * qdot[d[6]] + s4 * qdot[d[9]]
            v1 = s1 * qdot[d[1]] + s2 * qdot[d[4]] + s3 * qdot[d[7]] + s4 * qdot[d[10]]
            v2 = s1 * qdot[d[2]] + s2 * qdot[d[5]] + s3 * qdot[d[8]] + s4 * qdot[d[11]]
            i0 = beam_i0[e, g]
            i1 = beam_i1[e, g]
            wx = beam_wx[e, g]
            gu = (1.0 - wx) * gust[i0, 0] + wx * gust[i1, 0]
            gv = (1.0 - wx) * gust[i0, 1] + wx * gust[i1, 1]
            gw = (1.0 - wx) * gust[i0, 2] + wx * gust[i1, 2]
            tx = rp0 / jac
            ty = rp1 / jac
            tz = rp2 / jac
            nx, ny, nz, ur2 = _old_normal_wind(gv - v0, mean_speed + gu - v1, gw - v2, tx, ty, tz)
            if ur2 == 0.0:
                continue
            ur = math.sqrt(ur2)
            if s < 0:
                # round wire: drag along the relative normal wind, no lift
                k = half_rho_d * beam_cd[e] * ur
                p0 = k * nx
                p1 = k * ny
                p2 = k * nz
            else:
                ey0, ey1, ey2, ez0, ez1, ez2 = _old_section_frame(tx, ty, tz)
                a_y = nx * ey0 + ny * ey1 + nz * ey2
                a_z = nx * ez0 + ny * ez1 + nz * ez2
                # mirror-symmetric section: wind from -e_y is the mirror image of wind from +e_y
                side = 1.0
                if a_y < 0.0:
                    side = -1.0
                    a_y = -a_y
                beta = math.atan2(a_z, a_y)  # Eq. 14
                cd = 0.0
                cl = 0.0
                for which in range(2):  # C_D(beta), C_L(beta): curves 2 s and 2 s + 1
                    c = 2 * s + which
                    b = min(max(beta, bmin[c]), bmax[c])
                    if kind[c] == 0:
                        acc = 0.0
                        for m in range(n_poly - 1, -1, -1):
                            acc = acc * b + poly[c, m]
                    else:
                        lo = 0
                        hi = tab_n[c] - 1
                        while hi - lo > 1:
                            mid = (lo + hi) // 2
                            if tab_x[c, mid] <= b:
                                lo = mid
                            else:
                                hi = mid
                        x0 = tab_x[c, lo]
                        x1 = tab_x[c, hi]
                        wt = (b - x0) / (x1 - x0) if x1 > x0 else 0.0
                        acc = (1.0 - wt) * tab_y[c, lo] + wt * tab_y[c, hi]
                    if which == 0:
                        cd = acc
                    else:
                        cl = acc
                qd = half_rho_d * ur2  # Eq. 16 with U_r^2 (Eq. 17), per unit length
                cb = a_y / ur
                sb = a_z / ur
                f_y = side * qd * (cd * cb - cl * sb)  # Eq. 18
                f_z = qd * (cd * sb + cl * cb)
                p0 = f_y * ey0 + f_z * ez0
                p1 = f_y * ey1 + f_z * ez1
                p2 = f_y * ey2 + f_z * ez2
            # consistent load: int N^T p ds, ds = |r'| dchi, dchi = L0 dxi
            wgt = gp_w[g] * L0 * jac
            p[0] = wgt * p0
            p[1] = wgt * p1
            p[2] = wgt * p2
            for c in range(3):
                f[d[c]] += s1 * p[c]
                f[d[3 + c]] += s2 * p[c]
                f[d[6 + c]] += s3 * p[c]
                f[d[9 + c]] += s4 * p[c]
    for e in range(drop_dofs.shape[0]):
        d = drop_dofs[e]
        half_rho_d = half_rho * drop_diameter[e]
        l0 = q[d[3]] - q[d[0]]
        l1 = q[d[4]] - q[d[1]]
        l2 = q[d[5]] - q[d[2]]
        length = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
        if length == 0.0:
            continue
        for g in range(n_g):
            xi = gp_xi[g]
            na = 1.0 - xi
            nb = xi
            v0 = na * qdot[d[0]] + nb * qdot[d[3]]
            v1 = na * qdot[d[1]] + nb * qdot[d[4]]
            v2 = na * qdot[d[2]] + nb * qdot[d[5]]
            i0 = drop_i0[e, g]
            i1 = drop_i1[e, g]
            wx = drop_wx[e, g]
            gu = (1.0 - wx) * gust[i0, 0] + wx * gust[i1, 0]
            gv = (1.0 - wx) * gust[i0, 1] + wx * gust[i1, 1]
            gw = (1.0 - wx) * gust[i0, 2] + wx * gust[i1, 2]
            nx, ny, nz, ur2 = _old_normal_wind(
                gv - v0, mean_speed + gu - v1, gw - v2, l0 / length, l1 / length, l2 / length
            )
            k = half_rho_d * drop_cd[e] * math.sqrt(ur2)
            p[0] = k * nx
            p[1] = k * ny
            p[2] = k * nz
            wgt = gp_w[g] * length
            for c in range(3):
                pc = wgt * p[c]
                f[d[c]] += na * pc
                f[d[3 + c]] += nb * pc




# ------------------------------------------------------------------ the benchmark
def _build(args):
    from pantowind.aerodynamics import AerodynamicSettings, WindLoads, mean_wind_static_state
    from pantowind.dynamics.case import load_case, prepare
    from pantowind.wind import LineGrid, WindSettings, generate_field

    t0 = time.process_time()
    case = load_case(args.case)
    prepared = prepare(case)
    model = prepared.state.model
    wind = dataclasses.replace(case.wind or WindSettings(), duration=5.0)
    grid = LineGrid.for_catenary(model, spacing=wind.grid_spacing)
    field = generate_field(grid, args.speed, args.intensity, args.seed, wind)
    settings = case.aerodynamics or AerodynamicSettings()
    loads = WindLoads(model, field, args.speed, settings)
    q = np.asarray(mean_wind_static_state(model, prepared.state.q, args.speed, settings))
    rng = np.random.default_rng(args.seed)
    q = q + 0.02 * rng.standard_normal(q.shape) * (rng.random(q.shape) < 0.5)
    qdot = 0.1 * rng.standard_normal(q.shape)
    print(f"case {args.case}: {model.n_dof} DOF, {loads.wires.beam_dofs.shape[0]} beams, "
          f"{loads.drop_dofs.shape[0]} droppers, {loads.gp_xi.size} Gauss points each; field "
          f"{field.velocity.shape} {field.velocity.dtype}; built in {time.process_time() - t0:.1f} "
          "CPU s")
    return model, loads, q, qdot


def _best(fn, calls, repeat):
    fn(1)
    best = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn(calls)
        best = min(best, time.process_time() - t0)
    return best / calls


def _swap(kernels, which):
    """Make WindLoads call ``which`` (under either kernel name _loads.py may use)."""
    kernels.add_wire_loads = which["add_wire_loads"]
    kernels.add_wire_loads_fast = which["add_wire_loads"]
    kernels.gusts_at_time = which["gusts_at_time"]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="pantowind/data/validation/chengdu-chongqing-case.toml")
    parser.add_argument("--speed", type=float, default=30.0, help="U [m/s]")
    parser.add_argument("--intensity", type=float, default=0.25)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--calls", type=int, default=200, help="add_force calls per repeat")
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--end-to-end", type=float, default=0.0, metavar="LENGTH",
                        help="also run dynamics.run over LENGTH m (U, I, seed above) with each "
                             "kernel and compare the results (0: skip)")
    args = parser.parse_args(argv)

    from pantowind.aerodynamics import _kernels

    print(f"{platform.processor() or platform.machine()}, python {platform.python_version()}, "
          f"numpy {np.__version__}, numba {importlib.import_module('numba').__version__}")
    model, loads, q, qdot = _build(args)
    new = {"add_wire_loads": _kernels.add_wire_loads, "gusts_at_time": _kernels.gusts_at_time}
    original = {"add_wire_loads": _kernels.add_wire_loads,
                "add_wire_loads_fast": _kernels.add_wire_loads_fast,
                "gusts_at_time": _kernels.gusts_at_time}
    old = {"add_wire_loads": old_add_wire_loads, "gusts_at_time": old_gusts_at_time}
    fast = {"add_wire_loads": _kernels.add_wire_loads_fast, "gusts_at_time": _kernels.gusts_at_time}
    # a pantograph's neighbourhood (what the local Newton phase passes): +- 30 m around 1200 m
    x_mid = loads._beam_gauss_x(model.q_initial)[:, 1]
    near = np.flatnonzero(np.abs(x_mid - 1200.0) < 30.0)
    xd = loads._dropper_gauss_x(model.q_initial)[:, 0]
    near_d = np.flatnonzero(np.abs(xd - 1200.0) < 30.0)
    local = loads.restrict(near, near_d)

    def kernel(target):
        def run(n):
            f = np.zeros_like(q)
            for _ in range(n):
                target.add_force(0.5, q, qdot, f)
        return run

    def steps(n):
        f = np.zeros_like(q)
        for k in range(n):
            t = 0.5 + 1e-3 * k
            for _ in range(3):
                loads.add_force(t, q, qdot, f)

    rows = {}
    forces = {}
    variants = (("old", old), ("new", new), ("fast", fast))
    for name, which in variants + variants:
        _swap(_kernels, which)
        loads._gust_time = local._gust_time = None
        key = name.strip()
        r = rows.setdefault(key, [math.inf] * 3)
        r[0] = min(r[0], _best(kernel(loads), args.calls, args.repeat))
        r[1] = min(r[1], _best(steps, max(args.calls // 3, 1), args.repeat))
        r[2] = min(r[2], _best(kernel(local), 20 * args.calls, args.repeat))
        forces[key] = loads.force(0.5, q, qdot), local.force(0.5, q, qdot)
    _restore(_kernels, original)
    print(f"\nCPU ms per call (time.process_time, best of {args.repeat} x {args.calls} calls, "
          "variants alternated twice)")
    print(f"{'':6s} {'add_force (all wires)':>22s} {'per step (3 calls + t)':>24s} "
          f"{'local, ' + str(near.size) + ' beams':>18s}")
    o = rows["old"]
    for key in ("old", "new", "fast"):
        r = rows[key]
        print(f"{key:6s} {1e3 * r[0]:22.3f} {1e3 * r[1]:24.3f} {1e3 * r[2]:18.4f}   (old/this: "
              f"{o[0] / r[0]:.2f}x, {o[1] / r[1]:.2f}x, {o[2] / r[2]:.2f}x)")
    print("new = add_wire_loads (math.atan2), fast = add_wire_loads_fast (vectorised atan2)")
    for key in ("new", "fast"):
        for i, what in enumerate(("all wires", "local subset")):
            a, b = forces["old"][i], forces[key][i]
            rel = np.max(np.abs(a - b)) / np.max(np.abs(a))
            print(f"{key} vs old, {what}: max |diff| / max |old| = {rel:.3g}, bitwise equal: "
                  f"{np.array_equal(a, b)}")
    if args.end_to_end > 0:
        _end_to_end(args, _kernels, {"old": old, "new": new, "fast": fast})
        _restore(_kernels, original)


def _restore(kernels, original):
    for name, fn in original.items():
        setattr(kernels, name, fn)


def _end_to_end(args, kernels, variants):
    """dynamics.run over ``args.end_to_end`` m from a third of the line, once per kernel."""
    from pantowind.dynamics.case import load_case, prepare, run
    from pantowind.wind import WindSettings

    case = load_case(args.case)
    case = dataclasses.replace(case, wind=case.wind or WindSettings())
    probe = prepare(case)
    x0 = float(np.sort(probe.state.model.support_x)[len(probe.state.model.support_x) // 3]) + 25.0
    sim = dataclasses.replace(case.simulation, start_x=x0, end_x=x0 + args.end_to_end)
    prepared = prepare(dataclasses.replace(case, simulation=sim), mean_wind_speeds=[args.speed])
    results = {}
    print(f"\nend to end: dynamics.run, U = {args.speed:g} m/s, I = {args.intensity:g}, seed "
          f"{args.seed}, x = {x0:.1f} .. {x0 + args.end_to_end:.1f} m, dt "
          f"{sim.time_step:g} s (CPU s of the run, RunResult.solver)")
    calls = {}
    for name in ("old", "new", "fast", "old", "new", "fast"):
        _swap(kernels, variants[name])
        inner = variants[name]["add_wire_loads"]
        count = [0, 0.0, 0, 0.0]  # full calls, their CPU s, subset calls, their CPU s
        n_beams = prepared.model.beam_dofs.shape[0]

        def counted(*a, _inner=inner, _count=count, _n=n_beams):
            t0 = time.process_time()
            _inner(*a)
            k = 0 if a[6].shape[0] == _n else 2
            _count[k] += 1
            _count[k + 1] += time.process_time() - t0

        kernels.add_wire_loads = kernels.add_wire_loads_fast = counted
        r = run(prepared, args.speed, args.intensity, seed=args.seed)
        s = r.solver
        prev = results.get(name)
        if prev is None or s["cpu_time_s"] < prev.solver["cpu_time_s"]:
            results[name] = r
            calls[name] = count
    for name, r in results.items():
        s = r.solver
        n, t, n_sub, t_sub = calls[name]
        steps = s["n_steps"]
        print(f"{name:5s} {steps} steps, {s['newton_iterations_mean']:.2f} Newton it./step, "
              f"CPU {1e3 * s['cpu_time_s'] / steps:.2f} ms/step; wire-load kernel: "
              f"{n / steps:.2f} full calls/step x {1e3 * t / max(n, 1):.3f} ms + "
              f"{n_sub / steps:.2f} subset calls/step x {1e3 * t_sub / max(n_sub, 1):.3f} ms = "
              f"{1e3 * (t + t_sub) / steps:.2f} ms/step")
    ref = results["old"]
    for name in ("new", "fast"):
        r = results[name]
        same = all(np.array_equal(getattr(ref, k), getattr(r, k))
                   for k in ("contact_force",) if hasattr(ref, k))
        diff = np.max(np.abs(np.asarray(r.contact_force) - np.asarray(ref.contact_force)))
        print(f"{name} vs old: contact force bitwise equal {same}, max |diff| {diff:.3g} N")


if __name__ == "__main__":
    main()
