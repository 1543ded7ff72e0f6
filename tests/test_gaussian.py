"""The Gaussian beam with a waist (optics/gaussian.py) against independent computations.

The aperture fraction is checked against 2-D quadrature (scipy.integrate.dblquad) over the
disc, in polar coordinates about the aperture centre, on a grid of (s/w, a/w) that includes a
tiny aperture, a beam much narrower than the aperture and apertures far off axis (fractions
down to 1e-100); energy is conserved (hypothesis); the jitter formula is checked by Monte Carlo.
"""

import math
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate

from uwoc_mj.optics import beams, gaussian

#: Float rounding allowed above 1 in P_t f computed through the beam's intensity (a few ulp).
ULP_SLACK = 4 * sys.float_info.epsilon


def beam_fraction(distance_m: float, theta: float, aperture_m: float, waist_m: float,
                  divergence_deg: float, jitter_rad: float = 0.0) -> float:
    """The simulator's collected power over P_t: ``GaussianBeam.collected_w`` of a 1 W beam."""
    config = beams.GaussianBeam.Config(divergence_deg=divergence_deg, beam_waist_m=waist_m,
                                       pointing_jitter_urad=jitter_rad * 1e6)
    return beams.GaussianBeam(config, 1.0).collected_w(math.cos(theta), distance_m, aperture_m)


def quadrature_fraction_log(s: float, a: float) -> float:
    """ln f for a beam of radius 1, by 2-D quadrature over the disc (polar about its centre).

    The irradiance (2/pi) exp(-2 |x|^2) at x = (s + r cos p, r sin p) is scaled by
    exp(2 (s - a)^2) for s > a, so the integrand is at most 1 where it peaks (r = a, p = pi).
    """
    shift = 2.0 * (s - a) ** 2 if s > a else 0.0

    def integrand(p: float, r: float) -> float:
        q2 = s * s + r * r + 2.0 * s * r * math.cos(p)
        return (2.0 / math.pi) * math.exp(-2.0 * q2 + shift) * r

    # The integrand is even in p: integrate p over [0, pi] and double it. Near p = pi (the
    # side facing the beam) it is sharp for large s, so split there.
    total = 0.0
    for p0, p1 in ((0.0, math.pi / 2.0), (math.pi / 2.0, math.pi)):
        value, _ = integrate.dblquad(integrand, 0.0, a, p0, p1, epsabs=0.0, epsrel=1e-11)
        total += value
    return math.log(2.0 * total) - shift


GRID_S = (0.0, 0.3, 1.0, 2.5, 5.0, 8.0)
GRID_A = (1e-3, 0.1, 0.5, 1.0, 2.0, 4.0)


@pytest.mark.parametrize("s", GRID_S)
@pytest.mark.parametrize("a", GRID_A)
def test_disc_fraction_matches_2d_quadrature(s, a):
    f = gaussian.disc_fraction(s, a, 1.0)
    reference = quadrature_fraction_log(s, a)
    if f > 0.5:  # near 1 the absolute error is what matters
        assert abs(f - math.exp(reference)) < 1e-10
    else:
        assert math.log(f) == pytest.approx(reference, rel=1e-8, abs=1e-9)


@pytest.mark.parametrize("s, a", [(8.0, 0.5), (10.0, 1.0), (12.0, 3.0), (15.0, 0.1), (4.0, 1e-9)])
def test_far_tail_matches_quadrature_where_chndtr_fails(s, a):
    """Fractions of 1e-32 to 1e-200, the tail where scipy.special.chndtr can return 0."""
    f = gaussian.disc_fraction(s, a, 1.0)
    assert f > 0.0
    assert math.log(f) == pytest.approx(quadrature_fraction_log(s, a), rel=1e-8)


