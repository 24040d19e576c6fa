"""The wire loads of Eqs. 13-18 linearised about a wire state at rest in the mean wind.

At a Gauss point the load per metre ``p`` is a function of the relative wind ``V = (v, U + u, w)
- rdot`` alone (the section frame and the round-wire ``C_D`` are fixed by the wire's axis and the
mean speed). About ``V0 = (0, U, 0)`` (no gusts, wire at rest)::

    dp = J dV,   J = dp/dV (3 x 3)

* round wire, ``p = k |V_n| V_n``, ``k = 0.5 rho D C_D``, ``V_n = P V``, ``P = I - t t^T``:
  ``J = k (|V_n| P + V_n V_n^T / |V_n|)``;
* contact-wire section: ``p = F_y e_y + F_z e_z`` with ``F_y, F_z`` of ``(a_y, a_z) = (V.e_y,
  V.e_z)`` (Eq. 18, ``U_r^2 = a_y^2 + a_z^2``, ``beta = atan2(a_z, |a_y|)``), so ``J = E G E^T``
  with ``E = [e_y e_z]`` and ``G = d(F_y, F_z)/d(a_y, a_z)``; with ``q_r = 0.5 rho D``
  (``a_y > 0``)::

      dF_y/da_y = q_r [a_y (C_D a_y - C_L a_z) / U_r + U_r C_D - (C_D' a_y - C_L' a_z) a_z / U_r]
      dF_y/da_z = q_r [a_z (C_D a_y - C_L a_z) / U_r - U_r C_L + (C_D' a_y - C_L' a_z) a_y / U_r]
      dF_z/da_y = q_r [a_y (C_D a_z + C_L a_y) / U_r + U_r C_L - (C_D' a_z + C_L' a_y) a_z / U_r]
      dF_z/da_z = q_r [a_z (C_D a_z + C_L a_y) / U_r + U_r C_D + (C_D' a_z + C_L' a_y) a_y / U_r]

  (at ``a_z = 0``: ``dF_y = q_r U (2 C_D da_y + (C_D' - C_L) da_z)``, ``dF_z = q_r U (2 C_L da_y
  + (C_L' + C_D) da_z)``, the classical buffeting terms); wind from ``-e_y`` mirrors ``F_y``.

With the consistent nodal loads of the kernel (``f_a += w_g L0 |r'| S_a p``) and ``dV = g - rdot``
(``g = (v, u, w)`` interpolated from the wire's grid layer) this gives the aerodynamic damping
matrix ``C_a = -df/dqdot = sum w_g L0 |r'| S_a S_b J`` and the gust matrix ``B = df/dg``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..ancf import shape_array
from ._coefficients import CoefficientCurve
from ._loads import WindLoads

#: Column of the gust matrix of component c of grid point j: ``3 j + c`` (c = 0 u, 1 v, 2 w), and
#: the global axis each component acts along (u along +y, v along +x, w along +z).
GUST_AXIS = (1, 0, 2)


@dataclass(frozen=True)
class LinearisedWireLoads:
    """The wire loads linearised about a state at rest in the mean wind.

    ``damping`` (n_dof, n_dof) CSR: aerodynamic damping ``C_a = -df/dqdot`` [N s/m];
    ``gust`` (n_dof, 3 n_points) CSR: ``B = df/dg`` [N s/m], column ``3 j + c`` the gust
    component c (0 u, 1 v, 2 w) of wind-grid point j, so that ``f ~ f0 + B g - C_a qdot``.
    """

    damping: sp.csr_matrix
    gust: sp.csr_matrix
    n_points: int


def coefficient_slope(curve: CoefficientCurve, beta: np.ndarray | float) -> np.ndarray:
    """d curve / d beta [1/rad] at ``beta`` [rad] (any shape) of a :class:`CoefficientCurve`.

    Polynomial: the derivative inside ``[beta_min, beta_max]``, 0 outside (the curve is clamped).
    Table: the slope of the segment; at a table point the mean of the two adjacent slopes, at the
    ends and outside the table 0 on the clamped side.
    """
    b = np.asarray(beta, dtype=float)
    if curve.kind == "polynomial":
        c = np.asarray(curve.coefficients, dtype=float)
        d = np.polynomial.polynomial.polyval(b, np.polynomial.polynomial.polyder(c)) if c.size > 1 \
            else np.zeros(b.shape)
        return np.where((b >= curve.beta_min) & (b <= curve.beta_max), d, 0.0)
    x = np.asarray(curve.beta)
    y = np.asarray(curve.values)
    seg = np.concatenate([[0.0], np.diff(y) / np.diff(x), [0.0]])  # slopes left, inside, right
    right = np.searchsorted(x, b, side="right")  # segment index of b (0 = left of the table)
    left = np.searchsorted(x, b, side="left")
    return 0.5 * (seg[right] + seg[left])


def _round_jacobian(k: np.ndarray, t: np.ndarray, v0: np.ndarray) -> np.ndarray:
    """(..., 3, 3) J of ``k |V_n| V_n`` at V0 ``v0`` (3,) for unit axes ``t`` (..., 3)."""
    p = np.eye(3) - t[..., :, None] * t[..., None, :]
    vn = p @ v0
    s = np.linalg.norm(vn, axis=-1)
    safe = np.where(s > 0.0, s, 1.0)
    jac = s[..., None, None] * p + vn[..., :, None] * vn[..., None, :] / safe[..., None, None]
    return np.where((s > 0.0)[..., None, None], k[..., None, None] * jac, 0.0)


def _section_frame(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """e_y (horizontal normal, e_z x t normalised) and e_z = t x e_y (Eq. 13) of axes t (..., 3)."""
    h = np.hypot(t[..., 0], t[..., 1])
    ey = np.stack([-t[..., 1], t[..., 0], np.zeros(h.shape)], axis=-1) / np.where(
        h > 1e-9, h, 1.0)[..., None]
    vertical = ~(h > 1e-9)
    if np.any(vertical):  # as the kernel: global y made normal to the axis
        tv = t[vertical]
        g = np.stack([-tv[:, 1] * tv[:, 0], 1.0 - tv[:, 1] ** 2, -tv[:, 1] * tv[:, 2]], axis=-1)
        ey[vertical] = g / np.linalg.norm(g, axis=-1)[:, None]
    return ey, np.cross(t, ey)


def _section_jacobian(half_rho_d: np.ndarray, t: np.ndarray, v0: np.ndarray,
                      drag: CoefficientCurve, lift: CoefficientCurve) -> np.ndarray:
    """(..., 3, 3) J of the contact-wire section load (module docstring) at V0 ``v0`` (3,)."""
    ey, ez = _section_frame(t)
    ay_signed, az = ey @ v0, ez @ v0
    side = np.where(ay_signed < 0.0, -1.0, 1.0)
    ay = np.abs(ay_signed)
    ur = np.hypot(ay, az)
    ok = ur > 0.0
    ur = np.where(ok, ur, 1.0)
    beta = np.arctan2(az, ay)
    cd, cl = drag(beta), lift(beta)
    dcd, dcl = coefficient_slope(drag, beta), coefficient_slope(lift, beta)
    fy_, fz_ = cd * ay - cl * az, cd * az + cl * ay
    ty_, tz_ = dcd * ay - dcl * az, dcd * az + dcl * ay
    g_yy = ay * fy_ / ur + ur * cd - ty_ * az / ur
    g_yz = az * fy_ / ur - ur * cl + ty_ * ay / ur
    g_zy = ay * fz_ / ur + ur * cl - tz_ * az / ur
    g_zz = az * fz_ / ur + ur * cd + tz_ * ay / ur
    # mirror: F_y(a_y) = side F_y+(|a_y|), F_z(a_y) = F_z+(|a_y|); d|a_y|/da_y = side
    g = np.stack([np.stack([g_yy, side * g_yz], -1), np.stack([side * g_zy, g_zz], -1)], -2)
    g = np.where(ok[..., None, None], half_rho_d[..., None, None] * g, 0.0)
    e = np.stack([ey, ez], axis=-1)  # (..., 3, 2)
    return e @ g @ np.swapaxes(e, -1, -2)


def linearised_wire_loads(loads: WindLoads, q: np.ndarray) -> LinearisedWireLoads:
    """The loads of ``loads`` (a :class:`WindLoads` with a wind field, for its grid stencils)
    linearised in the gusts and the wire velocity about the configuration ``q`` (n_dof,) at rest
    (module docstring): aerodynamic damping and gust matrix. The mean load itself is
    ``loads.force(t, q)`` with a zero field."""
    if loads.field is None:
        raise ValueError("linearised_wire_loads needs WindLoads built with a wind field (its grid)")
    a = loads.arrays
    q = np.asarray(q, dtype=float)
    n_dof, n_points = q.size, loads.field.velocity.shape[1]
    v0 = np.array([0.0, a.mean_speed, 0.0])
    rows_c, cols_c, vals_c, rows_b, cols_b, vals_b = [], [], [], [], [], []
    # beams: shape values (n_b, n_g, 4) and |r'| at the Gauss points
    dofs, L0 = a.beam_dofs, a.beam_L0
    xi = a.gp_xi[None, :]
    sh = np.stack(np.broadcast_arrays(*shape_array(xi, L0[:, None])), axis=-1)  # (n_b, n_g, 4)
    lx = L0[:, None]
    dsh = np.stack(np.broadcast_arrays(
        (6.0 * xi * xi - 6.0 * xi) / lx, 1.0 - 4.0 * xi + 3.0 * xi * xi,
        (6.0 * xi - 6.0 * xi * xi) / lx, 3.0 * xi * xi - 2.0 * xi), axis=-1)  # dS/dchi
    node = q[dofs].reshape(-1, 4, 3)  # r_i, r'_i, r_j, r'_j
    rp = np.einsum("ega,eak->egk", dsh, node)
    jac = np.linalg.norm(rp, axis=-1)
    t = rp / np.where(jac > 0, jac, 1.0)[..., None]
    jmat = np.zeros(t.shape[:2] + (3, 3))
    rnd = a.beam_set < 0
    if np.any(rnd):
        k = (a.half_rho * a.beam_diameter * a.beam_cd)[rnd][:, None] * np.ones(t.shape[1])
        jmat[rnd] = _round_jacobian(k, t[rnd], v0)
    sec = ~rnd
    if np.any(sec):
        hd = (a.half_rho * a.beam_diameter)[sec][:, None] * np.ones(t.shape[1])
        s = loads.section
        jmat[sec] = _section_jacobian(hd, t[sec], v0, s.drag, s.lift)
    wgt = a.gp_w[None, :] * L0[:, None] * jac  # (n_b, n_g)
    blk = np.einsum("eg,ega,egb,egij->eaibj", wgt, sh, sh, jmat).reshape(-1, 12, 12)
    d3 = dofs.reshape(-1, 4, 3)
    _emit(rows_c, cols_c, vals_c, dofs, dofs, blk)
    _gust_entries(rows_b, cols_b, vals_b, d3, sh, wgt, jmat, a.beam_i0, a.beam_i1, a.beam_wx)
    # droppers: two nodes, linear interpolation, current length
    dd = a.drop_dofs
    if dd.shape[0]:
        chord = q[dd[:, 3:6]] - q[dd[:, 0:3]]
        length = np.linalg.norm(chord, axis=-1)
        td = chord / np.where(length > 0, length, 1.0)[:, None]
        n_g = a.gp_xi.size
        k = (a.half_rho * a.drop_diameter * a.drop_cd)[:, None] * np.ones(n_g)
        jd = _round_jacobian(k, np.repeat(td[:, None, :], n_g, axis=1), v0)
        shd = np.stack([1.0 - a.gp_xi, a.gp_xi], axis=-1)[None].repeat(dd.shape[0], 0)
        wd = a.gp_w[None, :] * length[:, None]
        blk_d = np.einsum("eg,ega,egb,egij->eaibj", wd, shd, shd, jd).reshape(-1, 6, 6)
        _emit(rows_c, cols_c, vals_c, dd, dd, blk_d)
        _gust_entries(rows_b, cols_b, vals_b, dd.reshape(-1, 2, 3), shd, wd, jd, a.drop_i0,
                      a.drop_i1, a.drop_wx)
    damping = sp.coo_matrix((np.concatenate(vals_c), (np.concatenate(rows_c),
                             np.concatenate(cols_c))), shape=(n_dof, n_dof)).tocsr()
    gust = sp.coo_matrix((np.concatenate(vals_b), (np.concatenate(rows_b),
                          np.concatenate(cols_b))), shape=(n_dof, 3 * n_points)).tocsr()
    return LinearisedWireLoads(damping, gust, n_points)


def _emit(rows: list, cols: list, vals: list, rdofs: np.ndarray, cdofs: np.ndarray,
          blk: np.ndarray) -> None:
    """COO entries of element blocks ``blk`` (n_e, k, k) on DOFs ``rdofs``, ``cdofs`` (n_e, k)."""
    k = rdofs.shape[1]
    rows.append(np.repeat(rdofs, k, axis=1).ravel())
    cols.append(np.tile(cdofs, (1, k)).ravel())
    vals.append(blk.ravel())


def _gust_entries(rows: list, cols: list, vals: list, d3: np.ndarray, sh: np.ndarray,
                  wgt: np.ndarray, jmat: np.ndarray, i0: np.ndarray, i1: np.ndarray,
                  wx: np.ndarray) -> None:
    """COO entries of the gust matrix: element DOFs ``d3`` (n_e, n_a, 3), shape values ``sh``
    (n_e, n_g, n_a), weights ``wgt`` (n_e, n_g), J ``jmat`` (n_e, n_g, 3, 3), grid stencil
    ``i0, i1, wx`` (n_e, n_g)."""
    n_e, n_a = d3.shape[0], d3.shape[1]
    n_g = wgt.shape[1]
    for c, axis in enumerate(GUST_AXIS):
        col = jmat[..., :, axis]  # (n_e, n_g, 3): dp / d(gust c)
        for idx, wt in ((i0, 1.0 - wx), (i1, wx)):
            v = (wgt * wt)[:, :, None, None] * sh[:, :, :, None] * col[:, :, None, :]
            rows.append(np.broadcast_to(d3[:, None, :, :], (n_e, n_g, n_a, 3)).ravel())
            cols.append(np.broadcast_to((3 * idx + c)[:, :, None, None],
                                        (n_e, n_g, n_a, 3)).ravel())
            vals.append(v.ravel())
