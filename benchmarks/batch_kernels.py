"""Experiments of the lock-step batch route (not used by the package): the two full-line kernels
whose matrix reads K realisations in lock-step could share, written for K columns at once.

* :func:`skyline_solve_cols`: ``A^-1 X`` for ``X`` (n, K) with the factor of
  ``pantowind.dynamics._kernels.skyline_factor``, node blocks of six rows as in the package's
  ``skyline_solve``, each block's factor rows read once for all K columns; every column receives
  its terms in the same order as the single solve, so each column is bitwise its single solve.
* :func:`mass_stiffness_many`: the block products of ``pantowind.dynamics._residual.
  residual_split`` (``M X_a + K0 X_v`` in symmetric 3x3 block storage) for K columns; each column
  bitwise the single kernel's product.

``benchmarks/bench_throughput.py`` times them against K single calls and checks the columns.
Both restate the package kernels' arithmetic on purpose (a K-column pass cannot call the
single-column kernel and still read the matrix once); the bitwise check ties them to it.
"""

from __future__ import annotations

from numba import njit

from pantowind.numerics import UINDEX as U


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def mass_stiffness_many(block_ptr, block_col, m_blocks, k_blocks, xa, xv, prod, acc):
    """``prod = M xa + K0 xv`` for (3 n_groups, K) C-contiguous ``xa``, ``xv``, ``prod`` (the
    block loop of ``residual_split`` with the same terms in the same order per column); ``acc``
    (3, K) scratch."""
    ng = block_ptr.shape[0] - 1
    m = xa.shape[1]
    for p in range(prod.shape[0]):
        for c in range(m):
            prod[U(p), U(c)] = 0.0
    for g in range(ng):
        b0 = U(block_ptr[U(g)])
        b1 = U(block_ptr[U(g + 1)])
        pg = U(3 * g)
        mm = m_blocks[b0]
        q = U(9) * b0
        k0 = k_blocks[q]
        k1 = k_blocks[q + U(1)]
        k2 = k_blocks[q + U(2)]
        k3 = k_blocks[q + U(3)]
        k4 = k_blocks[q + U(4)]
        k5 = k_blocks[q + U(5)]
        k6 = k_blocks[q + U(6)]
        k7 = k_blocks[q + U(7)]
        k8 = k_blocks[q + U(8)]
        for c in range(m):
            cc = U(c)
            xv0 = xv[pg, cc]
            xv1 = xv[pg + U(1), cc]
            xv2 = xv[pg + U(2), cc]
            acc[0, cc] = prod[pg, cc] + mm * xa[pg, cc] + k0 * xv0 + k1 * xv1 + k2 * xv2
            acc[1, cc] = prod[pg + U(1), cc] + mm * xa[pg + U(1), cc] + k3 * xv0 + k4 * xv1 \
                + k5 * xv2
            acc[2, cc] = prod[pg + U(2), cc] + mm * xa[pg + U(2), cc] + k6 * xv0 + k7 * xv1 \
                + k8 * xv2
        for b in range(b0 + U(1), b1):
            mm = m_blocks[b]
            q = U(9) * b
            k0 = k_blocks[q]
            k1 = k_blocks[q + U(1)]
            k2 = k_blocks[q + U(2)]
            k3 = k_blocks[q + U(3)]
            k4 = k_blocks[q + U(4)]
            k5 = k_blocks[q + U(5)]
            k6 = k_blocks[q + U(6)]
            k7 = k_blocks[q + U(7)]
            k8 = k_blocks[q + U(8)]
            pj = U(3) * U(block_col[b])
            for c in range(m):
                cc = U(c)
                jv0 = xv[pj, cc]
                jv1 = xv[pj + U(1), cc]
                jv2 = xv[pj + U(2), cc]
                acc[0, cc] += mm * xa[pj, cc] + k0 * jv0 + k1 * jv1 + k2 * jv2
                acc[1, cc] += mm * xa[pj + U(1), cc] + k3 * jv0 + k4 * jv1 + k5 * jv2
                acc[2, cc] += mm * xa[pj + U(2), cc] + k6 * jv0 + k7 * jv1 + k8 * jv2
                xa0 = xa[pg, cc]
                xa1 = xa[pg + U(1), cc]
                xa2 = xa[pg + U(2), cc]
                xg0 = xv[pg, cc]
                xg1 = xv[pg + U(1), cc]
                xg2 = xv[pg + U(2), cc]
                prod[pj, cc] += mm * xa0 + k0 * xg0 + k3 * xg1 + k6 * xg2
                prod[pj + U(1), cc] += mm * xa1 + k1 * xg0 + k4 * xg1 + k7 * xg2
                prod[pj + U(2), cc] += mm * xa2 + k2 * xg0 + k5 * xg1 + k8 * xg2
        for c in range(m):
            cc = U(c)
            prod[pg, cc] = acc[0, cc]
            prod[pg + U(1), cc] = acc[1, cc]
            prod[pg + U(2), cc] = acc[2, cc]


