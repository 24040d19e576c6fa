"""Quasi-steady wind loads on the wires as a dynamics hook (:class:`WindLoads`).

The loads follow the paper's Sec. 3.1 (Eqs. 13-18, U_r^2 in Eq. 16): at every Gauss point of every
wire element the wind (mean ``U`` along +y plus the gusts interpolated linearly in x and t from the
grid layer of that wire) relative to the wire's own velocity, in the element's local frame, gives
the dynamic angle beta and the relative speed U_r; drag and lift per unit length go back to global
axes and into consistent nodal loads. The wire velocity inside U_r is the aerodynamic damping; it is
evaluated at whatever (q, qdot) the integrator passes: once per time step at the predicted state, or
at every Newton iterate (``AerodynamicSettings.load_evaluation``, read as
:attr:`WindLoads.evaluation`). The kernel is :func:`._kernels.add_wire_loads`; its inputs other than
the state and the gusts are built once, as :attr:`WindLoads.arrays`.
"""

from __future__ import annotations

import bisect
import copy
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..ancf import shape_array
from ..errors import ConfigError, SimulationError
from . import _kernels
from ._coefficients import CoefficientCurve, SectionCoefficients
from ._settings import AerodynamicSettings

#: Wind-grid layers (paper Fig. 14), top to bottom.
LAYER_MESSENGER = 0  # messenger and stitch wires
LAYER_DROPPER = 1
LAYER_CONTACT = 2
LAYER_PANTOGRAPH = 3

#: beam_kind codes of the catenary model.
KIND_CONTACT, KIND_MESSENGER, KIND_STITCH = 0, 1, 2
_KIND_LAYER = {
    KIND_CONTACT: LAYER_CONTACT,
    KIND_MESSENGER: LAYER_MESSENGER,
    KIND_STITCH: LAYER_MESSENGER,
}


@dataclass
class WireElements:
    """The wire elements that carry wind load (plain arrays, shapes in brackets).

    beam_dofs (n_b, 12) int: ANCF DOFs [r_i, r'_i, r_j, r'_j]; beam_L0 (n_b,) m unstrained lengths;
    beam_diameter (n_b,) m; beam_kind (n_b,) int 0 contact, 1 messenger, 2 stitch;
    dropper_dofs (n_d, 6) int: [r_i, r_j] position DOFs; dropper_diameter (n_d,) m.
    """

    beam_dofs: np.ndarray
    beam_L0: np.ndarray
    beam_diameter: np.ndarray
    beam_kind: np.ndarray
    dropper_dofs: np.ndarray
    dropper_diameter: np.ndarray

    def __post_init__(self) -> None:
        self.beam_dofs = np.ascontiguousarray(self.beam_dofs, dtype=np.int64).reshape(-1, 12)
        self.beam_L0 = np.ascontiguousarray(self.beam_L0, dtype=float)
        self.beam_diameter = np.ascontiguousarray(self.beam_diameter, dtype=float)
        self.beam_kind = np.ascontiguousarray(self.beam_kind, dtype=np.int64)
        self.dropper_dofs = np.ascontiguousarray(self.dropper_dofs, dtype=np.int64).reshape(-1, 6)
        self.dropper_diameter = np.ascontiguousarray(self.dropper_diameter, dtype=float)
        n_b, n_d = self.beam_dofs.shape[0], self.dropper_dofs.shape[0]
        for name, a, n in (
            ("beam_L0", self.beam_L0, n_b),
            ("beam_diameter", self.beam_diameter, n_b),
            ("beam_kind", self.beam_kind, n_b),
            ("dropper_diameter", self.dropper_diameter, n_d),
        ):
            if a.shape != (n,):
                raise ValueError(f"WireElements.{name} has shape {a.shape}, expected ({n},)")
        bad = ~np.isin(self.beam_kind, list(_KIND_LAYER))
        if np.any(bad):
            raise ValueError(
                f"WireElements.beam_kind has values {np.unique(self.beam_kind[bad]).tolist()}, "
                "expected 0 (contact), 1 (messenger) or 2 (stitch)"
            )

    @classmethod
    def from_model(cls, model: Any) -> WireElements:
        """The wire arrays of a :class:`pantowind.catenary.CatenaryModel`."""
        return cls(
            beam_dofs=model.beam_dofs,
            beam_L0=model.beam_L0,
            beam_diameter=model.beam_diameter,
            beam_kind=model.beam_kind,
            dropper_dofs=getattr(model, "dropper_dofs", np.zeros((0, 6), dtype=np.int64)),
            dropper_diameter=getattr(model, "dropper_diameter", np.zeros(0)),
        )