def test_disc_fraction_is_scale_free_and_exact_on_axis():
    for w in (1e-6, 1e-3, 1.0, 1e3):
        assert gaussian.disc_fraction(0.0, 0.7 * w, w) == pytest.approx(
            1.0 - math.exp(-2.0 * 0.49), rel=1e-14)
        assert gaussian.disc_fraction(1.3 * w, 0.4 * w, w) == pytest.approx(
            gaussian.disc_fraction(1.3, 0.4, 1.0), rel=1e-12)
    # A beam far narrower than the aperture: everything is collected.
    assert gaussian.disc_fraction(0.0, 1.0, 1e-4) == 1.0
    assert gaussian.disc_fraction(0.5, 1.0, 1e-3) == pytest.approx(1.0, abs=1e-15)
    assert gaussian.disc_fraction(0.0, 0.0, 1.0) == 0.0


def test_area_integral_of_the_fraction_is_the_aperture_area():
    """Integral over all aperture positions of f(s) d^2s = pi a^2 (the beam's density
    integrates to 1 and the disc indicator to its area): a conservation identity."""
    for a in (0.2, 1.0, 3.0):
        value, _ = integrate.quad(lambda s, a=a: 2.0 * math.pi * s * gaussian.disc_fraction(
            s, a, 1.0), 0.0, a + 8.0, limit=200, epsabs=0.0, epsrel=1e-10)
        assert value == pytest.approx(math.pi * a * a, rel=1e-8)


def test_fraction_falls_with_offset_and_grows_with_aperture():
    s = np.linspace(0.0, 6.0, 61)
    f = [gaussian.disc_fraction(x, 1.2, 1.0) for x in s]
    assert np.all(np.diff(f) < 0.0)
    radii = np.linspace(0.01, 5.0, 60)
    g = np.array([gaussian.disc_fraction(0.8, r, 1.0) for r in radii])
    assert np.all(np.diff(g) >= 0.0)
    unsaturated = g < 1.0 - 1e-9
    assert np.all(np.diff(g[unsaturated]) > 0.0) and unsaturated.sum() > 40


def test_beam_radius_and_irradiance_by_hand():
    # w0 = 1 mm, 1 mrad (0.0573 deg) at 10 m: sqrt(1e-6 + (10 tan 1e-3)^2) = 1.00000...e-2
    w = gaussian.beam_radius_m(10.0, 1e-3, math.degrees(1e-3))
    assert w == pytest.approx(math.sqrt(1e-6 + (10.0 * math.tan(1e-3)) ** 2), rel=1e-15)
    assert w == pytest.approx(0.0100499, rel=1e-5)
    assert gaussian.beam_radius_m(0.0, 2e-3, 5.0) == 2e-3
    # The irradiance integrates to the power (quadrature over the plane).
    total, _ = integrate.quad(lambda r: 2.0 * math.pi * r * gaussian.irradiance_w_m2(
        0.3, r, 0.01), 0.0, 0.2, epsabs=0.0, epsrel=1e-12)
    assert total == pytest.approx(0.3, rel=1e-10)
    assert gaussian.irradiance_w_m2(1.0, 0.01, 0.01) == pytest.approx(
        2.0 / (math.pi * 1e-4) * math.exp(-2.0), rel=1e-14)


def test_far_field_agrees_with_beams_py():
    """With no waist the fraction on a small aperture is E A / P_t of beams.py's Gaussian, to
    O(theta^2) (beams.py evaluates on the plane normal to the line of sight)."""
    beam = beams.GaussianBeam(beams.GaussianBeam.Config(divergence_deg=2.0, beam_waist_m=0.0),
                              1.0)
    d, a = 20.0, 1e-4
    for theta_deg in (0.0, 0.5, 1.0, 2.0):
        theta = math.radians(theta_deg)
        mine = beam.collected_w(math.cos(theta), d, a)
        theirs = beam.irradiance_w_m2(d, math.cos(theta)) * math.pi * a * a
        assert mine == pytest.approx(theirs, rel=max(1e-6, 2.0 * theta * theta))


