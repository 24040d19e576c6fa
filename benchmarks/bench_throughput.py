"""Campaign throughput: simulated seconds per CPU second of a crosswind job, against the floor of
the scheme and against a baseline tree, in one process.

Usage: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_throughput.py
           [--length 300] [--wind 30] [--intensity 0.25] [--seed 1] [--repeats 3]
           [--baseline REV]

Runs the Chengdu-Chongqing validation case (pantowind/data/validation/chengdu-chongqing-case.toml:
378 km/h, dt 2 ms, tolerance 0.05 N) with a crosswind realisation (mean U, intensity I, seed)
over the first ``--length`` metres of the pantograph's path:

* the floor: one internal-force evaluation plus one skyline solve of the constant effective
  matrix (the least a modified-Newton step can cost), CPU time, median of 200 calls each;
* the single-job path of this tree (``dynamics.simulate``), ``--repeats`` runs;
* the same job with the package as of git revision ``--baseline`` (exported with ``git archive``
  and imported under another name), interleaved with the runs of this tree.

Prints per run CPU ms per step and simulated s per CPU s, the fraction of the floor (floor step
cost / step cost), the ratio this tree / baseline (median, min-max over the pairs), and the max
difference of contact force and head height between the two.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _git_baseline import package_from_git
from batch_kernels import mass_stiffness_many, skyline_solve_cols

ROOT = Path(__file__).resolve().parents[1]
CASE = "pantowind/data/validation/chengdu-chongqing-case.toml"


def import_tree(rev: str | None):
    """A copy of the ``pantowind`` package of this work tree (rev None) or of git revision
    ``rev``, imported under the name ``pantowind_<rev>`` (its modules import each other
    relatively). Both are copies in temporary folders, compiled afresh by numba in this
    process, so that neither is favoured (in one sitting the installed package, run against a
    fresh copy of the same code, came out 3-15 % slower in both of two pairs)."""
    if rev is not None:
        return importlib.import_module(package_from_git(rev))
    folder = Path(tempfile.mkdtemp(prefix="pantowind-tree-"))
    shutil.copytree(ROOT / "pantowind", folder / "pantowind_this",
                    ignore=shutil.ignore_patterns("__pycache__"))
    sys.path.insert(0, str(folder))
    return importlib.import_module("pantowind_this")


class Job:
    """The benchmark job (prepared once, with this tree's package), run by ``pw``'s integrator
    and wind loads (the baseline's take this tree's model, state and field as they are)."""

    def __init__(self, args):
        from pantowind import dynamics, wind

        case = dynamics.load_case(str(ROOT / CASE))
        case = dataclasses.replace(case, wind=wind.WindSettings())
        self.prep = prep = dynamics.prepare(case, mean_wind_speeds=[args.wind])
        self.dynamics = dynamics
        self.state, self.initial = prep.mean_wind[args.wind]
        start = dynamics.run_path(prep.model, prep.case.simulation, 1).start_x
        self.sim = dataclasses.replace(prep.case.simulation, end_x=start + args.length)
        duration = args.length / prep.case.train_speed
        grid = wind.LineGrid.for_catenary(prep.model, spacing=prep.case.wind.grid_spacing)
        self.field = wind.generate_field(grid, args.wind, args.intensity, args.seed,
                                         dataclasses.replace(prep.case.wind,
                                                             duration=duration + 0.1))
        self.wind = args.wind

    def run(self, pw):
        """The job with package ``pw``'s ``simulate`` and ``WindLoads``."""
        dynamics = importlib.import_module(pw.__name__ + ".dynamics")
        aero = importlib.import_module(pw.__name__ + ".aerodynamics")
        p = self.prep
        loads = aero.WindLoads(p.model, self.field, self.wind, p.case.aerodynamics)
        return dynamics.simulate(self.state, p.case.pantographs, p.case.train_speed, self.sim,
                                 loads=loads, initial=self.initial)


def floor_ms(job: Job, calls: int = 200) -> tuple[float, float, dict]:
    """CPU ms of one internal-force evaluation and one skyline solve of the constant matrix
    (medians of ``calls`` timed calls each), and the batch kernels' speed-ups
    (:func:`batch_kernels`)."""
    linalg = importlib.import_module("pantowind.dynamics._linalg")
    system_mod = importlib.import_module("pantowind.dynamics._system")
    model, sim = job.prep.model, job.sim
    nm = system_mod.Newmark.of(sim)
    system = system_mod.System(model, np.asarray(job.state.q, float), sim, nm)
    solver = system.solver
    assert isinstance(solver, linalg.SkylineCholesky)
    q = np.asarray(job.state.q, float)
    f = np.zeros(model.n_dof)
    b = np.random.default_rng(0).standard_normal(system.free.size)

    def median(fn, reps=calls):
        fn()
        ts = []
        for _ in range(reps):
            t0 = time.process_time()
            fn()
            ts.append(time.process_time() - t0)
        return 1e3 * float(np.median(ts))

    fint, solve = median(lambda: model.internal_force(q, f)), median(lambda: solver.solve(b))
    return fint, solve, batch_kernels(system, solver, b, median)


def batch_kernels(system, solver, b, median) -> dict[str, dict[int, float]]:
    """The lock-step route's two shared-read kernels (``batch_kernels.py``) for K = 1, 2, 4, 8
    columns against K single calls of the package's kernels, warm (repeated calls) and cold
    (32 MB read between calls, as in a time step where the other kernels evict the factor);
    checks that each column is bitwise its single call. Returns the speed-ups per column
    ``{"solve": {K: x}, "products": {K: x}}`` against the cold single call."""
    big = np.ones(4_000_000)

    def cold(fn):
        ts = []
        for _ in range(40):
            big.sum()
            t0 = time.process_time()
            fn()
            ts.append(time.process_time() - t0)
        return 1e3 * float(np.median(ts))

    # the package's residual kernel on random vectors: its scratch then holds the work vectors
    # (xa, xv) and their block products, the reference of the bitwise check
    op, nm, residual = system.residual, system.nm, importlib.import_module(
        "pantowind.dynamics._residual")
    rng = np.random.default_rng(1)
    nf, nd = b.size, system.model.n_dof
    residual.residual_split(*op.split_arrays, *rng.standard_normal((3, nf)), nm.a0, nm.a1,
                            system.ra, system.rb, nm.opa, nm.alpha, *rng.standard_normal((2, nd)),
                            np.zeros(nf), np.empty(nf))
    xa, xv, prod1 = (a.copy() for a in op.split_arrays[5:8])
    args = (op.block_ptr, op.block_col, op.m_blocks, op.k_blocks)
    single = {"solve": (median(lambda: solver.solve(b)), cold(lambda: solver.solve(b)))}
    out = {"solve": {}, "products": {}}
    for k in (1, 2, 4, 8):
        bk = rng.standard_normal((b.size, k))
        xk = bk.copy()
        skyline_solve_cols(solver.first, solver.ptr, solver.vals, xk)
        same = all(np.array_equal(xk[:, j], solver.solve(np.ascontiguousarray(bk[:, j])))
                   for j in range(k))
        warm = median(lambda bk=bk: skyline_solve_cols(solver.first, solver.ptr, solver.vals,
                                                       bk.copy()), 50)
        cl = cold(lambda bk=bk: skyline_solve_cols(solver.first, solver.ptr, solver.vals,
                                                   bk.copy()))
        out["solve"][k] = single["solve"][1] * k / cl
        print(f"  skyline solve, {k} columns: {warm / k:.3f} ms per column warm, {cl / k:.3f} "
              f"cold = {out['solve'][k]:.2f}x the cold single solve "
              f"({single['solve'][1]:.3f} ms; warm {single['solve'][0]:.3f}); bitwise {same}")
        xak, xvk = np.repeat(xa[:, None], k, 1), np.repeat(xv[:, None], k, 1)
        pk, acck = np.empty_like(xak), np.empty((3, k))
        mass_stiffness_many(*args, xak, xvk, pk, acck)
        same = bool(np.all(pk == prod1[:, None]))
        warm = median(lambda a=xak, v=xvk, p=pk, c=acck: mass_stiffness_many(*args, a, v, p, c),
                      50)
        cl = cold(lambda a=xak, v=xvk, p=pk, c=acck: mass_stiffness_many(*args, a, v, p, c))
        if k == 1:
            single["products"] = (warm, cl)
        out["products"][k] = single["products"][1] * k / cl
        print(f"  M, K0 block products, {k} columns: {warm / k:.3f} ms per column warm, "
              f"{cl / k:.3f} cold = {out['products'][k]:.2f}x one column cold; bitwise "
              f"the package's {same}")
    return out


#: The parts of a step that K realisations in lock-step could share (one read of the matrix or
#: one pass of Python for all K): everything else is per member.
SHARED_PARTS = ("global solves + pantographs", "residual kernel (M, K0 products)",
                "tangent refreshes", "rest (Python per iteration, copies)")


def lockstep_bounds(parts_ms: dict[str, float], total: float,
                    measured: dict[str, dict[int, float]] | None) -> None:
    """Upper bounds on the lock-step route's throughput ratio for K = 1, 2, 4, 8 from the split
    of one step (``parts_ms`` CPU ms per step, ``total`` the step): ideal (every shared part
    costs 1/K per member) and with the measured per-column speed-ups of the batch kernels for
    the solves and the residual products (refreshes and Python still at 1/K)."""
    shared = {k: parts_ms.get(k, 0.0) for k in SHARED_PARTS}
    own = total - sum(shared.values())
    print(f"\nlock-step bound: shared parts {sum(shared.values()):.2f} of {total:.2f} ms per step "
          f"({', '.join(f'{k} {v:.2f}' for k, v in shared.items())}); per member {own:.2f} ms")
    for k in (1, 2, 4, 8):
        ideal = total / (own + sum(shared.values()) / k)
        line = f"  K = {k}: ideal <= {ideal:.2f}x"
        if measured is not None:
            t = own + shared[SHARED_PARTS[2]] / k + shared[SHARED_PARTS[3]] / k \
                + shared[SHARED_PARTS[0]] / measured["solve"][k] \
                + shared[SHARED_PARTS[1]] / measured["products"][k]
            line += f"; with the measured batch kernels <= {total / t:.2f}x"
        print(line)
    print(f"  K -> infinity: ideal <= {total / own:.2f}x")



def split(job: Job, measured: dict | None = None) -> None:
    """One run of this tree with the parts of a step timed (CPU ms per step): the Stepper's own
    timers, plus the residual kernel, window selection, pantograph wind, predictor and recording
    (wrapped here; the wrappers add ~1 us per call)."""
    from pantowind.aerodynamics import WindLoads
    from pantowind.dynamics import _local, _newton, _record, _residual

    spent: dict[str, float] = {}
    saved = []

    def wrap(owner, name, label):
        fn = getattr(owner, name)
        saved.append((owner, name, fn))

        def timed(*a, **k):
            t0 = time.process_time()
            out = fn(*a, **k)
            spent[label] = spent.get(label, 0.0) + time.process_time() - t0
            return out

        setattr(owner, name, timed)

    wrap(_residual, "residual_split", "residual kernel (M, K0 products)")
    wrap(_residual, "residual_increment", "residual kernel (M, K0 products)")
    wrap(_local.LocalPhase, "select", "window selection")
    wrap(WindLoads, "pantograph_wind", "wind at the pantographs")
    wrap(_newton.Stepper, "predict", "predictor (incl. refreshes)")
    wrap(_newton.Stepper, "finish", "step update")
    wrap(_record.Recorder, "record", "recording")
    try:
        import pantowind
        res = job.run(pantowind)
    finally:
        for owner, name, fn in saved:
            setattr(owner, name, fn)
    s = res.solver
    n = s["n_steps"]
    total = 1e3 * s["cpu_time_s"] / n
    parts = {"internal forces (global)": s["internal_force_time_s"],
             "wind loads + contact (global)": s["contact_and_loads_time_s"],
             "global solves + pantographs": s["solve_time_s"],
             "local phase (windows, hot cells)": s["local_phase_time_s"],
             "tangent refreshes": s["tangent_refresh_time_s"]}
    spent["predictor (incl. refreshes)"] -= s["tangent_refresh_time_s"]
    parts |= spent
    print(f"\nsplit of a windy step (this tree, one run): {total:.2f} CPU ms per step, "
          f"{s['newton_iterations_mean']:.2f} it./step, {s['tangent_refreshes']} refreshes, "
          f"{s['local_window_setups']} window set-ups")
    for k, v in parts.items():
        ms = 1e3 * v / n
        print(f"  {k:38s} {ms:6.2f} ms  {100 * ms / total:5.1f} %")
    rest = total - sum(1e3 * v / n for v in parts.values())
    print(f"  {'rest (Python per iteration, copies)':38s} {rest:6.2f} ms  "
          f"{100 * rest / total:5.1f} %")
    parts_ms = {k: 1e3 * v / n for k, v in parts.items()}
    parts_ms["rest (Python per iteration, copies)"] = rest
    lockstep_bounds(parts_ms, total, measured)


def factor_ms(job: Job, trees: dict) -> None:
    """CPU ms of the skyline refactorisation of a tangent refresh (``skyline_factor`` of each
    tree on the same profile and values; median of 15 calls) and whether the factors agree
    bitwise."""
    from pantowind.dynamics import _refresh, _system

    model, sim = job.prep.model, job.sim
    nm = _system.Newmark.of(sim)
    q = np.asarray(job.state.q, float)
    system = _system.System(model, q, sim, nm)
    tr = _refresh.TangentRefresh(model, system.d_mat, nm.opa)
    base = np.empty_like(tr.base)
    _refresh._profile_values(tr.base, tr.pos, tr.src, model.tangent_values(q), tr.opa, base)
    out = {}
    for label, pw in trees.items():
        fn = importlib.import_module(pw.__name__ + ".dynamics._kernels").skyline_factor
        ts = []
        for _ in range(16):
            v = base.copy()
            t0 = time.process_time()
            fn(tr.first, tr.ptr, v)
            ts.append(time.process_time() - t0)
        out[label] = (v, 1e3 * float(np.median(ts[1:])))
    line = ", ".join(f"{k} {t:.2f} ms" for k, (_, t) in out.items())
    factors = [v for v, _ in out.values()]
    same = all(np.array_equal(factors[0], f) for f in factors[1:])
    print(f"skyline refactorisation (refresh), CPU ms, median of 15: {line}; bitwise equal: "
          f"{same}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--length", type=float, default=300.0, help="m of pantograph travel")
    ap.add_argument("--wind", type=float, default=30.0, help="mean crosswind U [m/s]")
    ap.add_argument("--intensity", type=float, default=0.25)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--split", action="store_true", help="also time the parts of a step")
    ap.add_argument("--baseline", default="cc97bc5",
                    help="git revision of the baseline package ('none': no baseline)")
    args = ap.parse_args()

    import platform
    print(f"python {platform.python_version()}, numpy {np.__version__}; "
          f"{args.wind:g} m/s, {100 * args.intensity:g} %, seed {args.seed}, {args.length:g} m")
    job = Job(args)
    trees = {"this tree": import_tree(None)}
    if args.baseline.lower() != "none":
        trees[f"baseline {args.baseline}"] = import_tree(args.baseline)
    h = job.sim.time_step
    print("floor parts (CPU ms, median of 200 calls):")
    fint, solve, measured = floor_ms(job)
    floor = fint + solve
    print(f"floor: internal force {fint:.3f} ms + skyline solve {solve:.3f} ms = {floor:.3f} "
          f"CPU ms per step = {h / (1e-3 * floor):.2f} simulated s per CPU s")

    factor_ms(job, trees)
    ms: dict[str, list[float]] = {k: [] for k in trees}
    results = {}
    for rep in range(args.repeats + 1):  # the first round compiles and warms up, not counted
        order = list(trees.items())
        for label, pw in order[::-1] if rep % 2 else order:  # alternate who runs first
            res = job.run(pw)
            s = res.solver
            step = 1e3 * s["cpu_time_s"] / s["n_steps"]
            results[label] = res
            if rep == 0:
                continue
            ms[label].append(step)
            print(f"  {label}: {step:.2f} CPU ms per step, {h / (1e-3 * step):.3f} simulated s "
                  f"per CPU s, {s['newton_iterations_mean']:.2f} it./step, "
                  f"{s['tangent_refreshes']} refreshes")
    print("\nmedian over the repeats (min-max):")
    for label, v in ms.items():
        m = float(np.median(v))
        print(f"  {label}: {m:.2f} ({min(v):.2f}-{max(v):.2f}) CPU ms per step = "
              f"{h / (1e-3 * m):.3f} simulated s per CPU s; fraction of the floor "
              f"{floor / m:.2f}; CPU s per simulated s {1e-3 * m / h:.2f}")
    if args.split:
        split(job, measured)
    if len(trees) == 2:
        base = next(k for k in trees if k != "this tree")
        pairs = [b / a for a, b in zip(ms["this tree"], ms[base], strict=True)]
        print(f"  this tree / baseline throughput: {np.median(pairs):.3f} "
              f"(pairs {min(pairs):.3f}-{max(pairs):.3f})")
        a, b = results["this tree"], results[base]
        dfc = float(np.max(np.abs(np.asarray(a.contact_force) - np.asarray(b.contact_force))))
        dz = float(np.max(np.abs(np.asarray(a.head_z) - np.asarray(b.head_z))))
        print(f"  max |difference| this tree - baseline: contact force {dfc:.3g} N, head "
              f"height {dz:.3g} m")


if __name__ == "__main__":
    main()
