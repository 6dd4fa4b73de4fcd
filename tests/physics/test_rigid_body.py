"""6-DOF rigid body against closed-form solutions (FIDELITY 3.4), conservation laws and contracts.

Tolerances: RK4's global error scales as C dt^4; each bound below is a few times the error observed
at the step used (quoted in the comment), far below what a sign or term error would give (which
shows up at O(1) or O(dt)).
"""

import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipj, ellipk

from tvc_gym.physics import frames, rigid_body
from tvc_gym.physics import state as sx
from tvc_gym.physics.integrators import axpy_into, rk4_combine

ZERO3 = np.zeros(3)
G = 9.80665
ASYM_J = np.diag([0.02, 0.10, 0.11])  # FIDELITY 3.4 case 2
ASYM_OMEGA0 = np.array([0.5, 0.0, 3.0])


def make_state(pos=ZERO3, vel=ZERO3, q=(1.0, 0.0, 0.0, 0.0), omega=ZERO3):
    x = np.zeros(sx.NX_RIGID)
    x[sx.POSITION_NED], x[sx.VELOCITY_BODY] = pos, vel
    x[sx.Q_BODY_TO_NED], x[sx.OMEGA_BODY] = q, omega
    return x


def torque_free(omega0, inertia, dt, steps, integrator="rk4"):
    x0 = make_state(q=frames.quaternion_from_euler([0.1, 0.2, 0.3]), omega=omega0)
    return rigid_body.propagate(
        x0, ZERO3, ZERO3, 1.0, inertia, 0.0, dt, steps, integrator, return_history=True
    )


def inertial_momentum(hist, inertia, rotor=ZERO3):
    """H_n = C_bn (J omega + h_r) for every row of a (T, 13) history."""
    body = hist[:, sx.OMEGA_BODY] @ inertia.T + rotor
    return np.einsum("nij,nj->ni", frames.dcm_body_to_ned(hist[:, sx.Q_BODY_TO_NED]), body)


def jacobi_omega(t, inertia=ASYM_J, omega0=ASYM_OMEGA0):
    """Landau-Lifshitz section 37 solution for I1 < I2 < I3, L^2 > 2E I2 (FIDELITY 3.4 case 2)."""
    i1, i2, i3 = np.diag(inertia)
    e2 = omega0 @ inertia @ omega0  # 2E
    l2 = np.sum((inertia @ omega0) ** 2)  # L^2
    s = math.sqrt((i3 - i2) * (l2 - e2 * i1) / (i1 * i2 * i3))
    k2 = (i2 - i1) * (e2 * i3 - l2) / ((i3 - i2) * (l2 - e2 * i1))
    sn, cn, dn, _ = ellipj(s * t, k2)
    return (
        np.c_[
            math.sqrt((e2 * i3 - l2) / (i1 * (i3 - i1))) * cn,
            math.sqrt((e2 * i3 - l2) / (i2 * (i3 - i2))) * sn,
            math.sqrt((l2 - e2 * i1) / (i3 * (i3 - i1))) * dn,
        ],
        k2,
        4 * ellipk(k2) / s,
    )


# -- Torque-free motion. -------------------------------------------------------------------------


def test_axisymmetric_torque_free_closed_form():
    """Case 1: J = diag(0.01, 0.12, 0.12), omega0 = (20, 1, 0): transverse rate turns at lambda."""
    inertia = np.diag([0.01, 0.12, 0.12])
    hist = torque_free([20.0, 1.0, 0.0], inertia, 1e-3, 2000)
    t = np.arange(2001) * 1e-3
    lam = (0.01 - 0.12) / 0.12 * 20.0  # -18.333 rad/s
    expected = np.c_[np.full_like(t, 20.0), np.cos(lam * t), np.sin(lam * t)]
    # Observed 3.4e-8 rad/s over 2 s at dt = 1e-3 (FIDELITY: 1.7e-7).
    np.testing.assert_allclose(hist[:, sx.OMEGA_BODY], expected, rtol=0, atol=1e-7)
    h_n = inertial_momentum(hist, inertia)
    # Observed 8.9e-9 (FIDELITY: 1.0e-8); the spin is 20 rad/s, so truncation dominates.
    assert np.abs(h_n - h_n[0]).max() / np.linalg.norm(h_n[0]) < 3e-8


