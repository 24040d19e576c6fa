"""Aerodynamic damping: free lateral vibration of a tensioned wire in a steady wind.

Quasi-steady theory: the lateral (along-wind) velocity ydot changes the drag by -rho D C_D U ydot
per metre, so a mode of a uniform wire of mass m per metre at circular frequency omega decays with
the damping ratio zeta = rho D C_D U / (2 m omega).

The semi-discrete FE equations M qddot + f_int(q) = f_ext + f_wind(q, qdot) of the catenary model
(no Rayleigh damping) are integrated here with the trapezoidal rule (Newmark average acceleration,
which adds no numerical damping to a linear oscillator), Newton-iterated to a residual of 3e-4 N
(1e-8 of the tension), the wind load evaluated at each iterate's (q, qdot). The decay rate is read
off the peaks of the mid-span lateral displacement.
"""

from __future__ import annotations

import numpy as np
import pytest

from pantowind.aerodynamics import AerodynamicSettings, WindLoads, mean_wind_static_state
from pantowind.catenary import single_wire_model, solve_static

L, T, M, EA, EI, D = 50.0, 27000.0, 1.082, 1.44e7, 195.0, 0.012
RHO = 1.225


def _free_vibration(model, loads, q_static, amplitude, t_end, steps_per_period=120):
    free = model.free_dofs
    nodes = model.parts["contact_wire_nodes"]
    x = model.q_initial[nodes]
    q = q_static.copy()
    # initial shape: first lateral string mode y = A sin(pi x / L), released at rest
    q[nodes + 1] += amplitude * np.sin(np.pi * x / L)
    q[nodes + 4] += amplitude * np.pi / L * np.cos(np.pi * x / L)
    v = np.zeros_like(q)
    Mf = model.mass[free][:, free].toarray()
    f_const = model.gravity_force + model.constant_force

    def residual(q, v, a):
        f = f_const.copy()
        loads.add_force(0.0, q, v, f)
        return (Mf @ a[free]) + model.internal_force(q)[free] - f[free]

    # residual scale: the forces of the tension and of the wind on one element
    ref = T * 1e-8 + 1e-6

    a = np.zeros_like(q)
    a[free] = np.linalg.solve(Mf, -residual(q, v, np.zeros_like(q)))
    omega_est = np.pi / L * np.sqrt(T / M)
    h = 2 * np.pi / omega_est / steps_per_period
    n_steps = int(t_end / h)
    mid = np.argmin(np.abs(x - L / 2))
    y_mid = np.empty(n_steps + 1)
    y_mid[0] = q[nodes[mid] + 1] - q_static[nodes[mid] + 1]
    for n in range(n_steps):
        qn, vn, an = q.copy(), v.copy(), a.copy()
        a_new = an.copy()
        for _ in range(20):
            v_new = vn + 0.5 * h * (an + a_new)
            q_new = qn + h * vn + 0.25 * h * h * (an + a_new)
            r = residual(q_new, v_new, a_new)
            if np.linalg.norm(r) < ref:
                break
            K = model.tangent_stiffness(q_new)[free][:, free].toarray()
            da = np.linalg.solve(Mf + 0.25 * h * h * K, -r)
            a_new[free] += da
        else:
            raise AssertionError("Newton did not converge")
        q, v, a = q_new, v_new, a_new
        y_mid[n + 1] = q[nodes[mid] + 1] - q_static[nodes[mid] + 1]
    return h * np.arange(n_steps + 1), y_mid


def _decay(t, y):
    """(zeta, omega_d) from the positive peaks (parabolic refinement) of y(t)."""
    i = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:]) & (y[1:-1] > 0)) + 1
    ya, yb, yc = y[i - 1], y[i], y[i + 1]
    off = 0.5 * (ya - yc) / (ya - 2 * yb + yc)
    tp = t[i] + off * (t[1] - t[0])
    yp = yb - 0.25 * (ya - yc) * off
    slope, _ = np.polyfit(tp, np.log(yp), 1)  # -zeta omega_n
    omega_d = 2 * np.pi / np.mean(np.diff(tp))
    sigma = -slope
    omega_n = np.hypot(omega_d, sigma)
    return sigma / omega_n, omega_n


