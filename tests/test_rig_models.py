"""Rig models (synchrosim.rig.models): Eq. (9) with Coulomb sticking and the lathe engagement model.

The exact integrator is checked against the closed-form coast-down and
steady state of Eq. (9), against an independent reference (scipy solve_ivp
with stop events and a root-found breakaway), and on the thesis's numbers
(Appendix A geometry, Table 1 spindles, Table 2 synchronizers).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from synchrosim.rig.models import (gain_frobenius2, gain_transpose, motion_tails, noise_gains,
                                   braking_torque_per_force, coast_down_speed, coast_down_stop_time,
                                   input_torque, simulate_engagement, simulate_spindle, spindle_acceleration,
                                   spindle_speed, steady_state_speed)

# Table 1 (thesis Section 3.1): J [kg m^2], D [kg m^2/s], tau_C [N m]
LOW = (0.0429, 0.026, 0.18)
HIGH = (0.0895, 0.220, 2.07)


def reference(t, drive, J, D, C, w0=0.0, friction=None):
    """Independent integration of J w' = tau - D w - sgn(w)(C + fr): solve_ivp per interval, events, brentq."""
    friction = np.zeros_like(t) if friction is None else friction
    out = [w0]
    w = w0
    for k in range(t.size - 1):
        a, b = t[k], t[k + 1]

        def tau(s):
            return drive[k] + (drive[k + 1] - drive[k]) * (s - a) / (b - a)

        def fr(s):
            return C + friction[k] + (friction[k + 1] - friction[k]) * (s - a) / (b - a)

        s = a
        for _ in range(6):
            if s >= b:
                break
            if w == 0.0:
                g = lambda x: abs(tau(x)) - fr(x)  # noqa: E731
                if g(s) > 0:
                    sb = s
                elif g(b) > 0:
                    sb = brentq(g, s, b, xtol=1e-15, rtol=1e-15)
                else:
                    break
                sign = 1.0 if tau(sb) > 0 else -1.0
                s = sb
            else:
                sign = 1.0 if w > 0 else -1.0

            def rhs(x, y):
                return [(tau(x) - D * y[0] - sign * fr(x)) / J]

            def stop(x, y):
                return y[0] if x > s + 1e-12 else sign

            stop.terminal = True
            sol = solve_ivp(rhs, (s, b), [w], rtol=1e-12, atol=1e-14, events=stop, method="DOP853")
            if sol.t_events[0].size:
                s = float(sol.t_events[0][0])
                w = 0.0
            else:
                w = float(sol.y[0, -1])
                s = b
        out.append(w)
    return np.array(out)


# --------------------------------------------------------------------------- Appendix A conversions

def test_input_torque_and_sensor_ratio_appendix_a():
    # Appendix A: torque = force * 0.16002 / 2; spindle speed = sensor speed * 0.3429
    assert input_torque(25.0, 0.16002) == pytest.approx(25.0 * 0.08001)
    assert np.allclose(spindle_speed([0.0, 10.0, -2.0], 0.3429), [0.0, 3.429, -0.6858])


# --------------------------------------------------------------------------- Eq. 9 closed forms

@pytest.mark.parametrize("cfg", [LOW, HIGH])
@pytest.mark.parametrize("dt", [0.02, 0.1])
def test_coast_down_matches_closed_form(cfg, dt):
    J, D, C = cfg
    t = np.arange(0.0, 5.0, dt)
    w, t_stop = simulate_spindle(t, 0.0, J, D, C, omega0=20.0, return_stop=True)
    assert np.max(np.abs(w - coast_down_speed(t, 20.0, J, D, C))) < 1e-12
    assert t_stop == pytest.approx(float(coast_down_stop_time(20.0, J, D, C)), rel=1e-13)
    assert np.all(w[t > t_stop] == 0.0)          # sticks at rest (Coulomb), never reverses


def test_stop_time_table1_low():
    # Table 1 low: (J/D) ln(1 + D w0 / tau_C) from 20 rad/s
    assert float(coast_down_stop_time(20.0, *LOW)) == pytest.approx(0.0429 / 0.026 * math.log(1 + 0.026 * 20 / 0.18))


