"""Numba kernels of the quasi-steady wire loads (paper Eqs. 13-18, with U_r^2 in Eq. 16).

Plain arrays only; the Python layer (:mod:`._loads`) prepares them. Conventions:

* global axes x along the track, y across (mean wind towards +y), z up;
* wind at a point = (v, U + u, w) with the gusts (u along the wind, v along +x, w up);
* beam elements: ANCF cubic Hermite (Eq. 3) on DOFs [r_i, r'_i, r_j, r'_j] (12 values);
* droppers: straight two-node elements on DOFs [r_i, r_j] (6 values), linear interpolation;
* coefficient curves ``c``: kind 0 polynomial (Horner on ``poly[c]``) or 1 table (``tab_x[c]``,
  ``tab_y[c]`` first ``tab_n[c]`` entries), argument clamped to ``[bmin[c], bmax[c]]``;
  section set ``s`` uses curve ``2 s`` for C_D and ``2 s + 1`` for C_L; set ``-1`` means a round
  wire with the element's constant C_D and C_L = 0.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..ancf import hermite, hermite_dxi
from ..numerics import UINDEX as _U


@njit(cache=True, error_model="numpy")
def gusts_at_time(velocity_by_time, k, a, out):
    """Linear interpolation in time of the gust field: ``out[p, c]`` between
    ``velocity_by_time[k, p, c]`` and ``velocity_by_time[k + 1, p, c]``.

    velocity_by_time : (nt, n_points, 3) m/s (u, v, w), time-major so that the two samples are
    two contiguous blocks; k : index with time[k] <= t; a : weight of k+1. out : (n_points, 3)
    written.
    """
    n_points = velocity_by_time.shape[1]
    k1 = min(k + 1, velocity_by_time.shape[0] - 1)
    for p in range(n_points):
        for c in range(3):
            out[p, c] = (1.0 - a) * velocity_by_time[k, p, c] + a * velocity_by_time[k1, p, c]


@njit(cache=True, error_model="numpy")
def layer_stencil(xs, idx, x, i0, i1, wx):
    """Linear interpolation in x on one layer: for each ``x[k]`` (clipped to the layer's ends
    ``xs[0]``, ``xs[-1]``; ``xs`` ascending, at least 2 points) the point indices ``i0[k]``,
    ``i1[k]`` (from ``idx``) of its interval and the weight ``wx[k]`` of ``i1``."""
    n = xs.shape[0]
    for k in range(x.shape[0]):
        xc = min(max(x[k], xs[0]), xs[n - 1])
        j = min(max(np.searchsorted(xs, xc, side="right"), 1), n - 1)
        wx[k] = (xc - xs[j - 1]) / (xs[j] - xs[j - 1])
        i0[k] = idx[j - 1]
        i1[k] = idx[j]


# atan(z) = z + z w P(w), w = z^2, |z| <= tan(pi/8): P is our degree-10 Chebyshev fit (numpy
# Chebyshev.fit at 400 Chebyshev nodes of [0, tan^2(pi/8)] to the Taylor series summed to 60
# terms, converted to powers of w); |error of w P| < 7e-17 on the interval.
_TAN_PI_8 = 0.41421356237309503


@njit(cache=True, inline="always", error_model="numpy")
def _atan2_right(y, x):
    """atan2(y, x) [rad] for x >= 0 (the right half plane), branch-free so that it vectorises.

    Reduction: r = min(|y|, x) / max(|y|, x) in [0, 1]; atan(r) = pi/4 + atan((r - 1) / (r + 1))
    for r > tan(pi/8); atan(|y| / x) = pi/2 - atan(x / |y|) for |y| > x. Within 2 ulp of libm's
    atan2 (tests/aerodynamics/test_wire_load_kernel_equivalence.py); (0, 0) gives 0.
    """
    ay = abs(y)
    big = ay > x
    hi = ay if big else x
    lo = x if big else ay
    red = lo > _TAN_PI_8 * hi
    z = (lo - hi if red else lo) / (lo + hi if red else hi)
    w = z * z
    w2 = w * w
    w4 = w2 * w2
    w8 = w4 * w4
    p = (
        (-0.3333333333333334 + 0.19999999999996024 * w)
        + w2 * (-0.14285714284843742 + 0.11111111032103652 * w)
        + w4
        * (
            (-0.09090905316696944 + 0.07692201027690912 * w)
            + w2 * (-0.06664768000910823 + 0.05860402850015298 * w)
        )
        + w8 * ((-0.050973116415872606 + 0.03957510802501997 * w) + w2 * -0.019597512984182705)
    )
    a = z + z * (w * p)
    if red:
        a = (0.7853981633974483 - a) if big else (0.7853981633974483 + a)
    elif big:
        a = 1.5707963267948966 - a
    if hi == 0.0:
        a = 0.0
    return -a if y < 0.0 else a



@njit(cache=True, inline="always", error_model="numpy")
def _gust_at(gust, i0, i1, wx, c):
    """Gust component ``c`` linear between grid points i0 and i1 (weight ``wx`` of i1) [m/s]."""
    return (1.0 - wx) * gust[i0, c] + wx * gust[i1, c]


@njit(cache=True, inline="always", error_model="numpy")
def _section_up(tx, ty, tz, ey0, ey1, ey2):
    """The section's "up" axis e_z = t x e_y (Eq. 13) of the unit axis t and the side axis e_y."""
    return ty * ey2 - tz * ey1, tz * ey0 - tx * ey2, tx * ey1 - ty * ey0


