"""The source's aperture (optics/channel.py, ``Beam.source_radius_m``; docs/optics.md,
"Blocking: the two apertures"): with ``channel.aperture_radius_m`` > 0 the aperture's ring
rays end on the source's emitting aperture (the LED's optic, ``emitter_diameter_m``; the
laser's waist), so a bubble next to the source blocks its share of the rays, not all of
them. Checked against the geometric answer: the fraction of the source's disc inside the
bubble's shadow cast from the receiver (a circle-circle overlap), per position and on
average over random positions; the compiled rays against their Python reference bit for
bit."""

import math

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.optics.receivers import disc_overlap_fraction
from uwoc_mj.runner import Run


def _channel(emitter_diameter_m: float, aperture_radius_m: float, beam=None):
    transmitter = beam or {"emitter_diameter_m": emitter_diameter_m}
    s = scenario(duration_s=1.0, channel={"aperture_radius_m": aperture_radius_m},
                 transmitter=transmitter, receiver={"initial_pan_deg": 0.0},
                 water={"surface_z_m": 4.0})
    loop = Run(s).loop
    loop.begin()
    ch = loop.receiver.channel
    dist = ch.geometry().distance_m
    return ch, dist


def _frame(ch):
    """The line from the receiver to the source and two unit vectors across it."""
    u = ch._ray_dir.copy()
    e1 = np.cross(u, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    return u, e1, np.cross(u, e1)


def _shadowed(ch, dist, centre, radius):
    """The geometric answer: the share of the source's disc (radius r_s, across the line)
    inside the shadow a sphere casts from the receiver's centre (a point: the aperture is
    0.1 mm here), by hand: the tangent cone of half-angle asin(rho / l) to a sphere l away
    meets the source's plane, L away, in a disc of radius L tan of it, centred where the
    line through the sphere's centre meets it."""
    u, _, _ = _frame(ch)
    w = centre - ch._pd_pos
    along = float(w @ u)
    off = w - along * u
    shadow_r = dist * math.tan(math.asin(radius / math.sqrt(along ** 2 + off @ off)))
    return disc_overlap_fraction(float(np.linalg.norm(off)) * dist / along,
                                 ch.beam.source_radius_m, shadow_r)


def test_a_small_bubble_next_to_the_source_blocks_its_share_not_all():
    # a 3 mm bubble 5 cm in front of a 20 mm emitter, on the line: it covers the centre,
    # not the ring at 7.5 mm; a point source (emitter 0) loses every ray
    for emitter, clear in ((0.02, 6 / 7), (0.0, 0.0)):
        ch, dist = _channel(emitter, 0.01)
        u, _, _ = _frame(ch)
        ch.spheres = (np.array([ch._led_pos - 0.05 * u]), np.array([0.003]))
        assert ch._aperture_clear(dist) == pytest.approx(clear)
        assert ch._aperture_clear_python(dist) == ch._aperture_clear(dist)
    # by hand, the disc's share in the shadow: (3 mm / 10 mm)^2 = 0.09, within one ray
    ch, dist = _channel(0.02, 1e-4)
    u, _, _ = _frame(ch)
    hand = _shadowed(ch, dist, ch._led_pos - 0.05 * u, 0.003)
    assert hand == pytest.approx(0.09 * (dist / (dist - 0.05)) ** 2, rel=1e-3)
    ch.spheres = (np.array([ch._led_pos - 0.05 * u]), np.array([0.003]))
    assert abs((1.0 - ch._aperture_clear(dist)) - hand) < 1 / 7


def test_the_blocked_share_follows_the_geometric_shadow_over_random_positions():
    """A 4 mm bubble 10 cm in front of the 20 mm emitter at random points of a 15 mm disc
    across the line: the seven rays' blocked share averages the disc's shadowed share (both
    (R_shadow / 15 mm)^2 by hand: every point of the source is covered with that
    probability), and position by position it is within 0.08 RMS of it (0.041 measured), where
    a point source (all rays to the LED's centre, all or none) is off by 0.242."""
    rng = np.random.default_rng(11)
    n, rho, delta, spread = 1500, 0.004, 0.1, 0.015
    radius = spread * np.sqrt(rng.uniform(0.0, 1.0, n))
    angle = rng.uniform(0.0, 2 * math.pi, n)
    errors, blocked, exact = {}, [], []
    for emitter in (0.02, 0.0):
        ch, dist = _channel(emitter, 1e-4)
        u, e1, e2 = _frame(ch)
        base = ch._led_pos - delta * u
        got = []
        for r, a in zip(radius, angle, strict=True):
            centre = base + r * (math.cos(a) * e1 + math.sin(a) * e2)
            ch.spheres = (np.array([centre]), np.array([rho]))
            got.append(1.0 - ch._aperture_clear(dist))
            if emitter:
                exact.append(_shadowed(ch, dist, centre, rho))
        got = np.array(got)
        if emitter:
            blocked = got
            shadow_r = rho * dist / (dist - delta)
        errors[emitter] = float(np.sqrt(np.mean((got - np.array(exact)) ** 2)))
    exact = np.array(exact)
    # a point of the source is in the shadow (radius rho L / (L - delta), centred at the
    # offset times L / (L - delta)) with probability (rho / spread)^2, the scale cancelling
    assert spread * dist / (dist - delta) >= 0.01 + shadow_r  # r_s + the shadow
    hand = (rho / spread) ** 2
    sigma = blocked.std() / math.sqrt(n)
    assert abs(exact.mean() - hand) < 4 * exact.std() / math.sqrt(n)
    assert abs(blocked.mean() - exact.mean()) < 4 * sigma
    assert errors[0.02] < 0.08 and errors[0.0] > 0.2  # measured 0.041 and 0.242
    assert errors[0.02] < 0.3 * errors[0.0]


@pytest.mark.parametrize("transmitter", [
    {"emitter_diameter_m": 0.01}, {"emitter_diameter_m": 0.0}, {"emitter_diameter_m": 0.04},
    {"beam": "gaussian", "beam_waist_m": 0.003}])
def test_the_compiled_rays_are_the_references_for_any_source(transmitter):
    ch, dist = _channel(0.0, 0.01, beam=transmitter)
    assert ch._native is not None
    rng = np.random.default_rng(3)
    pd, led = ch._pd_pos.copy(), ch._led_pos.copy()
    seen = set()
    for i in range(400):
        k = int(rng.integers(1, 20))
        along = rng.uniform(0.0, 1.0, k)[:, None] ** (0.2 if i % 2 else 1.0)  # near the LED
        centres = pd + along * (led - pd) + rng.normal(0.0, 0.02, (k, 3))
        radii = rng.uniform(0.001, 0.01, k)
        ch.spheres = (centres, radii)
        got = ch._aperture_clear(dist)
        rays = [r.copy() for r in ch._rays]
        want = ch._aperture_clear_python(dist)
        assert got == want
        assert all(np.array_equal(a.view(np.int64), b.view(np.int64))
                   for a, b in zip(rays, ch._rays, strict=True))
        seen.add(want)
    assert len(seen) >= 4
    # the ring's rays end on the source's aperture: k times their offset from the centre
    starts, _, lengths = ch._rays
    end = starts[1:] + ch._rays[1][1:] * lengths[1:, None]
    scale = ch.beam.source_radius_m / 0.01
    assert np.allclose(end - led, scale * (starts[1:] - pd), atol=1e-12)