def test_constant_drive_settles_at_the_steady_state():
    J, D, C = LOW
    t = np.linspace(0.0, 40.0, 401)
    w = simulate_spindle(t, 1.0, J, D, C)
    assert w[-1] == pytest.approx(float(steady_state_speed(1.0, D, C)), rel=1e-9)
    # exact: w = w_inf (1 - e^{-t D/J}) once started at t = 0 (drive > tau_C at once)
    assert np.allclose(w, (1.0 - C) / D * (1 - np.exp(-t * D / J)), atol=1e-11)


def test_drive_below_coulomb_torque_never_moves():
    # the spindle sticks at rest while |tau_in| <= tau_C (Table 1 high: 2.07 N m)
    t = np.linspace(0.0, 3.0, 151)
    drive = 2.0 * np.sin(np.pi * t / 3.0)            # peaks at 2.0 N m < 2.07 N m
    w = simulate_spindle(t, drive, *HIGH)
    assert np.all(w == 0.0)
    assert np.all(spindle_acceleration(0.0, drive, *HIGH) == 0.0)


def test_breakaway_at_the_coulomb_torque():
    # a ramp 0 -> 4 N m over 2 s crosses tau_C = 2.07 N m at t = 1.035 s: at rest until then
    J, D, C = HIGH
    t = np.linspace(0.0, 2.0, 101)
    w = simulate_spindle(t, 2.0 * t, J, D, C)
    assert np.all(w[t <= 1.035] == 0.0)
    assert np.all(w[t > 1.05] > 0.0)
    assert np.allclose(w, reference(t, 2.0 * t, J, D, C), atol=1e-9)


def test_pull_then_coast_matches_independent_reference():
    J, D, C = LOW
    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.01, 0.03, 160))
    t -= t[0]
    drive = np.where((t > 0.2) & (t < 1.2), 1.6 * np.sin(np.pi * (t - 0.2)) ** 2, 0.0)
    drive += 0.01 * rng.standard_normal(t.size)
    w, t_stop = simulate_spindle(t, drive, J, D, C, return_stop=True)
    ref = reference(t, drive, J, D, C)
    assert np.max(np.abs(w - ref)) < 1e-8
    assert w.max() > 10.0 and w[-1] == 0.0 and math.isfinite(t_stop)


def test_reversal_when_the_drive_exceeds_friction_backwards():
    J, D, C = LOW
    t = np.linspace(0.0, 2.0, 81)
    drive = np.where(t < 1.0, 1.0, -1.0)
    w = simulate_spindle(t, drive, J, D, C)
    assert np.allclose(w, reference(t, drive, J, D, C), atol=1e-8)
    assert w[-1] < 0.0                                # it turns the other way


def test_stick_slip_inside_one_interval():
    # a coarse interval in which the spindle stops and breaks away again
    J, D, C = LOW
    t = np.array([0.0, 0.5, 1.0, 1.5])
    drive = np.array([0.0, -0.1, 3.0, 3.0])
    w = simulate_spindle(t, drive, J, D, C, omega0=1.0)
    assert np.allclose(w, reference(t, drive, J, D, C, w0=1.0), atol=1e-9)


def test_inputs_are_validated():
    with pytest.raises(ValueError, match="drive_torque has shape"):
        simulate_spindle(np.linspace(0, 1, 5), np.zeros(4), *LOW)


# --------------------------------------------------------------------------- engagement (Section 4)

def test_braking_torque_per_force_table2():
    # Table 2: #1 49.1 mm, #2 43.4 mm, 6.7 deg, mu_c 0.13, one cone; sleeve 71.0 / 65.0 mm, COF 0.12
    s = math.sin(math.radians(6.7))
    for dc, ds in ((49.1e-3, 71.0e-3), (43.4e-3, 65.0e-3)):
        cone = braking_torque_per_force(0.13, dc / 2, math.radians(6.7), 1, 0.12, ds / 2, include_fork=False)
        full = braking_torque_per_force(0.13, dc / 2, math.radians(6.7), 1, 0.12, ds / 2)
        assert cone == pytest.approx(0.13 * dc / 2 / s)              # Eq. 4
        assert full - cone == pytest.approx(0.12 * ds / 2)           # Eq. 8


@pytest.mark.parametrize("cfg", [LOW, HIGH])
def test_engagement_at_constant_force_matches_closed_form(cfg):
    J, D, C = cfg
    k = braking_torque_per_force(0.13, 0.02455, math.radians(6.7), 1, 0.12, 0.0355)
    t = np.linspace(0.0, 1.0, 51)
    w, t_sync = simulate_engagement(t, np.full(t.size, 100.0), J, D, C, k, 25.0)
    T = k * 100.0 + C
    assert t_sync == pytest.approx(J / D * math.log(1 + D * 25.0 / T), rel=1e-12)
    assert np.all(w[t > t_sync] == 0.0)
    assert np.allclose(w, coast_down_speed(t, 25.0, J, D, T), atol=1e-12)