# Beams per batch of add_wire_loads: its scratch (~25 arrays of 3 x 64 doubles) stays in L1/L2.
_BATCH = 64


class WireLoadArrays(NamedTuple):
    """What the wire-load kernel reads besides the state and the gusts, built once per run by
    :class:`pantowind.aerodynamics.WindLoads` (shapes in brackets; any subsets of the model's
    elements).

    mean_speed : U [m/s] along +y. half_rho : 0.5 rho [kg/m^3].
    beam_dofs (n_b, 12) int ANCF DOFs; beam_L0 (n_b,) m; beam_diameter (n_b,) m; beam_set (n_b,)
    int section set (-1 round wire); beam_cd (n_b,) round-wire C_D; beam_i0, beam_i1 (n_b, n_g)
    int and beam_wx (n_b, n_g): Gauss point g takes the gusts ``(1 - wx) gust[i0] + wx gust[i1]``
    (from the reference x of the point along its wind layer).
    drop_dofs (n_d, 6) int; drop_diameter, drop_cd (n_d,); drop_i0, drop_i1, drop_wx (n_d, n_g):
    the droppers, likewise.
    gp_xi, gp_w (n_g,): Gauss points and weights on [0, 1].
    kind, poly, bmin, bmax, tab_x, tab_y, tab_n: the coefficient curves (module docstring).
    """

    mean_speed: float
    half_rho: float
    beam_dofs: np.ndarray
    beam_L0: np.ndarray
    beam_diameter: np.ndarray
    beam_set: np.ndarray
    beam_cd: np.ndarray
    beam_i0: np.ndarray
    beam_i1: np.ndarray
    beam_wx: np.ndarray
    drop_dofs: np.ndarray
    drop_diameter: np.ndarray
    drop_cd: np.ndarray
    drop_i0: np.ndarray
    drop_i1: np.ndarray
    drop_wx: np.ndarray
    gp_xi: np.ndarray
    gp_w: np.ndarray
    kind: np.ndarray
    poly: np.ndarray
    bmin: np.ndarray
    bmax: np.ndarray
    tab_x: np.ndarray
    tab_y: np.ndarray
    tab_n: np.ndarray


