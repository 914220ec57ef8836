"""Flex and slosh models against their own analytic behaviour (frequency, decay, statics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import twin
from twin.flex import FlexMode, FlexParams, NotchFilter, mode_shape
from twin.oscillator import free_response, oscillator_step
from twin.slosh import Slosh, SloshParams

G = 32.174049


def _zero_crossings(t, x):
    s = np.sign(x)
    idx = np.flatnonzero(s[1:] != s[:-1])
    return t[idx] - x[idx] * (t[idx + 1] - t[idx]) / (x[idx + 1] - x[idx])


def _measure(t, x):
    """(frequency Hz from zero crossings, log-decrement damping ratio from peaks)."""
    zc = _zero_crossings(t, x)
    f = 1.0 / (2.0 * np.mean(np.diff(zc)))
    peaks = [i for i in range(1, len(x) - 1) if x[i] > x[i - 1] and x[i] >= x[i + 1] and x[i] > 0]
    a = x[peaks]
    delta = np.log(a[0] / a[-1]) / (len(a) - 1)
    zeta = delta / math.sqrt(4 * math.pi**2 + delta**2)
    return f, zeta


def test_oscillator_step_is_exact():
    w, z, h = 7.0, 0.05, 0.04
    x, v = 1.0, 0.0
    for k in range(1, 200):
        x, v = oscillator_step(x, v, 0.0, w, z, h)
        assert x == pytest.approx(free_response(1.0, w, z, k * h), abs=1e-12)
    # constant forcing settles at u / w^2
    x, v = 0.0, 0.0
    for _ in range(5000):
        x, v = oscillator_step(x, v, 3.0, w, z, h)
    assert x == pytest.approx(3.0 / w**2, rel=1e-9)


def test_mode_shape_free_free_nodes():
    phi0, _ = mode_shape(0.0)
    assert phi0 == pytest.approx(1.0)
    assert mode_shape(1.0)[0] == pytest.approx(1.0, rel=1e-6)
    for node in (0.2242, 0.7758):  # first free-free bending nodes
        assert abs(mode_shape(node)[0]) < 2e-3
    assert mode_shape(0.5)[0] == pytest.approx(-0.6078, abs=2e-3)


def test_flex_free_oscillation_frequency_and_decay():
    p = FlexParams()
    fm = FlexMode(p)
    fm.settle(1.0e5)  # static deflection under a load, then release
    eta0 = fm.eta
    assert eta0 == pytest.approx(1.0e5 / (p.gen_mass_slug * p.omega_rad_s**2))
    dt = 0.04
    t = np.arange(1, 400) * dt
    x = []
    for _ in t:
        fm.step(0.0, dt)
        x.append(fm.eta)
    x = np.array(x)
    np.testing.assert_allclose(
        x, [free_response(eta0, p.omega_rad_s, p.zeta, tt) for tt in t], atol=1e-12
    )
    f, zeta = _measure(t, x)
    wd = p.freq_hz * math.sqrt(1 - p.zeta**2)
    assert f == pytest.approx(wd, rel=0.01)
    assert zeta == pytest.approx(p.zeta, rel=0.05)


def test_flex_corrupts_sensors_and_feeds_back():
    fm = FlexMode(FlexParams())
    fm.settle(1.0e5)
    fm.step(0.0, 0.04)
    assert fm.pitch_rate_error_rad_s() != 0.0
    assert fm.nz_error_g() != 0.0
    assert fm.moment_lbft(150.0, 2690.0, 39.56) != 0.0


def test_slosh_free_oscillation_and_gravity_scaling():
    p = SloshParams()
    for nz in (1.0, 1.5):
        s = Slosh(p)
        s.settle(-0.2 * G, nz)  # 0.2 g deceleration: mass sits forward
        xi0 = s.xi
        w = p.omega_1g_rad_s * math.sqrt(nz)
        assert xi0 == pytest.approx(0.2 * G / w**2)
        dt = 0.04
        t = np.arange(1, 2000) * dt
        x = []
        for _ in t:
            s.step(0.0, nz, dt)  # deceleration removed: free oscillation about 0
            x.append(s.xi)
        x = np.array(x)
        f, zeta = _measure(t, x)
        assert f == pytest.approx(p.freq_hz * math.sqrt(nz) * math.sqrt(1 - p.zeta**2), rel=0.01)
        assert zeta == pytest.approx(p.zeta, rel=0.05)


def test_slosh_reactions():
    s = Slosh(SloshParams(mass_lb=2000.0))
    s.settle(-0.2 * G, 1.0)
    # at rest: no dynamic force, the forward offset pitches the nose down
    assert s.force_x_lbf() == 0.0
    assert s.moment_lbft() == pytest.approx(-s.xi * 2000.0)
    s.step(0.0, 1.0, 0.04)
    # released mass accelerates aft: reaction on the tank forward
    assert s.xi_ddot < 0 and s.force_x_lbf() > 0


def test_notch_filter():
    dt = 0.04
    f0 = 4.5
    for f, lo, hi in ((f0, 0.0, 0.05), (0.3, 0.97, 1.03), (0.0, 0.999, 1.001)):
        n = NotchFilter(f0, dt)
        t = np.arange(2000) * dt
        u = np.cos(2 * np.pi * f * t)
        y = np.array([n(v) for v in u])
        gain = np.abs(y[1000:]).max() / np.abs(u[1000:]).max()
        assert lo <= gain <= hi, (f, gain)


def test_public_names():
    assert set(twin.__all__) >= {"Vehicle", "Disturbances", "Touchdown", "fly"}


def test_slosh_stops_at_the_bulkhead():
    s = Slosh(SloshParams(travel_ft=1.0))
    s.settle(-0.9 * G, 1.0)  # would sit 1.1 ft forward: the liquid lies against the bulkhead
    assert s.xi == 1.0
    for _ in range(50):
        s.step(-2.0 * G, 1.0, 0.04)
        assert abs(s.xi) <= 1.0


def test_flex_advance_is_the_step_sequence_bit_for_bit():
    """advance() (one call per control cycle) = modal_force, step, errors, moment in turn."""
    a, b = FlexMode(FlexParams()), FlexMode(FlexParams())
    loads = [(3.0e5 + 1e4 * k, -2.0e4 + 300.0 * k, 5.0e3 * (k > 5)) for k in range(12)]
    for lift, elevon_lift, gear in loads:
        got = a.advance(lift, elevon_lift, gear, 0.04, 250.0, 2690.0, 39.56)
        b.step(b.modal_force(lift, elevon_lift, gear), 0.04)
        want = (b.pitch_rate_error_rad_s(), b.nz_error_g(), b.moment_lbft(250.0, 2690.0, 39.56))
        assert got == want  # exact: the same expressions in the same order
        assert (a.eta, a.eta_dot, a.eta_ddot) == (b.eta, b.eta_dot, b.eta_ddot)
    assert a.eta != 0.0 and got[0] != 0.0


def test_slosh_step_returns_its_force_and_moment():
    s = Slosh(SloshParams())
    s.settle(-3.0, 1.0)
    for k in range(20):
        f, m = s.step(-3.0 + 0.5 * math.sin(k), 1.0 + 0.01 * k, 0.04)
        assert (f, m) == (s.force_x_lbf(), s.moment_lbft())
    assert f != 0.0 and m != 0.0