def test_engagement_matches_reference_with_varying_force():
    J, D, C = HIGH
    k = braking_torque_per_force(0.13, 0.0217, math.radians(6.7), 1, 0.12, 0.0325)
    t = np.linspace(0.0, 0.8, 41)
    force = np.clip((t - 0.1) * 800.0, 0.0, 120.0) * (1 + 0.05 * np.sin(20 * t))
    w, t_sync = simulate_engagement(t, force, J, D, C, k, 30.0)
    ref = reference(t, np.zeros_like(t), J, D, C, w0=30.0, friction=k * force)
    assert np.max(np.abs(w - ref)) < 1e-8
    # a larger force synchronizes sooner
    _, t_more = simulate_engagement(t, 1.2 * force, J, D, C, k, 30.0)
    assert t_more < t_sync


def test_negative_force_readings_do_not_drive_the_spindle():
    # sensor noise below zero is not a negative friction torque
    J, D, C = LOW
    t = np.linspace(0.0, 0.5, 26)
    w, _ = simulate_engagement(t, np.full(t.size, -50.0), J, D, C, 0.03, 10.0)
    assert np.allclose(w, coast_down_speed(t, 10.0, J, D, C), atol=1e-12)


def test_engagement_acceleration_sign():
    from synchrosim.rig.models import engagement_acceleration

    k = 0.0316
    a = engagement_acceleration(np.array([20.0, 0.0]), 100.0, *LOW, k)
    assert a[0] == pytest.approx(-(k * 100 + 0.18 + 0.026 * 20) / 0.0429)
    assert a[1] == 0.0                                 # synchronized: stays at rest


# --------------------------------------------------------------------------- noise propagation

def test_noise_gain_map_equals_the_finite_difference_jacobian():
    J, D, C = LOW
    t = np.linspace(0.0, 4.0, 81)
    drive = np.where((t > 0.3) & (t < 1.3), 1.5, 0.0) + 0.02 * np.cos(7 * t)
    _, tail = motion_tails(t, drive, J, D, C)
    a, c0, c1 = noise_gains(t, tail, J, D)
    G = np.empty((t.size, t.size))
    eps = 1e-7
    for j in range(t.size):
        up, dn = drive.copy(), drive.copy()
        up[j] += eps
        dn[j] -= eps
        G[:, j] = (simulate_spindle(t, up, J, D, C) - simulate_spindle(t, dn, J, D, C)) / (2 * eps)
    x = np.random.default_rng(1).standard_normal((t.size, 3))
    assert np.allclose(gain_transpose(a, c0, c1, x), G.T @ x, atol=1e-5 * np.abs(G.T @ x).max())
    assert gain_frobenius2(a, c0, c1) == pytest.approx(float((G ** 2).sum()), rel=1e-5)
    # while the spindle sticks a small torque perturbation changes nothing
    assert np.all(G[t < 0.3] == 0.0)


def test_between_samples_is_fourth_order_and_its_transpose():
    from synchrosim.rig.models import between_samples_transpose, between_samples

    # interval means of a cubic: exact after the correction (the trapezoid rule is off by h^2 F''/12)
    t = np.linspace(0.0, 2.0, 21)
    f = t ** 3 - t
    g = between_samples(f, t)
    exact = np.diff(t ** 4 / 4 - t ** 2 / 2) / np.diff(t)
    assert np.allclose(((g[1:] + g[:-1]) / 2)[1:-1], exact[1:-1], atol=1e-12)
    assert not np.allclose(((f[1:] + f[:-1]) / 2)[1:-1], exact[1:-1], atol=1e-4)
    # lines unchanged; uneven sampling left alone
    assert np.allclose(between_samples(3 * t + 1, t), 3 * t + 1)
    uneven = np.concatenate([t[:10], t[10:] + 0.05])
    assert np.array_equal(between_samples(f, uneven), f)
    n = 7
    M = np.column_stack([between_samples(np.eye(n)[:, j]) for j in range(n)])
    y = np.random.default_rng(2).standard_normal((n, 2))
    assert np.allclose(between_samples_transpose(y), M.T @ y)