def test_asymmetric_torque_free_jacobi_solution():
    """Case 2: J = diag(0.02, 0.10, 0.11), omega0 = (0.5, 0, 3), two omega periods at dt = 0.01."""
    expected, k2, period = jacobi_omega(np.arange(632) * 0.01)
    assert k2 == pytest.approx(0.040404, abs=1e-6)
    assert period == pytest.approx(3.154414, abs=1e-6)
    hist = torque_free(ASYM_OMEGA0, ASYM_J, 0.01, 631)
    # Observed 1.15e-8 rad/s (FIDELITY: 1.7e-8).
    np.testing.assert_allclose(hist[:, sx.OMEGA_BODY], expected, rtol=0, atol=5e-8)
    h_n = inertial_momentum(hist, ASYM_J)
    # Observed 1.9e-9 (FIDELITY: 1.9e-9).
    assert np.abs(h_n - h_n[0]).max() / np.linalg.norm(h_n[0]) < 1e-8
    omega = hist[:, sx.OMEGA_BODY]
    energy = np.einsum("ni,ij,nj->n", omega, ASYM_J, omega)
    assert np.abs(energy / energy[0] - 1.0).max() < 1e-9  # observed 1.4e-10


@pytest.mark.parametrize(
    ("integrator", "dt", "order_range"), [("rk4", 0.02, (3.8, 4.2)), ("euler", 1e-3, (0.9, 1.1))]
)
def test_observed_order_against_jacobi(integrator, dt, order_range):
    """Error at T = 3.2 s (RK4) / 1 s (Euler) with dt and dt/2: ratio 2^order."""
    duration = 3.2 if integrator == "rk4" else 1.0
    errors = []
    for h in (dt, dt / 2):
        steps = round(duration / h)
        final = torque_free(ASYM_OMEGA0, ASYM_J, h, steps, integrator)[-1, sx.OMEGA_BODY]
        errors.append(np.abs(final - jacobi_omega(np.array([duration]))[0][0]).max())
    order = math.log2(errors[0] / errors[1])  # observed 4.00 (RK4), 1.00 (Euler)
    assert order_range[0] <= order <= order_range[1]