def test_the_beams_collected_power_has_the_disc_geometry():
    # On axis at the exit plane the waist alone sets the fraction.
    assert beam_fraction(1e-9, 0.0, 1e-3, 2e-3, 0.001) == pytest.approx(
        1.0 - math.exp(-2.0 * 0.25), rel=1e-6)
    # Off axis: s = d sin(theta), w at z = d cos(theta). The beam has only cos(theta), so its
    # s = d sqrt(1 - cos^2) carries a relative rounding of about 1e-16 / theta^2.
    d, theta, a, w0, div = 8.0, 0.003, 0.01, 3e-3, 0.1
    w = gaussian.beam_radius_m(d * math.cos(theta), w0, div)
    assert beam_fraction(d, theta, a, w0, div) == pytest.approx(
        gaussian.disc_fraction(d * math.sin(theta), a, w), rel=1e-9)
    assert beam_fraction(d, -theta, a, w0, div) == beam_fraction(d, theta, a, w0, div)
    assert beam_fraction(d, math.pi * 0.75, a, w0, div) == 0.0


@settings(max_examples=300, deadline=None)
@given(divergence_deg=st.floats(0.001, 45.0), waist_m=st.floats(1e-5, 0.1),
       distance_m=st.floats(0.01, 200.0), aperture_m=st.floats(1e-4, 1.0),
       theta=st.floats(0.0, 0.6), power_w=st.floats(1e-6, 10.0),
       jitter_rad=st.floats(0.0, 1e-2))
def test_collected_power_never_exceeds_the_transmitted(divergence_deg, waist_m, distance_m,
                                                       aperture_m, theta, power_w, jitter_rad):
    f = beam_fraction(distance_m, theta, aperture_m, waist_m, divergence_deg, jitter_rad)
    assert 0.0 <= f <= 1.0 + ULP_SLACK
    assert power_w * f <= power_w * (1.0 + ULP_SLACK)
    # A larger aperture at the same place never collects less.
    assert beam_fraction(distance_m, theta, 2.0 * aperture_m, waist_m, divergence_deg,
                         jitter_rad) >= f * (1.0 - ULP_SLACK)


def test_dense_grid_energy_conservation():
    for div in (0.001, 0.01, 0.1, 1.0, 5.0, 20.0, 45.0):
        for w0 in (1e-5, 1e-3, 5e-2):
            for d in (0.05, 1.0, 10.0, 100.0):
                for a in (1e-4, 1e-2, 0.5):
                    for theta in (0.0, 1e-4, 1e-2, 0.3):
                        f = beam_fraction(d, theta, a, w0, div)
                        assert 0.0 <= f <= 1.0 + ULP_SLACK


def test_jitter_widens_the_mean_beam_monte_carlo():
    """Mean over Gaussian pointing jitter of the instantaneous fraction = the fraction of a
    beam of radius sqrt(w^2 + 4 d^2 sigma^2) (the module's derivation)."""
    rng = np.random.default_rng(12345)
    d, w, a, s = 50.0, 0.02, 0.01, 0.015
    sigma = 200e-6  # 200 urad per axis: d sigma = 1 cm, comparable to w
    eps = gaussian.draw_jitter_rad(rng, sigma, size=100_000)
    offsets = np.hypot(s - d * eps[:, 0], d * eps[:, 1])
    samples = np.array([gaussian.disc_fraction(x, a, w) for x in offsets])
    mean, sem = samples.mean(), samples.std(ddof=1) / math.sqrt(samples.size)
    expected = gaussian.disc_fraction(s, a, gaussian.jittered_beam_radius_m(w, d, sigma))
    assert abs(mean - expected) < 4.0 * sem
    assert expected == pytest.approx(mean, rel=0.01)
    # And through the simulator's beam: its jitter widens its own radius the same way.
    beam = beams.GaussianBeam(beams.GaussianBeam.Config(
        divergence_deg=0.001, beam_waist_m=w, pointing_jitter_urad=sigma * 1e6), 1.0)
    cos_theta = math.cos(math.asin(s / d))
    widened = gaussian.jittered_beam_radius_m(beam.core_radius_m(d, cos_theta), d, sigma)
    assert beam.collected_w(cos_theta, d, a) == pytest.approx(
        gaussian.disc_fraction(s, a, widened), rel=1e-6)