@njit(cache=True, error_model="numpy")
def _forward_cols(first, ptr, vals, x):
    """Forward substitution for the columns of ``x`` (n, K): per node block, the columns one
    after the other with scalar running sums (the block's factor rows stay in L1 between them)."""
    n = first.shape[0]
    m = x.shape[1]
    i = 0
    while i < n:
        f = first[U(i)]
        same = i + 5 < n
        if same:
            for r in range(1, 6):
                if first[U(i + r)] != f:
                    same = False
        if same:
            w = i - f
            base = ptr[U(i)]
            p1 = ptr[U(i + 1)] - f
            p2 = ptr[U(i + 2)] - f
            p3 = ptr[U(i + 3)] - f
            p4 = ptr[U(i + 4)] - f
            p5 = ptr[U(i + 5)] - f
            p0 = base - f
            for c in range(m):
                cc = U(c)
                a0 = x[U(i), cc]
                a1 = x[U(i + 1), cc]
                a2 = x[U(i + 2), cc]
                a3 = x[U(i + 3), cc]
                a4 = x[U(i + 4), cc]
                a5 = x[U(i + 5), cc]
                for o in range(w):
                    xk = x[U(f + o), cc]
                    q = base + o
                    a0 -= vals[U(q)] * xk
                    a1 -= vals[U(q + w + 1)] * xk
                    a2 -= vals[U(q + 2 * w + 3)] * xk
                    a3 -= vals[U(q + 3 * w + 6)] * xk
                    a4 -= vals[U(q + 4 * w + 10)] * xk
                    a5 -= vals[U(q + 5 * w + 15)] * xk
                x0 = a0 / vals[U(p0 + i)]
                x[U(i), cc] = x0
                a1 -= vals[U(p1 + i)] * x0
                x1 = a1 / vals[U(p1 + i + 1)]
                x[U(i + 1), cc] = x1
                a2 -= vals[U(p2 + i)] * x0
                a2 -= vals[U(p2 + i + 1)] * x1
                x2 = a2 / vals[U(p2 + i + 2)]
                x[U(i + 2), cc] = x2
                a3 -= vals[U(p3 + i)] * x0
                a3 -= vals[U(p3 + i + 1)] * x1
                a3 -= vals[U(p3 + i + 2)] * x2
                x3 = a3 / vals[U(p3 + i + 3)]
                x[U(i + 3), cc] = x3
                a4 -= vals[U(p4 + i)] * x0
                a4 -= vals[U(p4 + i + 1)] * x1
                a4 -= vals[U(p4 + i + 2)] * x2
                a4 -= vals[U(p4 + i + 3)] * x3
                x4 = a4 / vals[U(p4 + i + 4)]
                x[U(i + 4), cc] = x4
                a5 -= vals[U(p5 + i)] * x0
                a5 -= vals[U(p5 + i + 1)] * x1
                a5 -= vals[U(p5 + i + 2)] * x2
                a5 -= vals[U(p5 + i + 3)] * x3
                a5 -= vals[U(p5 + i + 4)] * x4
                x[U(i + 5), cc] = a5 / vals[U(p5 + i + 5)]
            i += 6
        else:
            pi = ptr[U(i)] - f
            for c in range(m):
                cc = U(c)
                a = x[U(i), cc]
                for k in range(f, i):
                    a -= vals[U(pi + k)] * x[U(k), cc]
                x[U(i), cc] = a / vals[U(pi + i)]
            i += 1