def test_rk4_full_state_order_against_dop853():
    """All 13 states, with gravity, a force, a moment and a rotor, vs DOP853 on the same ODE."""
    inertia = np.array([[0.345, 0.0, -0.02], [0.0, 0.746, 0.0], [-0.02, 0.0, 0.876]])
    loads = dict(
        force_body_n=[3.0, -1.0, -20.0], moment_body_nm=[0.05, -0.1, 0.02], mass_kg=2.5,
        inertia_kg_m2=inertia, gravity_m_s2=G, rotor_momentum_body_nms=[0.02, 0.0, 0.0],
    )  # fmt: skip
    x0 = make_state(vel=[10.0, 1.0, -2.0], q=frames.quaternion_from_euler([0.3, 0.5, -1.0]),
                    omega=[2.0, -1.0, 0.5])  # fmt: skip
    duration = 2.0

    def rhs(_t, y):
        return rigid_body.derivative(y, **loads)

    ref = solve_ivp(rhs, (0, duration), x0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    errors = []
    for dt in (0.02, 0.01):
        final = rigid_body.propagate(
            x0, loads["force_body_n"], loads["moment_body_nm"], 2.5, inertia, G, dt,
            round(duration / dt), rotor_momentum_body_nms=loads["rotor_momentum_body_nms"],
        )  # fmt: skip
        errors.append(np.abs(final - ref).max())
    assert 3.8 <= math.log2(errors[0] / errors[1]) <= 4.2  # observed 4.01
    assert errors[1] < 3e-7  # observed 7.2e-8 at dt = 0.01


def test_dzhanibekov_intermediate_axis_instability():
    """Case 2b: spin 5 rad/s about axis 2, 1e-4 perturbation: exponential growth, then a flip."""
    hist = torque_free([1e-4, 5.0, 1e-4], ASYM_J, 1e-3, 20_000)
    omega = hist[:, sx.OMEGA_BODY]
    i1, i2, i3 = np.diag(ASYM_J)
    sigma = 5.0 * math.sqrt((i2 - i1) * (i3 - i2) / (i1 * i3))  # linearized growth rate, 3.015 /s
    window = slice(1000, 2500)  # 1 .. 2.5 s: decaying mode gone, |omega1| still << 1
    t = np.arange(omega.shape[0]) * 1e-3
    slope = np.polyfit(t[window], np.log(np.abs(omega[window, 0])), 1)[0]
    assert slope == pytest.approx(sigma, rel=0.01)  # observed 3.006 vs 3.015 (nonlinear ~0.3 %)
    assert np.abs(omega[:, 0]).max() > 3.0  # FIDELITY: reaches 3.73 rad/s within 20 s
    assert omega[:, 1].min() < -4.0  # the spin axis turns over
    energy = np.einsum("ni,ij,nj->n", omega, ASYM_J, omega)
    assert np.abs(energy / energy[0] - 1.0).max() < 1e-11  # observed 4.4e-13


# -- Translation. --------------------------------------------------------------------------------


def test_vacuum_free_fall_is_exact():
    """Case 3: z(3 s) = z0 + g t^2 / 2 = -55.870075 m; RK4 integrates the quadratic exactly.

    A random attitude makes gravity act on all three body axes (the body does not rotate).
    """
    x0 = make_state(pos=[5.0, -3.0, -100.0], q=frames.normalize_quaternion([0.3, -0.5, 0.7, 0.2]))
    final = rigid_body.propagate(x0, ZERO3, ZERO3, 2.5, np.eye(3), G, 0.01, 300)
    # Only rounding remains (observed 7e-14 m over 300 steps); FIDELITY: matches to 1e-12.
    np.testing.assert_allclose(final[sx.POSITION_NED], [5.0, -3.0, -55.870075], rtol=0, atol=1e-12)
    v_ned = frames.body_to_ned(final[sx.Q_BODY_TO_NED], final[sx.VELOCITY_BODY])
    np.testing.assert_allclose(v_ned, [0.0, 0.0, 3.0 * G], rtol=0, atol=1e-12)


# FIDELITY's C_d A = 2.356e-3 m^2 is 0.3 pi (0.05 m)^2 rounded; its v_t = 130.3382 uses the latter.
DRAG_MASS, DRAG_CDA, DRAG_RHO = 2.5, 0.3 * math.pi * 0.05**2, 1.225
DRAG_K = 0.5 * DRAG_RHO * DRAG_CDA  # F = -k |v| v
V_TERMINAL = math.sqrt(DRAG_MASS * G / DRAG_K)  # 130.3382 m/s


def drag_force(x):
    v = x[sx.VEL_U : sx.VEL_W + 1]
    return -DRAG_K * np.linalg.norm(v) * v


def nose_down_state():
    return make_state(q=frames.quaternion_from_euler([0.0, -math.pi / 2, 0.0]))


def test_quadratic_drag_fall_with_drag_at_every_stage():
    """Case 4 with drag re-evaluated at every RK4 stage, composed from the public kernels exactly
    as the simulator does: v = v_t tanh(g t / v_t), z = v_t^2 / g ln cosh(g t / v_t).
    """
    dt, steps = 0.01, 2000
    x = nose_down_state()
    j, j_inv = np.eye(3), np.eye(3)
    k = [np.zeros(sx.NX_RIGID) for _ in range(4)]
    stage = np.zeros(sx.NX_RIGID)
    for _ in range(steps):
        for i, (base, h) in enumerate([(None, 0.0), (0, 0.5 * dt), (1, 0.5 * dt), (2, dt)]):
            point = x if base is None else stage
            if base is not None:
                axpy_into(x, k[base], h, stage, sx.NX_RIGID)
            f = drag_force(point)
            rigid_body.rigid_body_derivative(
                point, *f, 0.0, 0.0, 0.0, DRAG_MASS, j, j_inv, G, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, k[i]
            )
        rk4_combine(x, *k, dt, sx.NX_RIGID)
        frames.normalize_quaternion_inplace(x, sx.Q0)
    t = dt * steps
    v_exact = V_TERMINAL * math.tanh(G * t / V_TERMINAL)
    z_exact = V_TERMINAL**2 / G * math.log(math.cosh(G * t / V_TERMINAL))
    assert V_TERMINAL == pytest.approx(130.3382, abs=1e-4)
    assert v_exact == pytest.approx(118.087974, abs=1e-6) and z_exact == pytest.approx(
        1489.4087, abs=1e-4
    )
    # Smooth problem, g dt / v_t = 7.5e-4: RK4 truncation ~(7.5e-4)^4, so rounding dominates
    # (observed 4.6e-15 / 1.3e-15 relative for v / z, 2.6e-14 off-axis at pitch -90 deg).
    assert x[sx.VEL_U] == pytest.approx(v_exact, rel=1e-12)
    assert x[sx.POS_D] == pytest.approx(z_exact, rel=1e-12)
    np.testing.assert_allclose(x[[sx.POS_N, sx.POS_E, sx.VEL_V, sx.VEL_W]], 0.0, atol=1e-12)


def test_quadratic_drag_fall_zero_order_hold_per_step():
    """Drag updated once per ``propagate`` step and held (ZOH), as for non-smooth inputs.

    With omega = 0 and the force held, RK4 integrates the step exactly, so the scheme is exactly
    v+ = v + dt a(v), z+ = z + dt v + dt^2 a(v) / 2 (checked to rounding): first order in dt
    against the exact tanh law (and a DOP853 solution of the same ODE).
    """
    duration = 10.0

    def run(dt):
        x = nose_down_state()
        for _ in range(round(duration / dt)):
            x = rigid_body.propagate(x, drag_force(x), ZERO3, DRAG_MASS, np.eye(3), G, dt, 1)
        return x[sx.VEL_U], x[sx.POS_D]

    def recurrence(dt):
        v = z = 0.0
        for _ in range(round(duration / dt)):
            a = G - DRAG_K / DRAG_MASS * v * abs(v)
            v, z = v + dt * a, z + dt * v + 0.5 * dt * dt * a
        return v, z

    ref = solve_ivp(
        lambda _t, y: [G - DRAG_K / DRAG_MASS * y[0] * abs(y[0]), y[0]],
        (0, duration), [0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-12,
    ).y[:, -1]  # fmt: skip
    v_exact = V_TERMINAL * math.tanh(G * duration / V_TERMINAL)
    assert ref[0] == pytest.approx(v_exact, rel=1e-10)
    errors = []
    for dt in (0.02, 0.01):
        v, z = run(dt)
        np.testing.assert_allclose([v, z], recurrence(dt), rtol=1e-12)
        errors.append(abs(v - ref[0]))
    assert 0.9 <= math.log2(errors[0] / errors[1]) <= 1.1  # observed first order
    assert errors[1] / v_exact < 3e-4  # observed 1.8e-4 at dt = 0.01 (first-order ZOH error)


def test_coordinated_level_turn_closes_after_one_period():
    """Case 5: V = 20 m/s, bank 30 deg, full inertia tensor, loads held at trim values."""
    speed, bank, mass = 20.0, math.radians(30.0), 2.5
    inertia = np.array([[0.345, 0.0, -0.03], [0.0, 0.746, 0.0], [-0.03, 0.0, 0.876]])
    rate = G * math.tan(bank) / speed  # 0.283094 rad/s
    radius, period = speed / rate, 2 * math.pi / rate
    assert rate == pytest.approx(0.283094, abs=1e-6) and radius == pytest.approx(70.6480, abs=1e-4)
    q = frames.quaternion_from_euler([bank, 0.0, 0.0])
    omega = np.array([0.0, rate * math.sin(bank), rate * math.cos(bank)])
    vel = np.array([speed, 0.0, 0.0])
    gravity_body = frames.ned_to_body(q, [0.0, 0.0, G])
    force = mass * np.cross(omega, vel) - mass * gravity_body
    moment = np.cross(omega, inertia @ omega)
    assert np.linalg.norm(force) / (mass * G) == pytest.approx(1 / math.cos(bank), rel=1e-12)
    x0 = make_state(pos=[0.0, 0.0, -50.0], vel=vel, q=q, omega=omega)
    hist = rigid_body.propagate(
        x0, force, moment, mass, inertia, G, period / 2000, 2000, return_history=True
    )
    # RK4 truncation at dt = T/2000: observed 2.8e-10 m closure (as FIDELITY), 2.1e-10 m radius.
    np.testing.assert_allclose(hist[-1, sx.POSITION_NED], x0[sx.POSITION_NED], rtol=0, atol=2e-9)
    centre = np.array([0.0, radius, -50.0])  # right turn from heading north: centre to the east
    dist = np.linalg.norm(hist[:, sx.POSITION_NED] - centre, axis=1)
    np.testing.assert_allclose(dist, radius, rtol=0, atol=2e-9)
    roll, pitch, _ = frames.euler_from_quaternion(hist[-1, sx.Q_BODY_TO_NED])
    # Attitude and rates are steady (omega is held exactly): only rounding, observed 1e-13 deg.
    assert math.degrees(roll) == pytest.approx(30.0, abs=1e-10)
    assert abs(math.degrees(pitch)) < 1e-10
    np.testing.assert_allclose(hist[:, sx.OMEGA_BODY], np.tile(omega, (2001, 1)), atol=1e-12)


# -- Conservation and invariants. ---------------------------------------------------------------


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_quaternion_stays_unit_after_every_step(integrator):
    # Tumbling at up to 9 rad/s; Euler is unstable for this spin at large steps, hence dt = 1e-3.
    x0 = make_state(vel=[5.0, 0.0, 0.0], omega=[7.0, -4.0, 9.0])
    hist = rigid_body.propagate(
        x0, [1.0, 2.0, 3.0], [0.1, -0.2, 0.3], 1.0, ASYM_J, G, 1e-3, 2000, integrator,
        return_history=True,
    )  # fmt: skip
    norms = np.linalg.norm(hist[:, sx.Q_BODY_TO_NED], axis=1)
    assert np.abs(norms - 1.0).max() < 1e-12


def test_energy_conserved_in_uniform_gravity_while_spinning():
    """E = m |v|^2 / 2 + omega^T J omega / 2 - m g z (NED), asymmetric tumbling body, 5 s."""
    mass = 2.5
    q0 = frames.quaternion_from_euler([0.4, -0.3, 2.0])
    x0 = make_state(pos=[0.0, 0.0, -100.0], vel=[15.0, -3.0, 4.0], q=q0, omega=[0.5, 0.0, 3.0])
    hist = rigid_body.propagate(x0, ZERO3, ZERO3, mass, ASYM_J, G, 1e-3, 5000, return_history=True)
    v, omega = hist[:, sx.VELOCITY_BODY], hist[:, sx.OMEGA_BODY]
    energy = (
        0.5 * mass * np.sum(v * v, axis=1)
        + 0.5 * np.einsum("ni,ij,nj->n", omega, ASYM_J, omega)
        - mass * G * hist[:, sx.POS_D]
    )
    # Total 2.76e3 J; observed drift 3.9e-13 relative (truncation of the rotating-frame terms).
    assert np.abs(energy / energy[0] - 1.0).max() < 3e-12


def test_rotor_gyroscopic_precession_direction_and_closed_form():
    """Sphere J = I 1 with rotor momentum h along +x (nose) and a pitch-up rate q0.

    omega_dot = -J^-1 omega x h = (h/I) x_hat x omega, so (q, r) = q0 (cos Wt, sin Wt), W = h/I:
    pitching up with a nose-pointing rotor momentum yaws the nose right (r > 0).
    """
    inertia_scalar, h_x, q0 = 0.5, 0.2, 0.3
    inertia, h = inertia_scalar * np.eye(3), np.array([h_x, 0.0, 0.0])
    x0 = make_state(omega=[0.0, q0, 0.0])
    hist = rigid_body.propagate(
        x0, ZERO3, ZERO3, 1.0, inertia, 0.0, 1e-3, 2000, rotor_momentum_body_nms=h,
        return_history=True,
    )  # fmt: skip
    assert hist[1, sx.OMEGA_R] > 0.0
    t = np.arange(2001) * 1e-3
    w = h_x / inertia_scalar
    expected = np.c_[np.zeros_like(t), q0 * np.cos(w * t), q0 * np.sin(w * t)]
    # Smooth, W dt = 4e-4: RK4 error ~ (W dt)^4 q0 W t ~ 1e-14; rounding dominates.
    np.testing.assert_allclose(hist[:, sx.OMEGA_BODY], expected, rtol=0, atol=1e-12)
    h_n = inertial_momentum(hist, inertia, rotor=h)
    np.testing.assert_allclose(h_n, np.tile(h_n[0], (2001, 1)), rtol=0, atol=1e-12)


def test_rotor_spin_up_reaction_rolls_the_body_the_other_way():
    """h_dot along +x with omega along x only: omega_x_dot = -h_dot / Ixx exactly."""
    inertia = np.diag([0.345, 0.746, 0.876])
    final = rigid_body.propagate(
        make_state(), ZERO3, ZERO3, 1.0, inertia, 0.0, 1e-3, 1000,
        rotor_momentum_body_nms=[0.01, 0.0, 0.0], rotor_momentum_rate_body_nm=[0.05, 0.0, 0.0],
    )  # fmt: skip
    np.testing.assert_allclose(final[sx.OMEGA_BODY], [-0.05 / 0.345, 0.0, 0.0], atol=1e-14)


def test_derivative_wrapper_gravity_and_kinematics():
    """Level, heading north at 10 m/s, no loads: v_dot = (0, 0, g), p_dot = (10, 0, 0)."""
    x = make_state(vel=[10.0, 0.0, 0.0])
    d = rigid_body.derivative(x, ZERO3, ZERO3, 2.0, np.eye(3), G)
    np.testing.assert_allclose(d, make_state(pos=[10.0, 0, 0], vel=[0, 0, G], q=np.zeros(4)))
    x[sx.OMEGA_BODY] = [0.0, 0.0, 1.0]  # yaw rate: velocity turns left in body axes (-omega x v)
    d = rigid_body.derivative(x, ZERO3, ZERO3, 2.0, np.eye(3), G)
    assert d[sx.VEL_V] == pytest.approx(-10.0)


# -- Contracts. ---------------------------------------------------------------------------------


def random_batch(n, seed):
    rng = np.random.default_rng(seed)
    x = np.zeros((n, sx.NX_RIGID))
    x[:, sx.POSITION_NED] = rng.normal(0, 10, (n, 3))
    x[:, sx.VELOCITY_BODY] = rng.normal(0, 5, (n, 3))
    x[:, sx.Q_BODY_TO_NED] = frames.normalize_quaternion(rng.normal(size=(n, 4)))
    x[:, sx.OMEGA_BODY] = rng.normal(0, 2, (n, 3))
    a = rng.normal(size=(n, 3, 3))
    inertia = 0.1 * np.einsum("nij,nkj->nik", a, a) + 0.2 * np.eye(3)
    return dict(
        state=x, force_body_n=rng.normal(0, 5, (n, 3)), moment_body_nm=rng.normal(0, 0.1, (n, 3)),
        mass_kg=rng.uniform(1, 3, n), inertia_kg_m2=inertia, gravity_m_s2=G,
        rotor_momentum_body_nms=rng.normal(0, 0.01, (n, 3)),
    )  # fmt: skip


def test_batch_equals_single_runs_bit_for_bit():
    args = random_batch(7, 0)
    batch = rigid_body.propagate(**args, dt_s=0.005, steps=300)
    for i in range(7):
        single = {k: (v[i] if isinstance(v, np.ndarray) else v) for k, v in args.items()}
        np.testing.assert_array_equal(
            rigid_body.propagate(**single, dt_s=0.005, steps=300), batch[i]
        )


def test_shapes_history_and_zero_steps():
    args = random_batch(3, 1)
    assert rigid_body.propagate(**args, dt_s=0.01, steps=4, return_history=True).shape == (5, 3, 13)
    single = {k: (v[0] if isinstance(v, np.ndarray) else v) for k, v in args.items()}
    hist = rigid_body.propagate(**single, dt_s=0.01, steps=4, return_history=True)
    assert hist.shape == (5, 13)
    np.testing.assert_array_equal(hist[-1], rigid_body.propagate(**single, dt_s=0.01, steps=4))
    same = rigid_body.propagate(**args, dt_s=0.01, steps=0)
    np.testing.assert_array_equal(same, args["state"])
    assert same is not args["state"]


def test_disable_jit_subprocess_gives_the_same_result(tmp_path):
    """NUMBA_DISABLE_JIT=1 runs the same kernels as plain Python: agreement to 1e-12."""
    script = textwrap.dedent(
        f"""
        import numpy as np
        from tests.physics.test_rigid_body import random_batch
        from tvc_gym.physics import rigid_body
        args = random_batch(3, 2)
        out = [rigid_body.propagate(**args, dt_s=0.01, steps=100, integrator=m)
               for m in ("rk4", "euler")]
        np.save({str(tmp_path / "out.npy")!r}, np.stack(out))
        """
    )
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    subprocess.run([sys.executable, "-c", script], check=True, cwd=root, env=env, timeout=120)
    args = random_batch(3, 2)
    expected = [
        rigid_body.propagate(**args, dt_s=0.01, steps=100, integrator=m) for m in ("rk4", "euler")
    ]
    np.testing.assert_allclose(
        np.load(tmp_path / "out.npy"), np.stack(expected), rtol=1e-12, atol=1e-12
    )


def test_hot_path_kernels_do_not_allocate(tmp_path):
    """Compile the simulator's scalar kernels in a fresh cache; their LLVM IR has no NRT allocation.

    (Cached code cannot be inspected, hence the subprocess with an empty NUMBA_CACHE_DIR.)
    """
    script = textwrap.dedent(
        """
        import numpy as np
        from tvc_gym.physics import atmosphere as at, frames as fr, integrators as it
        from tvc_gym.physics import rigid_body as rb
        x, out, j = np.zeros(13), np.zeros(13), np.eye(3)
        x[6] = 1.0
        calls = [
            (rb.rigid_body_derivative, (x, *[0.1] * 6, 2.0, j, j, 9.8, *[0.01] * 6, out)),
            (fr.rotate_body_to_ned, (1.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0)),
            (fr.rotate_ned_to_body, (1.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0)),
            (fr.euler_zyx_from_quaternion_scalar, (1.0, 0.0, 0.0, 0.0)),
            (fr.quaternion_from_euler_zyx_scalar, (0.1, 0.2, 0.3)),
            (fr.normalize_quaternion_inplace, (x, 6)),
            (at.atmosphere_scalar, (100.0, False)),
            (at.impact_pressure_scalar, (1e5, 0.1)),
            (at.calibrated_airspeed_scalar, (100.0,)),
            (at.equivalent_airspeed_scalar, (10.0, 1.0)),
            (it.axpy_into, (x, x, 0.1, out, 13)),
            (it.rk4_combine, (x, x, x, x, x, 0.1, 13)),
            (it.euler_update, (x, x, 0.1, 13)),
        ]
        for func, args in calls:
            func(*args)
            ir = "".join(func.inspect_llvm().values())
            assert "NRT_MemInfo_alloc" not in ir and "NRT_Allocate" not in ir, func.__name__
        """
    )
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_DISABLE_JIT"}
    env["NUMBA_CACHE_DIR"] = str(tmp_path)
    subprocess.run([sys.executable, "-c", script], check=True, cwd=root, env=env, timeout=300)


def _valid():
    return dict(
        state=make_state(), force_body_n=ZERO3, moment_body_nm=ZERO3, mass_kg=1.0,
        inertia_kg_m2=np.eye(3), gravity_m_s2=G, dt_s=0.01, steps=10,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"state": np.zeros(12)}, "state must have shape"),
        ({"state": np.zeros((2, 2, 13))}, "state must have shape"),
        ({"state": make_state(pos=[np.nan, 0, 0])}, "state must be finite"),
        ({"state": make_state(q=[1.0, 0.1, 0, 0])}, "unit quaternions"),
        ({"force_body_n": np.zeros(4)}, "force_body_n must be"),
        ({"moment_body_nm": [np.inf, 0, 0]}, "moment_body_nm must be finite"),
        ({"mass_kg": 0.0}, "mass_kg must be > 0"),
        ({"mass_kg": np.ones(2)}, r"mass_kg must be a scalar or shape \(1,\)"),
        ({"inertia_kg_m2": np.array([[1, 0.5, 0], [0, 1, 0], [0, 0, 1.0]])}, "symmetric"),
        ({"inertia_kg_m2": np.diag([1.0, -1.0, 1.0])}, "positive definite"),
        ({"gravity_m_s2": np.nan}, "gravity_m_s2 must be finite"),
        ({"dt_s": 0.0}, "dt_s must be"),
        ({"dt_s": np.nan}, "dt_s must be"),
        ({"steps": -1}, "steps must be"),
        ({"steps": 2.5}, "steps must be"),
        ({"integrator": "rk45"}, r"integrator must be one of \('rk4', 'euler'\)"),
    ],
)
def test_bad_input_raises(change, match):
    with pytest.raises(ValueError, match=match):
        rigid_body.propagate(**{**_valid(), **change})