def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(int(n))
    return 0.5 * (x + 1.0), 0.5 * w


def _pack_curves(sections: list[SectionCoefficients]):
    curves: list[CoefficientCurve] = []
    for s in sections:
        curves += [s.drag, s.lift]
    nc = max(len(curves), 1)
    n_poly = max([len(c.coefficients) for c in curves] + [1])
    n_tab = max([len(c.beta) for c in curves] + [2])
    kind = np.zeros(nc, dtype=np.int64)
    poly = np.zeros((nc, n_poly))
    bmin = np.full(nc, -np.pi)
    bmax = np.full(nc, np.pi)
    tab_x = np.zeros((nc, n_tab))
    tab_y = np.zeros((nc, n_tab))
    tab_n = np.zeros(nc, dtype=np.int64)
    for i, c in enumerate(curves):
        bmin[i], bmax[i] = c.beta_min, c.beta_max
        if c.kind == "polynomial":
            poly[i, : len(c.coefficients)] = c.coefficients
        else:
            kind[i] = 1
            tab_n[i] = len(c.beta)
            tab_x[i, : len(c.beta)] = c.beta
            tab_y[i, : len(c.beta)] = c.values
    return kind, poly, bmin, bmax, tab_x, tab_y, tab_n


class _FieldLayers:
    """The gust field seen through its layers: point indices sorted by x per layer."""

    def __init__(self, field: Any):
        self.time = np.ascontiguousarray(field.time, dtype=float)
        # float32 or float64, kept as given; the time-major copy (nt, n_points, 3) is what a
        # time step reads (two contiguous samples instead of a strided pass over the field)
        self.velocity = np.asarray(field.velocity)
        self.velocity_by_time = np.ascontiguousarray(self.velocity.transpose(2, 1, 0))
        self._times = self.time.tolist()
        points = np.asarray(field.points, dtype=float)
        layer = np.asarray(_point_layers(field), dtype=np.int64)
        n_points = points.shape[0]
        if self.velocity.shape[:2] != (3, n_points) or self.velocity.shape[2] != self.time.shape[0]:
            raise ValueError(
                f"wind field velocity has shape {self.velocity.shape}, expected "
                f"(3, {n_points}, {self.time.shape[0]})"
            )
        if not np.all(np.isfinite(self.velocity)):
            raise ValueError("wind field velocity contains non-finite values")
        self.layers: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for lay in np.unique(layer):
            idx = np.flatnonzero(layer == lay)
            order = np.argsort(points[idx, 0], kind="stable")
            self.layers[int(lay)] = (idx[order], points[idx[order], 0])

    def stencil(self, layer: int, x: np.ndarray, what: str) -> tuple[np.ndarray, ...]:
        """Indices (i0, i1) and weight wx of the linear interpolation in x on ``layer``."""
        if layer not in self.layers:
            raise ValueError(f"wind field has no layer {layer} (needed for the {what})")
        idx, xs = self.layers[layer]
        x = np.asarray(x, dtype=float)
        if xs.size == 1:
            z = np.zeros(x.shape, dtype=np.int64) + idx[0]
            return z, z, np.zeros(x.shape)
        # beyond the grid ends (e.g. wire runs to the anchors outside the supports) the wind of the
        # end point is used
        flat = np.ascontiguousarray(x).reshape(-1)
        i0 = np.empty(flat.shape, dtype=np.int64)
        i1 = np.empty(flat.shape, dtype=np.int64)
        wx = np.empty(flat.shape)
        _kernels.layer_stencil(xs, idx, flat, i0, i1, wx)
        return i0.reshape(x.shape), i1.reshape(x.shape), wx.reshape(x.shape)

    def time_weights(self, t: float) -> tuple[int, float]:
        time = self.time
        eps = 1e-9 * max(1.0, abs(time[-1]))
        if t < time[0] - eps or t > time[-1] + eps:
            raise SimulationError(
                f"time {t:.4f} s is outside the wind field ({time[0]:.3f}..{time[-1]:.3f} s): "
                "generate a field as long as the run"
            )
        if time.size == 1:
            return 0, 0.0
        times = self._times  # Python floats: this runs once per time step
        k = min(max(bisect.bisect_right(times, t) - 1, 0), len(times) - 2)
        a = float(min(max((t - times[k]) / (times[k + 1] - times[k]), 0.0), 1.0))
        return k, a


