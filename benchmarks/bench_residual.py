"""Benchmark of the time step's residual kernels, CSR (``_kernels``) vs symmetric 3x3 block
storage (``_residual``), in the same process on the real free-DOF matrices.

The matrices are those of ``simulate``: M and K0 = tangent stiffness at the static state,
restricted to the free DOFs (chengdu-chongqing: 39,417 free DOFs, 234,511 + 711,331 nonzeros).
The vector inputs are random with the magnitudes of a time step (h = 1 ms, HHT alpha = -0.05,
the model's Rayleigh coefficients). Times are CPU seconds of this process
(``time.process_time``, best of several repeats: a background campaign may share the machine),
numba compilation excluded. Also printed: the largest difference new vs old relative to the
summed magnitudes of each entry's terms (rounding only: expect ~1e-16).

With ``--end-to-end LENGTH`` it then runs ``simulate`` (sss400-cc378 at 378 km/h, dt 1 ms, LENGTH
metres from 25 m after the first support) alternately with the CSR and the block kernels (twice
each, after a warm-up) and prints CPU ms per step and the largest differences of the recorded
histories. Whatever ``simulate.py`` does by itself: if it calls ``_residual`` (through
``ResidualOperator``) the CSR runs make the operator raise ``ValueError`` (its CSR fallback); if
it calls only ``_kernels``, the block runs replace ``kern.residual_split``/``residual_increment``
by wrappers that build a ``ResidualOperator`` from the CSR arrays on the first call.

Run: ``.venv/bin/python benchmarks/bench_residual.py [--preset chengdu-chongqing]
[--end-to-end 100]``
"""

from __future__ import annotations

import argparse
import os
import platform
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
from numba import njit  # noqa: E402

_U = np.uint64


# ------------------------------------------------------------------ second baseline
@njit(cache=True, error_model="numpy")
def csr_unsigned_split(m_ptr, m_idx, m_data, k_ptr, k_idx, k_data, free, delta, a_hat, v_hat, a0,
                       a1, ray_a, ray_b, opa, alpha, f_int, f_ext, g_prev, work_a, work_v, out):
    """``_kernels.residual_split`` with every index cast to unsigned (no wraparound test): the
    CSR storage kept, to separate the gain of the block storage from that of the indices."""
    n = free.shape[0]
    for j in range(n):
        v = a1 * delta[_U(j)] + v_hat[_U(j)]
        work_a[_U(j)] = a0 * delta[_U(j)] + a_hat[_U(j)] + opa * ray_a * v
        work_v[_U(j)] = opa * ray_b * v
    rmax = 0.0
    for i in range(n):
        acc = 0.0
        for k in range(m_ptr[_U(i)], m_ptr[_U(i + 1)]):
            acc += m_data[_U(k)] * work_a[_U(m_idx[_U(k)])]
        for k in range(k_ptr[_U(i)], k_ptr[_U(i + 1)]):
            acc += k_data[_U(k)] * work_v[_U(k_idx[_U(k)])]
        g = _U(free[_U(i)])
        r = acc + opa * (f_int[g] - f_ext[g]) - alpha * g_prev[_U(i)]
        out[_U(i)] = r
        if not np.isfinite(r):
            return np.inf
        if abs(r) > rmax:
            rmax = abs(r)
    return rmax


@njit(cache=True, error_model="numpy")
def csr_unsigned_increment(m_ptr, m_idx, m_data, free, corr, c_m, scale, opa, f_int, f_int_old,
                           f_ext, f_ext_old, r):
    """``_kernels.residual_increment`` with unsigned indices (see above)."""
    n = free.shape[0]
    rmax = 0.0
    for i in range(n):
        acc = 0.0
        for k in range(m_ptr[_U(i)], m_ptr[_U(i + 1)]):
            acc += m_data[_U(k)] * corr[_U(m_idx[_U(k)])]
        g = _U(free[_U(i)])
        df = f_int[g] - f_int_old[g] - f_ext[g] + f_ext_old[g]
        val = scale * (r[_U(i)] + c_m * acc) + opa * df
        r[_U(i)] = val
        if not np.isfinite(val):
            return np.inf
        if abs(val) > rmax:
            rmax = abs(val)
    return rmax


