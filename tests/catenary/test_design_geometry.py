"""The design geometry of every shipped catenary, from its TOML by this test's own arithmetic
(not the mesh code), against the found static state: the x of every dropper, the contact-wire
height at it (the support heights, raised where a wire leaves an overlap, joined by the pre-sag
parabola H_l (1 - xi) + H_r xi - 4 p xi (1 - xi) of each span) and the pre-sag p of each span
fitted to the found heights."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from pantowind.catenary import build_model, find_static_state, load_design
from pantowind.config import load_toml

PRESETS = sorted(p.stem for p in (resources.files("pantowind.data") / "catenaries").iterdir()
                 if p.name.endswith(".toml"))


def design_droppers(toml: dict) -> list[tuple[np.ndarray, ...]]:
    """Per tension section: (x [m], design contact-wire height [m], span index, xi = position in
    the span / span length) of its droppers, from the TOML alone. Sections follow each other
    along the track, each one starting ``overlap.spans`` spans before the previous one ends; in
    an overlap the wire that leaves it is raised by ``raise_inner`` at the inner support next to
    its end and by ``raise_anchor`` at its end support."""
    g = toml["geometry"]
    h, presag = g["contact_wire_height"], g.get("presag", 0.0)
    overlap = toml.get("overlap", {})
    n_overlap = overlap.get("spans", 0)
    sections = toml["section"]
    out, x0 = [], 0.0
    for s, sec in enumerate(sections):
        n, span = sec["n_spans"], sec["span_length"]
        supports = x0 + span * np.arange(n + 1)
        z_sup = np.full(n + 1, h)
        if s > 0 and n_overlap:
            z_sup[0] += overlap["raise_anchor"]
            z_sup[1] += overlap["raise_inner"]
        if s < len(sections) - 1 and n_overlap:
            z_sup[-1] += overlap["raise_anchor"]
            z_sup[-2] += overlap["raise_inner"]
        pos = np.asarray(sec.get("dropper_positions", g["dropper_positions"]), dtype=float)
        xi = pos / span
        xs, zs = [], []
        for k in range(n):
            xs.append(supports[k] + pos)
            zs.append(z_sup[k] * (1 - xi) + z_sup[k + 1] * xi - 4 * presag * xi * (1 - xi))
        out.append((np.concatenate(xs), np.concatenate(zs), np.repeat(np.arange(n), pos.size),
                    np.tile(xi, n)))
        x0 = supports[-1] - n_overlap * span
    return out


@pytest.fixture(scope="module", params=PRESETS)
def preset(request):
    name = request.param
    toml = load_toml(resources.files("pantowind.data") / "catenaries" / f"{name}.toml")
    state = find_static_state(build_model(load_design(name)))
    return name, toml, state


def test_dropper_heights_are_those_of_the_toml(preset):
    name, toml, state = preset
    model = state.model
    want = design_droppers(toml)
    x_want = np.concatenate([w[0] for w in want])
    z_want = np.concatenate([w[1] for w in want])
    x_found = np.asarray(model.dropper_x, dtype=float)
    z_found = state.q[model.dropper_dofs[:, 2]]
    assert x_found.size == x_want.size, name
    # match droppers by x (two sections' droppers may share an x in an overlap: then by height)
    order_w = np.lexsort((z_want, np.round(x_want, 6)))
    order_f = np.lexsort((z_found, np.round(x_found, 6)))
    np.testing.assert_allclose(x_found[order_f], x_want[order_w], rtol=0, atol=1e-9)
    err = z_found[order_f] - z_want[order_w]
    # shape finding solves to 1e-10; 10 um leaves room for platform rounding, far below any
    # design quantity (the smallest, a 10 mm pre-sag)
    assert np.abs(err).max() < 1e-5, (name, np.abs(err).max())


def test_presag_of_every_span_is_that_of_the_toml(preset):
    name, toml, state = preset
    model = state.model
    presag = toml["geometry"].get("presag", 0.0)
    x_found = np.asarray(model.dropper_x, dtype=float)
    z_found = state.q[model.dropper_dofs[:, 2]]
    for x, z_design, span, xi in design_droppers(toml):
        for k in np.unique(span):
            sel = span == k
            # found heights of this span's droppers (same x and design height: in an overlap two
            # wires' droppers share an x)
            idx = [int(np.argmin(np.abs(x_found - xd) + np.abs(z_found - zd)))
                   for xd, zd in zip(x[sel], z_design[sel], strict=True)]
            # least squares z = a (1 - xi) + b xi - 4 p xi (1 - xi) over the span's droppers
            A = np.column_stack([1 - xi[sel], xi[sel], -4 * xi[sel] * (1 - xi[sel])])
            _, _, p = np.linalg.lstsq(A, z_found[idx], rcond=None)[0]
            assert abs(p - presag) < 1e-5, (name, k, p, presag)