@njit(cache=True, error_model="numpy")
def add_wire_loads(
    q, qdot, f, gust, mean_speed, half_rho,
    beam_dofs, beam_L0, beam_diameter, beam_set, beam_cd, beam_i0, beam_i1, beam_wx,
    drop_dofs, drop_diameter, drop_cd, drop_i0, drop_i1, drop_wx,
    gp_xi, gp_w, kind, poly, bmin, bmax, tab_x, tab_y, tab_n,
):  # fmt: skip
    """Add the consistent nodal wind loads of the wire elements into ``f`` (n_dof,) [N, N m].

    q, qdot : (n_dof,) positions/slopes and their rates; gust : (n_points, 3) gusts (u, v, w)
    [m/s] at the current time; then the fields of a :class:`WireLoadArrays`, in its order
    (called as ``add_wire_loads(q, qdot, f, gust, *arrays)``: numba dispatches plain arguments
    faster than a named tuple, which matters for the small element subsets of the local phase).

    Beams go in runs of up to ``_BATCH`` consecutive elements of one section set, gathered into
    structure-of-arrays scratch (Gauss point x element), so that the arithmetic of a run (square
    roots and divisions included) vectorises across elements; ``atan2`` and table look-ups stay
    scalar. Every Gauss point gets the same sequence of floating-point operations as in a plain
    point-by-point loop, and ``f`` receives each element's contributions in element and
    Gauss-point order, so the result is bitwise that of a plain point-by-point loop with the same
    attack-angle function. The attack angle comes from :func:`_atan2_right` (it vectorises, within
    2 ulp of libm's ``atan2``: the loads agree with ``math.atan2`` ones to ~1e-16 relative).
    """
    n_g = gp_xi.shape[0]
    n_poly = poly.shape[1]
    # shape functions at the Gauss points; s2, s4 are L0 * P2, L0 * P4 and d1 = A1 / L0, d3 = -d1
    # per element (-A1 is 6 xi - 6 xi^2 exactly: IEEE subtraction is sign-symmetric)
    S1 = np.empty(n_g)
    P2 = np.empty(n_g)
    S3 = np.empty(n_g)
    P4 = np.empty(n_g)
    A1 = np.empty(n_g)
    D2 = np.empty(n_g)
    D4 = np.empty(n_g)
    sh = np.empty(4)
    dsh = np.empty(4)
    for g in range(n_g):
        hermite(gp_xi[g], 1.0, sh)  # unit length: the L0 factors are applied per element
        hermite_dxi(gp_xi[g], 1.0, dsh)
        S1[g] = sh[0]
        P2[g] = sh[1]
        S3[g] = sh[2]
        P4[g] = sh[3]
        A1[g] = dsh[0]
        D2[g] = dsh[1]
        D4[g] = dsh[3]
    nb = _BATCH
    X = np.empty((12, nb))  # element coordinates, X[k, j] = q[beam_dofs[e0 + j, k]]
    V = np.empty((12, nb))  # their rates
    Lb = np.empty(nb)
    HD = np.empty(nb)  # 0.5 rho D
    GU = np.empty((n_g, nb))  # gusts at the Gauss points
    GV = np.empty((n_g, nb))
    GW = np.empty((n_g, nb))
    JAC = np.empty((n_g, nb))  # |r'|
    TX = np.empty((n_g, nb))  # unit axis
    TY = np.empty((n_g, nb))
    TZ = np.empty((n_g, nb))
    NX = np.empty((n_g, nb))  # relative wind normal to the axis
    NY = np.empty((n_g, nb))
    NZ = np.empty((n_g, nb))
    UR2 = np.empty((n_g, nb))  # its square norm
    PX = np.empty((n_g, nb))  # Gauss weight x current length x load per metre
    PY = np.empty((n_g, nb))
    PZ = np.empty((n_g, nb))
    HH = np.empty(nb)  # contact-wire section frame and attack angle at one Gauss point
    EY0 = np.empty(nb)
    EY1 = np.empty(nb)
    EY2 = np.empty(nb)
    AY = np.empty(nb)
    AZ = np.empty(nb)
    SIDE = np.empty(nb)
    BETA = np.empty(nb)
    BB = np.empty(nb)
    CD = np.empty(nb)
    CL = np.empty(nb)
    n_b = beam_dofs.shape[0]
    e0 = 0
    while e0 < n_b:
        s = beam_set[_U(e0)]
        m = 1
        while m < nb and e0 + m < n_b and beam_set[_U(e0 + m)] == s:
            m += 1
        # gather
        for j in range(m):
            e = _U(e0 + j)
            uj = _U(j)
            for k in range(12):
                i = _U(beam_dofs[e, _U(k)])
                X[_U(k), uj] = q[i]
                V[_U(k), uj] = qdot[i]
            Lb[uj] = beam_L0[e]
            HD[uj] = half_rho * beam_diameter[e]
            for g in range(n_g):
                ug = _U(g)
                i0 = _U(beam_i0[e, ug])
                i1 = _U(beam_i1[e, ug])
                wx = beam_wx[e, ug]
                GU[ug, uj] = _gust_at(gust, i0, i1, wx, 0)
                GV[ug, uj] = _gust_at(gust, i0, i1, wx, 1)
                GW[ug, uj] = _gust_at(gust, i0, i1, wx, 2)
        # axis, wire velocity, relative wind normal to the axis (Eq. 17); a point with |r'| = 0
        # gives NaN here and is skipped at the scatter, as is one with no normal wind
        for g in range(n_g):
            ug = _U(g)
            s1 = S1[ug]
            p2 = P2[ug]
            s3 = S3[ug]
            p4 = P4[ug]
            a1 = A1[ug]
            d2 = D2[ug]
            d4 = D4[ug]
            for j in range(m):
                uj = _U(j)
                L0 = Lb[uj]
                s2 = L0 * p2
                s4 = L0 * p4
                d1 = a1 / L0  # d/dchi = (d/dxi) / L0
                d3 = -d1
                rp0 = d1 * X[0, uj] + d2 * X[3, uj] + d3 * X[6, uj] + d4 * X[9, uj]
                rp1 = d1 * X[1, uj] + d2 * X[4, uj] + d3 * X[7, uj] + d4 * X[10, uj]
                rp2 = d1 * X[2, uj] + d2 * X[5, uj] + d3 * X[8, uj] + d4 * X[11, uj]
                jac = math.sqrt(rp0 * rp0 + rp1 * rp1 + rp2 * rp2)
                v0 = s1 * V[0, uj] + s2 * V[3, uj] + s3 * V[6, uj] + s4 * V[9, uj]
                v1 = s1 * V[1, uj] + s2 * V[4, uj] + s3 * V[7, uj] + s4 * V[10, uj]
                v2 = s1 * V[2, uj] + s2 * V[5, uj] + s3 * V[8, uj] + s4 * V[11, uj]
                tx = rp0 / jac
                ty = rp1 / jac
                tz = rp2 / jac
                vx = GV[ug, uj] - v0
                vy = mean_speed + GU[ug, uj] - v1
                vz = GW[ug, uj] - v2
                # the axial part carries no load (independence principle / cosine law)
                va = vx * tx + vy * ty + vz * tz
                nx = vx - va * tx
                ny = vy - va * ty
                nz = vz - va * tz
                JAC[ug, uj] = jac
                TX[ug, uj] = tx
                TY[ug, uj] = ty
                TZ[ug, uj] = tz
                NX[ug, uj] = nx
                NY[ug, uj] = ny
                NZ[ug, uj] = nz
                UR2[ug, uj] = nx * nx + ny * ny + nz * nz
        if s < 0:
            # round wire: drag along the relative normal wind, no lift
            for g in range(n_g):
                ug = _U(g)
                w = gp_w[ug]
                for j in range(m):
                    uj = _U(j)
                    k = HD[uj] * beam_cd[_U(e0 + j)] * math.sqrt(UR2[ug, uj])
                    wgt = w * Lb[uj] * JAC[ug, uj]  # ds = |r'| dchi, dchi = L0 dxi
                    PX[ug, uj] = wgt * (k * NX[ug, uj])
                    PY[ug, uj] = wgt * (k * NY[ug, uj])
                    PZ[ug, uj] = wgt * (k * NZ[ug, uj])
        else:
            for g in range(n_g):
                ug = _U(g)
                w = gp_w[ug]
                # section axes (Eq. 13): e_y horizontal normal to the axis, e_z = t x e_y
                for j in range(m):
                    uj = _U(j)
                    tx = TX[ug, uj]
                    ty = TY[ug, uj]
                    h = math.sqrt(tx * tx + ty * ty)
                    HH[uj] = h
                    EY0[uj] = -ty / h
                    EY1[uj] = tx / h
                    EY2[uj] = 0.0
                for j in range(m):
                    uj = _U(j)
                    if not HH[uj] > 1e-9:  # axis vertical: global y made normal to the axis
                        tx = TX[ug, uj]
                        ty = TY[ug, uj]
                        tz = TZ[ug, uj]
                        ey0 = -ty * tx
                        ey1 = 1.0 - ty * ty
                        ey2 = -ty * tz
                        hn = math.sqrt(ey0 * ey0 + ey1 * ey1 + ey2 * ey2)
                        EY0[uj] = ey0 / hn
                        EY1[uj] = ey1 / hn
                        EY2[uj] = ey2 / hn
                for j in range(m):
                    uj = _U(j)
                    tx = TX[ug, uj]
                    ty = TY[ug, uj]
                    tz = TZ[ug, uj]
                    ey0 = EY0[uj]
                    ey1 = EY1[uj]
                    ey2 = EY2[uj]
                    ez0, ez1, ez2 = _section_up(tx, ty, tz, ey0, ey1, ey2)
                    nx = NX[ug, uj]
                    ny = NY[ug, uj]
                    nz = NZ[ug, uj]
                    a_y = nx * ey0 + ny * ey1 + nz * ey2
                    a_z = nx * ez0 + ny * ez1 + nz * ez2
                    # mirror-symmetric section: wind from -e_y is the mirror image of wind from +e_y
                    SIDE[uj] = -1.0 if a_y < 0.0 else 1.0
                    AY[uj] = -a_y if a_y < 0.0 else a_y
                    AZ[uj] = a_z
                for j in range(m):
                    uj = _U(j)
                    BETA[uj] = _atan2_right(AZ[uj], AY[uj])  # Eq. 14
                for which in range(2):  # C_D(beta), C_L(beta): curves 2 s and 2 s + 1
                    c = _U(2 * s + which)
                    out = CD if which == 0 else CL
                    lo_b = bmin[c]
                    hi_b = bmax[c]
                    if kind[c] == 0:
                        for j in range(m):
                            uj = _U(j)
                            BB[uj] = min(max(BETA[uj], lo_b), hi_b)
                            out[uj] = 0.0
                        for mm in range(n_poly - 1, -1, -1):  # Horner
                            pc = poly[c, _U(mm)]
                            for j in range(m):
                                uj = _U(j)
                                out[uj] = out[uj] * BB[uj] + pc
                    else:
                        for j in range(m):
                            uj = _U(j)
                            b = min(max(BETA[uj], lo_b), hi_b)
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
                            out[uj] = (1.0 - wt) * tab_y[c, lo] + wt * tab_y[c, hi]
                for j in range(m):
                    uj = _U(j)
                    tx = TX[ug, uj]
                    ty = TY[ug, uj]
                    tz = TZ[ug, uj]
                    ey0 = EY0[uj]
                    ey1 = EY1[uj]
                    ey2 = EY2[uj]
                    ez0, ez1, ez2 = _section_up(tx, ty, tz, ey0, ey1, ey2)
                    ur2 = UR2[ug, uj]
                    ur = math.sqrt(ur2)
                    qd = HD[uj] * ur2  # Eq. 16 with U_r^2 (Eq. 17), per unit length
                    cb = AY[uj] / ur
                    sb = AZ[uj] / ur
                    cd = CD[uj]
                    cl = CL[uj]
                    f_y = SIDE[uj] * qd * (cd * cb - cl * sb)  # Eq. 18
                    f_z = qd * (cd * sb + cl * cb)
                    wgt = w * Lb[uj] * JAC[ug, uj]
                    PX[ug, uj] = wgt * (f_y * ey0 + f_z * ez0)
                    PY[ug, uj] = wgt * (f_y * ey1 + f_z * ez1)
                    PZ[ug, uj] = wgt * (f_y * ey2 + f_z * ez2)
        # consistent loads, element by element and Gauss point by Gauss point
        for j in range(m):
            uj = _U(j)
            e = _U(e0 + j)
            L0 = Lb[uj]
            for c in range(3):
                uc = _U(c)
                ia = _U(beam_dofs[e, uc])
                ib = _U(beam_dofs[e, _U(3 + c)])
                ic = _U(beam_dofs[e, _U(6 + c)])
                id_ = _U(beam_dofs[e, _U(9 + c)])
                fa = f[ia]
                fb = f[ib]
                fc = f[ic]
                fd = f[id_]
                for g in range(n_g):
                    ug = _U(g)
                    if JAC[ug, uj] == 0.0 or UR2[ug, uj] == 0.0:
                        continue
                    if c == 0:
                        pcmp = PX[ug, uj]
                    elif c == 1:
                        pcmp = PY[ug, uj]
                    else:
                        pcmp = PZ[ug, uj]
                    fa += S1[ug] * pcmp
                    fb += (L0 * P2[ug]) * pcmp
                    fc += S3[ug] * pcmp
                    fd += (L0 * P4[ug]) * pcmp
                f[ia] = fa
                f[ib] = fb
                f[ic] = fc
                f[id_] = fd
        e0 += m
    # droppers: straight two-node elements, linear interpolation
    for e in range(drop_dofs.shape[0]):
        ue = _U(e)
        j0 = _U(drop_dofs[ue, 0])
        j1 = _U(drop_dofs[ue, 1])
        j2 = _U(drop_dofs[ue, 2])
        j3 = _U(drop_dofs[ue, 3])
        j4 = _U(drop_dofs[ue, 4])
        j5 = _U(drop_dofs[ue, 5])
        l0 = q[j3] - q[j0]
        l1 = q[j4] - q[j1]
        l2 = q[j5] - q[j2]
        length = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
        if length == 0.0:
            continue
        ta = l0 / length
        tb = l1 / length
        tc = l2 / length
        cdk = half_rho * drop_diameter[ue] * drop_cd[ue]
        f0 = f[j0]
        f1 = f[j1]
        f2 = f[j2]
        f3 = f[j3]
        f4 = f[j4]
        f5 = f[j5]
        for g in range(n_g):
            ug = _U(g)
            na = 1.0 - gp_xi[ug]
            nb_ = gp_xi[ug]
            v0 = na * qdot[j0] + nb_ * qdot[j3]
            v1 = na * qdot[j1] + nb_ * qdot[j4]
            v2 = na * qdot[j2] + nb_ * qdot[j5]
            i0 = _U(drop_i0[ue, ug])
            i1 = _U(drop_i1[ue, ug])
            wx = drop_wx[ue, ug]
            vx = _gust_at(gust, i0, i1, wx, 1) - v0
            vy = mean_speed + _gust_at(gust, i0, i1, wx, 0) - v1
            vz = _gust_at(gust, i0, i1, wx, 2) - v2
            va = vx * ta + vy * tb + vz * tc
            nx = vx - va * ta
            ny = vy - va * tb
            nz = vz - va * tc
            k = cdk * math.sqrt(nx * nx + ny * ny + nz * nz)
            wgt = gp_w[ug] * length
            pc = wgt * (k * nx)
            f0 += na * pc
            f3 += nb_ * pc
            pc = wgt * (k * ny)
            f1 += na * pc
            f4 += nb_ * pc
            pc = wgt * (k * nz)
            f2 += na * pc
            f5 += nb_ * pc
        f[j0] = f0
        f[j1] = f1
        f[j2] = f2
        f[j3] = f3
        f[j4] = f4
        f[j5] = f5


@njit(cache=True, error_model="numpy")
def interpolate_layer(gust, i0, i1, wx, out):
    """Along-wind gust u at points given by (i0, i1, wx) (n,) into ``out`` (n,) [m/s]."""
    for k in range(i0.shape[0]):
        out[k] = _gust_at(gust, i0[k], i1[k], wx[k], 0)