@njit(cache=True, error_model="numpy")
def _backward_cols(first, ptr, vals, x):
    """Backward substitution for the columns of ``x`` (n, K), per node block the columns one
    after the other with scalar values (as :func:`_forward_cols`)."""
    m = x.shape[1]
    i = first.shape[0] - 1
    while i >= 0:
        f = first[U(i)]
        same = i >= 5
        if same:
            for r in range(1, 6):
                if first[U(i - r)] != f:
                    same = False
        if same:
            r = i - 5
            p0 = ptr[U(r)] - f
            p1 = ptr[U(r + 1)] - f
            p2 = ptr[U(r + 2)] - f
            p3 = ptr[U(r + 3)] - f
            p4 = ptr[U(r + 4)] - f
            p5 = ptr[U(r + 5)] - f
            w = r - f
            base = ptr[U(r)]
            for c in range(m):
                cc = U(c)
                x5 = x[U(r + 5), cc] / vals[U(p5 + r + 5)]
                x[U(r + 5), cc] = x5
                t = x[U(r + 4), cc] - vals[U(p5 + r + 4)] * x5
                x4 = t / vals[U(p4 + r + 4)]
                x[U(r + 4), cc] = x4
                t = x[U(r + 3), cc] - vals[U(p5 + r + 3)] * x5
                t -= vals[U(p4 + r + 3)] * x4
                x3 = t / vals[U(p3 + r + 3)]
                x[U(r + 3), cc] = x3
                t = x[U(r + 2), cc] - vals[U(p5 + r + 2)] * x5
                t -= vals[U(p4 + r + 2)] * x4
                t -= vals[U(p3 + r + 2)] * x3
                x2 = t / vals[U(p2 + r + 2)]
                x[U(r + 2), cc] = x2
                t = x[U(r + 1), cc] - vals[U(p5 + r + 1)] * x5
                t -= vals[U(p4 + r + 1)] * x4
                t -= vals[U(p3 + r + 1)] * x3
                t -= vals[U(p2 + r + 1)] * x2
                x1 = t / vals[U(p1 + r + 1)]
                x[U(r + 1), cc] = x1
                t = x[U(r), cc] - vals[U(p5 + r)] * x5
                t -= vals[U(p4 + r)] * x4
                t -= vals[U(p3 + r)] * x3
                t -= vals[U(p2 + r)] * x2
                t -= vals[U(p1 + r)] * x1
                x0 = t / vals[U(p0 + r)]
                x[U(r), cc] = x0
                for o in range(w - 1, -1, -1):
                    q = base + o
                    k = U(f + o)
                    t = x[k, cc] - vals[U(q + 5 * w + 15)] * x5
                    t -= vals[U(q + 4 * w + 10)] * x4
                    t -= vals[U(q + 3 * w + 6)] * x3
                    t -= vals[U(q + 2 * w + 3)] * x2
                    t -= vals[U(q + w + 1)] * x1
                    x[k, cc] = t - vals[U(q)] * x0
            i -= 6
        else:
            pi = ptr[U(i)] - f
            for c in range(m):
                cc = U(c)
                xi = x[U(i), cc] / vals[U(pi + i)]
                x[U(i), cc] = xi
                for k in range(i - 1, f - 1, -1):
                    x[U(k), cc] -= vals[U(pi + k)] * xi
            i -= 1


@njit(cache=True)
def skyline_solve_cols(first, ptr, vals, x):
    """``A^-1 X`` in place for ``x`` (n, K) C-contiguous, each node block's factor rows read
    from memory once for all K columns (:func:`_forward_cols`, :func:`_backward_cols`)."""
    _forward_cols(first, ptr, vals, x)
    _backward_cols(first, ptr, vals, x)