#: Layer names of pantowind.wind.LineGrid, mapped onto the LAYER_* indices used here.
_LAYER_BY_NAME = {
    "messenger": LAYER_MESSENGER,
    "dropper": LAYER_DROPPER,
    "contact_wire": LAYER_CONTACT,
    "pantograph": LAYER_PANTOGRAPH,
}


def _point_layers(field: Any) -> np.ndarray:
    """Layer index (0..3, see LAYER_*) of every point of a wind field.

    A :class:`pantowind.wind.WindField` on a LineGrid orders its points layer-major
    (``i = layer * nx + ix``) and names its layers (``layer_names``); other fields may give a
    ``point_layer`` array.
    """
    v = getattr(field, "point_layer", None)
    if v is not None:
        return np.asarray(v)
    x = getattr(field, "x", None)
    n_points = np.shape(field.points)[0]
    if x is not None and np.ndim(x) == 1 and len(x) and n_points % len(x) == 0:
        n_layers = n_points // len(x)
        names = tuple(getattr(field, "layer_names", ()))
        if len(names) == n_layers:
            unknown = [n for n in names if n not in _LAYER_BY_NAME]
            if unknown:
                raise ValueError(
                    f"wind field has unknown layers {unknown}; expected names from "
                    f"{tuple(_LAYER_BY_NAME)}"
                )
            ids = np.array([_LAYER_BY_NAME[n] for n in names])
        else:
            ids = np.arange(n_layers)
        return np.repeat(ids, len(x))
    raise ValueError("wind field does not say which layer each point belongs to")