def test_tilting_the_axis_by_the_drawn_jitter_gives_the_same_mean():
    """The full geometry (tilt_axis, then the emission angle from the dot product) agrees with
    the small-angle offset picture at these angles."""
    rng = np.random.default_rng(7)
    d, a, w0, div, sigma = 30.0, 0.01, 0.01, 0.001, 300e-6
    receiver = np.array([0.0, 0.012, d])
    receiver_dir = receiver / np.linalg.norm(receiver)
    axis = np.array([0.0, 0.0, 1.0])
    eps = gaussian.draw_jitter_rad(rng, sigma, size=40_000)
    values = []
    for ex, ey in eps:
        tilted = gaussian.tilt_axis(axis, ex, ey)
        theta = math.acos(min(1.0, float(np.dot(tilted, receiver_dir))))
        values.append(beam_fraction(float(np.linalg.norm(receiver)), theta, a, w0, div))
    values = np.array(values)
    theta0 = math.acos(receiver_dir[2])
    expected = beam_fraction(float(np.linalg.norm(receiver)), theta0, a, w0, div, sigma)
    assert abs(values.mean() - expected) < 4.0 * values.std(ddof=1) / math.sqrt(values.size)


def test_tilt_axis_is_a_rotation():
    for axis in ([0, 0, 1], [1, 2, 3], [0, -1, 0]):
        n = np.asarray(axis, float) / np.linalg.norm(axis)
        t = gaussian.tilt_axis(axis, 3e-3, -4e-3)
        assert np.linalg.norm(t) == pytest.approx(1.0, abs=1e-15)
        assert math.acos(float(np.dot(n, t))) == pytest.approx(5e-3, rel=1e-9)
    assert np.allclose(gaussian.tilt_axis([0, 0, 2], 0.0, 0.0), [0, 0, 1])


def test_draw_jitter_is_reproducible_and_has_the_rms():
    a = gaussian.draw_jitter_rad(np.random.default_rng(3), 5e-6, size=(1000, 3))
    b = gaussian.draw_jitter_rad(np.random.default_rng(3), 5e-6, size=(1000, 3))
    assert a.shape == (1000, 3, 2)
    assert np.array_equal(a, b)
    assert gaussian.draw_jitter_rad(np.random.default_rng(0), 1e-6).shape == (2,)
    big = gaussian.draw_jitter_rad(np.random.default_rng(1), 5e-6, size=200_000)
    assert big.std(axis=0) == pytest.approx([5e-6, 5e-6], rel=0.01)


def test_beam_quality():
    # A diffraction-limited 520 nm beam with w0 = 1 mm diverges lambda/(pi w0) = 0.1655 mrad.
    div = math.degrees(520e-9 / (math.pi * 1e-3))
    assert gaussian.beam_quality_m2(1e-3, div, 520.0) == pytest.approx(1.0, rel=1e-12)


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError):
        gaussian.beam_radius_m(1.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        gaussian.disc_fraction(0.0, -1.0, 1.0)
    with pytest.raises(ValueError):
        gaussian.draw_jitter_rad(np.random.default_rng(0), -1.0)


def test_the_beams_collected_power_is_cheap():
    """Called once per control period, so it stays float arithmetic: its Python frames and the
    C functions it calls, counted with ``sys.setprofile`` (the same on any machine, whatever
    its load; the project never asserts a time), are the beam's own few and math's."""
    beam = beams.GaussianBeam(beams.GaussianBeam.Config(divergence_deg=0.05, beam_waist_m=0.002),
                              1.0)
    args = (math.cos(0.001), 5.0, 0.01)
    beam.effective_pattern(*args)  # scipy's ufunc looked up once
    frames, c_calls = [], []

    def profile(frame, event, arg):
        if event == "call":
            frames.append(frame.f_code.co_qualname)
        elif event == "c_call":
            c_calls.append(f"{getattr(arg, '__module__', None)}.{arg.__qualname__}")

    sys.setprofile(profile)
    try:
        beam.effective_pattern(*args)
    finally:
        sys.setprofile(None)
    assert len(frames) <= 4, frames
    c_calls.remove("sys.setprofile")  # the profile's own switch-off
    assert all(c.split(".")[0] in ("builtins", "math") for c in c_calls), c_calls