@pytest.mark.parametrize("U", [20.0, 35.0])
def test_lateral_aerodynamic_damping_ratio(U):
    model = single_wire_model(
        L, T, M, EA, EI, D, 16, ends="balance_weight", gravity=False, height=5.3
    )
    settings = AerodynamicSettings()
    q_static = mean_wind_static_state(model, solve_static(model), U, settings)
    loads = WindLoads(model, None, U, settings)
    t, y = _free_vibration(model, loads, q_static, amplitude=0.02, t_end=4.0)
    zeta, omega = _decay(t, y)
    cd = float(settings.contact_wire_section().drag(0.0))
    m_span = M * model.beam_L0.sum() / L  # mass per metre of the stretched wire
    expected = RHO * D * cd * U / (2 * m_span * omega)
    assert zeta == pytest.approx(expected, rel=0.05)
    # the frequency is the taut string's pi / L sqrt(T / m)
    assert omega == pytest.approx(np.pi / L * np.sqrt(T / m_span), rel=5e-3)


def test_no_wind_no_decay():
    # control: the same integration without wind keeps the amplitude (no numerical damping)
    model = single_wire_model(
        L, T, M, EA, EI, D, 16, ends="balance_weight", gravity=False, height=5.3
    )
    q_static = solve_static(model)
    t, y = _free_vibration(model, WindLoads(model, None, 0.0), q_static, 0.02, 4.0)
    zeta, _ = _decay(t, y)
    assert abs(zeta) < 1e-3


@pytest.mark.parametrize("evaluation", ["predictor", "iterate"])
def test_damping_through_the_dynamics_integrator(evaluation):
    # the same free vibration integrated by pantowind.dynamics.simulate (Newmark average
    # acceleration, modified Newton, the wind loads as its `loads` hook), no pantograph; the
    # loads evaluated once per step at the predicted state or at every Newton iterate
    import types

    from pantowind.dynamics import SimulationSettings, simulate

    U = 35.0
    model = single_wire_model(
        L, T, M, EA, EI, D, 16, ends="balance_weight", gravity=False, height=5.3
    )
    settings = AerodynamicSettings(load_evaluation=evaluation)
    q_static = mean_wind_static_state(model, solve_static(model), U, settings)
    nodes = model.parts["contact_wire_nodes"]
    x = model.q_initial[nodes]
    q0 = q_static.copy()
    q0[nodes + 1] += 0.02 * np.sin(np.pi * x / L)
    q0[nodes + 4] += 0.02 * np.pi / L * np.cos(np.pi * x / L)
    mid = nodes[np.argmin(np.abs(x - L / 2))]
    rec = []

    def observer(view):
        rec.append((view.time, view.q[mid + 1] - q_static[mid + 1]))

    h = 2 * np.pi / (np.pi / L * np.sqrt(T / M)) / 120
    sim = SimulationSettings(
        time_step=h,
        start_x=0.0,
        end_x=4.0,
        rayleigh_alpha=0.0,
        rayleigh_beta=0.0,
        residual_tolerance=1e-6,
    )
    simulate(
        types.SimpleNamespace(model=model, q=q_static),
        [],
        1.0,
        sim,
        loads=WindLoads(model, None, U, settings),
        initial=(q0, np.zeros(0)),
        observer=observer,
    )
    t, y = np.array(rec).T
    zeta, omega = _decay(t, y)
    cd = float(settings.contact_wire_section().drag(0.0))
    m_span = M * model.beam_L0.sum() / L
    assert zeta == pytest.approx(RHO * D * cd * U / (2 * m_span * omega), rel=0.05)