class WindLoads:
    """Wire wind loads and pantograph crosswind for one run (the dynamics ``loads=`` hook).

    Parameters
    ----------
    model : a CatenaryModel (wire arrays, reference configuration) or :class:`WireElements`.
    field : a WindField (gusts u, v, w on the four-layer grid, time from 0 = run start), or None
        for a steady uniform wind ``mean_speed``.
    mean_speed : U [m/s], mean crosswind along +y.
    settings : :class:`AerodynamicSettings`.
    reference_q : (n_dof,) configuration whose x positions locate the Gauss points on the grid
        (default: the model's ``q_initial``; needed only with a field).

    ``evaluation`` (from ``settings.load_evaluation``) tells the integrator whether to call
    :meth:`add_force` once per time step at the predicted state (``"predictor"``) or at every
    Newton iterate (``"iterate"``).

    ``arrays`` (a :class:`._kernels.WireLoadArrays`) is what the kernel reads besides the state and
    the gusts: the wire elements, their grid stencils, the Gauss rule and the coefficient curves,
    built here once (and by :meth:`restrict` for a subset).

    With ``mean_speed == 0`` and no field (or an all-zero field) the loads are off:
    :meth:`add_force` adds nothing, so a zero-wind run is exactly the no-wind run (the still-air
    drag of the moving wires is not modelled).
    """

    def __init__(
        self,
        model: Any,
        field: Any = None,
        mean_speed: float = 0.0,
        settings: AerodynamicSettings | None = None,
        *,
        reference_q: np.ndarray | None = None,
    ):
        self.settings = settings or AerodynamicSettings()
        self.evaluation = self.settings.load_evaluation
        self.mean_speed = float(mean_speed)
        if not np.isfinite(self.mean_speed):
            raise ConfigError(f"mean wind speed must be finite, got {mean_speed!r}")
        wires = model if isinstance(model, WireElements) else WireElements.from_model(model)
        self.wires = wires
        s = self.settings
        self.gp_xi, self.gp_w = _gauss(s.gauss_points)
        n_g = self.gp_xi.size
        self.section = s.contact_wire_section()
        speed = abs(self.mean_speed)
        if s.droppers:
            self.drop_dofs = wires.dropper_dofs
            drop_diameter = wires.dropper_diameter
        else:
            self.drop_dofs = np.zeros((0, 6), dtype=np.int64)
            drop_diameter = np.zeros(0)
        n_b, n_d = wires.beam_dofs.shape[0], self.drop_dofs.shape[0]

        field_speed = getattr(field, "mean_speed", None)
        if field_speed is not None and abs(float(field_speed) - self.mean_speed) > 1e-9:
            raise ConfigError(
                f"the wind field was generated for U = {float(field_speed)} m/s but the loads are "
                f"asked for U = {self.mean_speed} m/s"
            )
        self.field = None if field is None else _FieldLayers(field)
        self.active = self.mean_speed != 0.0 or (
            self.field is not None and bool(np.any(self.field.velocity != 0.0))
        )
        beam_i0 = np.zeros((n_b, n_g), dtype=np.int64)
        beam_i1 = np.zeros((n_b, n_g), dtype=np.int64)
        beam_wx = np.zeros((n_b, n_g))
        drop_i0 = np.zeros((n_d, n_g), dtype=np.int64)
        drop_i1 = np.zeros((n_d, n_g), dtype=np.int64)
        drop_wx = np.zeros((n_d, n_g))
        if self.field is None:
            self._gust = np.zeros((1, 3))
        else:
            if reference_q is None:
                reference_q = _model_reference_q(model)
            q_ref = np.asarray(reference_q, dtype=float)
            self._gust = np.zeros((self.field.velocity.shape[1], 3))
            xb = self._beam_gauss_x(q_ref)
            for kind, layer in _KIND_LAYER.items():
                m = wires.beam_kind == kind
                if np.any(m):
                    i0, i1, wx = self.field.stencil(layer, xb[m], f"wire elements of kind {kind}")
                    beam_i0[m], beam_i1[m], beam_wx[m] = i0, i1, wx
            xd = self._dropper_gauss_x(q_ref)
            if n_d:
                drop_i0, drop_i1, drop_wx = self.field.stencil(LAYER_DROPPER, xd, "droppers")
        self._gust_time: float | None = None
        #: everything the kernel reads besides the state and the gusts
        self.arrays = _kernels.WireLoadArrays(
            self.mean_speed,
            0.5 * s.air_density,
            wires.beam_dofs,
            wires.beam_L0,
            wires.beam_diameter,
            np.where(wires.beam_kind == KIND_CONTACT, 0, -1).astype(np.int64),  # section set
            _round_wire_cd(s, wires.beam_diameter, speed),
            beam_i0,
            beam_i1,
            beam_wx,
            self.drop_dofs,
            drop_diameter,
            _round_wire_cd(s, drop_diameter, speed),
            drop_i0,
            drop_i1,
            drop_wx,
            self.gp_xi,
            self.gp_w,
            *_pack_curves([self.section]),
        )

    # ------------------------------------------------------------------ geometry
    def _beam_gauss_x(self, q: np.ndarray) -> np.ndarray:
        w = self.wires
        s1, s2, s3, s4 = shape_array(self.gp_xi[None, :], w.beam_L0[:, None])
        d = w.beam_dofs
        return (
            s1 * q[d[:, 0]][:, None]
            + s2 * q[d[:, 3]][:, None]
            + s3 * q[d[:, 6]][:, None]
            + s4 * q[d[:, 9]][:, None]
        )

    def _dropper_gauss_x(self, q: np.ndarray) -> np.ndarray:
        d = self.drop_dofs
        xi = self.gp_xi[None, :]
        return (1 - xi) * q[d[:, 0]][:, None] + xi * q[d[:, 3]][:, None]

    # ------------------------------------------------------------------ the hook
    def _gusts(self, t: float) -> np.ndarray:
        if self.field is not None and t != self._gust_time:
            k, a = self.field.time_weights(t)
            _kernels.gusts_at_time(self.field.velocity_by_time, k, a, self._gust)
            self._gust_time = t
        return self._gust

    def add_force(self, t: float, q: np.ndarray, qdot: np.ndarray, f: np.ndarray) -> None:
        """Add the wire wind loads at time ``t`` [s] for state (q, qdot) (n_dof,) into ``f``."""
        if not self.active:
            return
        gust = self._gusts(t)
        _kernels.add_wire_loads(q, qdot, f, gust, *self.arrays)

    def restrict(self, beams: np.ndarray, droppers: np.ndarray) -> WindLoads:
        """The same loads acting on a subset of the wire elements only.

        ``beams`` (k,) indices into the wire beams, ``droppers`` (m,) indices into the droppers
        (ignored when the droppers carry no wind load). Used by the local Newton phase of the
        dynamics: the loads of these elements summed equal the full :meth:`add_force` on the DOFs
        that only they touch. The wind field is shared, not copied."""
        beams = np.asarray(beams, dtype=np.int64)
        droppers = np.asarray(droppers, dtype=np.int64)
        sub = copy.copy(self)
        # the gusts interpolated in time are shared with (and cached by) the full loads: a
        # subset has no reason to interpolate the whole field again (53 us per call)
        sub._gusts = self._gusts
        w = self.wires
        sub.wires = WireElements(
            beam_dofs=w.beam_dofs[beams],
            beam_L0=w.beam_L0[beams],
            beam_diameter=w.beam_diameter[beams],
            beam_kind=w.beam_kind[beams],
            dropper_dofs=w.dropper_dofs[droppers] if w.dropper_dofs.shape[0] else w.dropper_dofs,
            dropper_diameter=(w.dropper_diameter[droppers] if w.dropper_dofs.shape[0]
                              else w.dropper_diameter),
        )
        a = self.arrays
        take = {name: np.ascontiguousarray(getattr(a, name)[beams]) for name in _BEAM_ARRAYS}
        if self.drop_dofs.shape[0]:
            take |= {name: np.ascontiguousarray(getattr(a, name)[droppers])
                     for name in _DROPPER_ARRAYS}
            sub.drop_dofs = take["drop_dofs"]
        sub.arrays = a._replace(**take)
        return sub

    def force(self, t: float, q: np.ndarray, qdot: np.ndarray | None = None) -> np.ndarray:
        """The wire wind loads (n_dof,) [N, N m] at time ``t`` for (q, qdot) (qdot 0 if None)."""
        q = np.ascontiguousarray(q, dtype=float)
        qd = np.zeros_like(q) if qdot is None else np.ascontiguousarray(qdot, dtype=float)
        f = np.zeros_like(q)
        self.add_force(t, q, qd, f)
        return f

    def pantograph_wind(self, t: float, x: np.ndarray) -> np.ndarray:
        """Crosswind speed W = U + u [m/s] at pantograph positions ``x`` (n_p,) m at time ``t``.

        ``u`` is the along-wind gust of the pantograph layer, linear in x and t.
        """
        x = np.atleast_1d(np.asarray(x, dtype=float))
        w = np.full(x.shape, self.mean_speed)
        if self.field is None or not self.active:
            return w
        gust = self._gusts(t)
        i0, i1, wx = self.field.stencil(LAYER_PANTOGRAPH, x, "pantographs")
        u = np.empty(x.shape)
        _kernels.interpolate_layer(
            gust, i0.astype(np.int64), i1.astype(np.int64), np.asarray(wx, dtype=float), u
        )
        return w + u