def _best(fn, calls: int, repeats: int) -> float:
    """Best CPU ms per call over ``repeats`` batches of ``calls`` calls."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        for _ in range(calls):
            fn()
        best = min(best, (time.process_time() - t0) / calls)
    return 1e3 * best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="chengdu-chongqing")
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--end-to-end", type=float, default=0.0, metavar="LENGTH",
                        help="also time simulate() over LENGTH m with CSR vs block kernels")
    args = parser.parse_args()

    from pantowind.catenary import build_model, find_static_state, load_design
    from pantowind.dynamics import _kernels as kern
    from pantowind.dynamics._residual import (
        ResidualOperator,
        residual_increment,
        residual_split,
    )

    t0 = time.process_time()
    model = build_model(load_design(args.preset))
    state = find_static_state(model)
    free = np.asarray(model.free_dofs, dtype=np.int64)
    # as simulate builds them
    m_csr = sp.csr_matrix(sp.csr_matrix(model.mass)[free][:, free])
    m_csr.sum_duplicates()
    k_csr = sp.csr_matrix(sp.csr_matrix(model.tangent_stiffness(state.q))[free][:, free])
    k_csr.sum_duplicates()
    m_ptr, m_idx = m_csr.indptr.astype(np.int32), m_csr.indices.astype(np.int32)
    k_ptr, k_idx = k_csr.indptr.astype(np.int32), k_csr.indices.astype(np.int32)
    t_model = time.process_time() - t0
    t0 = time.process_time()
    op = ResidualOperator(m_csr, k_csr, free)
    t_op = time.process_time() - t0

    n, n_dof = free.size, model.n_dof
    rng = np.random.default_rng(0)
    alpha = -0.05
    opa = 1.0 + alpha
    beta = 0.25 * (1.0 - alpha) ** 2
    gamma = 0.5 - alpha
    h = 1e-3
    a0, a1 = 1.0 / (beta * h * h), gamma / (beta * h)
    ra, rb = float(model.rayleigh_alpha), float(model.rayleigh_beta)
    delta = 1e-5 * rng.standard_normal(n)
    a_hat = rng.standard_normal(n)
    v_hat = 0.1 * rng.standard_normal(n)
    g_prev = 10.0 * rng.standard_normal(n)
    f_int, f_ext, f_int_old, f_ext_old = (1e3 * rng.standard_normal(n_dof) for _ in range(4))
    corr = 1e-6 * rng.standard_normal(n)
    r0 = 10.0 * rng.standard_normal(n)
    c_m = a0 + opa * a1 * ra
    c_k = opa * a1 * rb + opa
    scale = opa / c_k
    work_a, work_v = np.empty(n), np.empty(n)
    out_old, out_new = np.empty(n), np.empty(n)
    r_old, r_new = r0.copy(), r0.copy()

    def split_old():
        return kern.residual_split(m_ptr, m_idx, m_csr.data, k_ptr, k_idx, k_csr.data, free,
                                   delta, a_hat, v_hat, a0, a1, ra, rb, opa, alpha, f_int, f_ext,
                                   g_prev, work_a, work_v, out_old)

    def split_new():
        return residual_split(*op.split_arrays, delta, a_hat, v_hat, a0, a1, ra, rb, opa, alpha,
                              f_int, f_ext, g_prev, out_new)

    # the increment updates r in place; from r0 each time for the comparison, as is for timing
    def inc_old():
        return kern.residual_increment(m_ptr, m_idx, m_csr.data, free, corr, c_m, scale, opa,
                                       f_int, f_int_old, f_ext, f_ext_old, r_old)

    def inc_new():
        return residual_increment(*op.increment_arrays, corr, c_m, scale, opa, f_int, f_int_old,
                                  f_ext, f_ext_old, r_new)

    def split_u():
        return csr_unsigned_split(m_ptr, m_idx, m_csr.data, k_ptr, k_idx, k_csr.data, free,
                                  delta, a_hat, v_hat, a0, a1, ra, rb, opa, alpha, f_int, f_ext,
                                  g_prev, work_a, work_v, out_u)

    def inc_u():
        return csr_unsigned_increment(m_ptr, m_idx, m_csr.data, free, corr, c_m, scale, opa,
                                      f_int, f_int_old, f_ext, f_ext_old, r_u)

    out_u, r_u = np.empty(n), r0.copy()
    split_u(), inc_u()
    rs_old, rs_new = split_old(), split_new()
    ri_old, ri_new = inc_old(), inc_new()  # also compiles
    a = a0 * delta + a_hat
    v = a1 * delta + v_hat
    size_s = (abs(m_csr) @ np.abs(a + opa * ra * v) + opa * rb * (abs(k_csr) @ np.abs(v))
              + opa * (np.abs(f_int[free]) + np.abs(f_ext[free])) + abs(alpha) * np.abs(g_prev))
    size_i = scale * (np.abs(r0) + c_m * (abs(m_csr) @ np.abs(corr))) + opa * (
        np.abs(f_int[free]) + np.abs(f_int_old[free]) + np.abs(f_ext[free])
        + np.abs(f_ext_old[free]))
    d_split = np.max(np.abs(out_new - out_old) / size_s)
    d_inc = np.max(np.abs(r_new - r_old) / size_i)

    csr_mb = (m_csr.data.nbytes + k_csr.data.nbytes + m_idx.nbytes + k_idx.nbytes
              + m_ptr.nbytes + k_ptr.nbytes) / 1e6
    cpu = "?"
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if "model name" in line)
    except (OSError, StopIteration):
        pass
    print(f"# bench_residual  {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}  {cpu}, "
          f"{os.cpu_count()} CPUs, python {platform.python_version()}")
    print(f"preset {args.preset}: {n} free DOFs, M {m_csr.nnz} nnz, K0 {k_csr.nnz} nnz "
          f"(model + static state {t_model:.1f} s CPU)")
    print(f"storage: CSR {csr_mb:.2f} MB; blocks {op.block_col.size} (upper, 3x3) "
          f"{op.nbytes / 1e6:.2f} MB; ResidualOperator built in {1e3 * t_op:.0f} ms CPU")
    print(f"return values: split {rs_old:.9e} / {rs_new:.9e}, increment {ri_old:.9e} / "
          f"{ri_new:.9e}")
    print(f"max |new - old| / summed magnitudes: split {d_split:.1e}, increment {d_inc:.1e}")
    print(f"CPU ms per call (best of {args.repeats} x {args.calls}); old = _kernels (CSR), "
          f"csr-u = the same CSR with unsigned indices, new = _residual (blocks):")
    for name, old, uns, new in (("residual_split", split_old, split_u, split_new),
                                ("residual_increment", inc_old, inc_u, inc_new)):
        t_old = _best(old, args.calls, args.repeats)
        t_uns = _best(uns, args.calls, args.repeats)
        t_new = _best(new, args.calls, args.repeats)
        print(f"  {name:20s} old {t_old:7.3f}  csr-u {t_uns:7.3f}  new {t_new:7.3f}  "
              f"(old/new {t_old / t_new:.2f}x)")
    if args.end_to_end > 0.0:
        _end_to_end(state, args.end_to_end)


def _end_to_end(state, length: float) -> None:
    import importlib

    from pantowind.dynamics import SimulationSettings, _residual, load_pantograph, simulate

    sim = importlib.import_module("pantowind.dynamics.simulate")
    kern = sim.kern
    csr_split, csr_inc = kern.residual_split, kern.residual_increment
    block_op = _residual.ResidualOperator
    integrated = hasattr(sim, "_residual")
    ops: dict = {}

    def refuse(*_a, **_k):
        raise ValueError("CSR run of bench_residual")

    def split_wrapper(m_ptr, m_idx, m_data, k_ptr, k_idx, k_data, free, delta, a_hat, v_hat, a0,
                      a1, ra, rb, opa, alpha, f_int, f_ext, g_prev, work_a, work_v, out):
        op = ops.get(id(m_data))
        if op is None:
            n = free.size
            op = block_op(sp.csr_matrix((m_data, m_idx, m_ptr), shape=(n, n)),
                          sp.csr_matrix((k_data, k_idx, k_ptr), shape=(n, n)), free)
            ops.clear()
            ops[id(m_data)] = op
        return _residual.residual_split(*op.split_arrays, delta, a_hat, v_hat, a0, a1, ra, rb,
                                        opa, alpha, f_int, f_ext, g_prev, out)

    def inc_wrapper(m_ptr, m_idx, m_data, free, corr, c_m, scale, opa, f_int, f_int_old, f_ext,
                    f_ext_old, r):
        op = ops[id(m_data)]  # a split always comes first in a step
        return _residual.residual_increment(*op.increment_arrays, corr, c_m, scale, opa, f_int,
                                            f_int_old, f_ext, f_ext_old, r)

    def use(mode: str) -> None:
        kern.residual_split, kern.residual_increment = csr_split, csr_inc
        _residual.ResidualOperator = block_op
        if mode == "csr" and integrated:
            _residual.ResidualOperator = refuse
        elif mode == "blocks" and not integrated:
            kern.residual_split, kern.residual_increment = split_wrapper, inc_wrapper

    model = state.model
    settings = SimulationSettings()
    x0 = float(sorted(model.support_x)[0]) + 25.0
    settings.start_x, settings.end_x = x0, x0 + length
    warm = SimulationSettings(**{**settings.__dict__, "end_x": x0 + 5.0})
    pantograph = load_pantograph("sss400-cc378")
    speed = 378.0 / 3.6
    print(f"end to end: simulate over {length:g} m at 378 km/h, dt {settings.time_step:g} s "
          f"(simulate.py {'calls' if integrated else 'does not call'} _residual)")
    first = {}
    try:
        for mode in ("csr", "blocks", "csr", "blocks"):
            use(mode)
            simulate(state, [pantograph], speed, warm)
            t0 = time.process_time()
            res = simulate(state, [pantograph], speed, settings)
            cpu = time.process_time() - t0
            s = res.solver
            print(f"  {mode:6s} CPU {cpu:6.2f} s, {s['n_steps']} steps, "
                  f"{1e3 * cpu / s['n_steps']:.2f} ms per step, "
                  f"{s['newton_iterations_mean']:.3f} Newton it./step, storage "
                  f"{res.attrs.get('residual_storage', '-')}")
            first.setdefault(mode, res)
    finally:
        use("csr")
        _residual.ResidualOperator = block_op
    a, b = first["csr"], first["blocks"]
    for name in ("contact_force", "head_z", "support_uplift"):
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        print(f"  {name}: max |blocks - csr| {np.max(np.abs(x - y)):.2e} (max |csr| "
              f"{np.max(np.abs(x)):.4g})")


if __name__ == "__main__":
    main()