#: The per-element fields of WireLoadArrays (what WindLoads.restrict selects).
_BEAM_ARRAYS = ("beam_dofs", "beam_L0", "beam_diameter", "beam_set", "beam_cd", "beam_i0",
                "beam_i1", "beam_wx")
_DROPPER_ARRAYS = ("drop_dofs", "drop_diameter", "drop_cd", "drop_i0", "drop_i1", "drop_wx")


def _round_wire_cd(settings: AerodynamicSettings, diameters: np.ndarray, speed: float
                   ) -> np.ndarray:
    """Round-wire C_D (n,) for wire ``diameters`` (n,) m at wind ``speed`` m/s, evaluated once per
    distinct diameter (each evaluation reads the drag law's file)."""
    d = np.asarray(diameters, dtype=float)
    values, inverse = np.unique(d, return_inverse=True)
    cd = np.array([settings.round_wire_cd(float(D), speed) for D in values], dtype=float)
    return cd[inverse.reshape(-1)] if d.size else np.zeros(0)


def _model_reference_q(model: Any) -> np.ndarray:
    for name in ("q_initial", "reference_q"):
        v = getattr(model, name, None)
        if v is not None:
            return np.asarray(v, dtype=float)
    raise ValueError("reference_q is needed to place the wire elements on the wind grid")
