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
    scale = ch.beam.source_ring_share / 0.75 * ch.beam.source_radius_m / 0.01
    assert np.allclose(end - led, scale * (starts[1:] - pd), atol=1e-12)


def _gaussian_channel(share=None):
    """A 3 mm laser waist seen from a point-like receiver (a 0.1 mm aperture); ``share``
    replaces the waist's ring share (the uniform disc's 3/4: the placement before)."""
    ch, dist = _channel(0.0, 1e-4, beam={"beam": "gaussian", "beam_waist_m": 0.003})
    if share is not None:
        ch._source_scale = share / 0.75 * ch.beam.source_radius_m / 1e-4
    return ch, dist


def _knife_edge_rms(ch, dist, delta=0.01):
    """The seven rays' blocked share under a straight edge (a 50 m sphere's side, delta in
    front of the source) against the Gaussian's share beyond it by hand, 0.5 erfc(sqrt(2)
    x / w0), x the edge's shadow on the source's plane (x L / (L - delta) from a point
    receiver): RMS over edges at 61 orientations across 60 deg (the ring's symmetry) and
    -2.5 w0 to 2.5 w0."""
    w0, big = ch.beam.source_radius_m, 50.0
    u, e1, e2 = _frame(ch)
    errors = []
    for angle in np.linspace(0.0, math.pi / 3, 61):
        across = math.cos(angle) * e1 + math.sin(angle) * e2
        for x in np.linspace(-2.5, 2.5, 101) * w0 * (dist - delta) / dist:
            ch.spheres = (np.array([ch._led_pos - delta * u + (x + big) * across]),
                          np.array([big]))
            got = 1.0 - ch._aperture_clear(dist)
            hand = 0.5 * math.erfc(math.sqrt(2.0) * x * dist / (dist - delta) / w0)
            errors.append(got - hand)
    return float(np.sqrt(np.mean(np.square(errors))))


def test_a_knife_edge_at_a_laser_blocks_the_gaussians_share():
    """A laser's waist is Gaussian: its ring sits at 0.66 w0 (beams.GAUSSIAN_RING_SHARE), where
    seven equal rays follow 0.5 erfc(sqrt(2) x / w0) best; at the uniform disc's 3/4 (the
    placement before) they were further off. Measured: 0.0406 against 0.0444 RMS, the
    seven rays' resolution."""
    ch, dist = _gaussian_channel()
    assert ch.beam.source_ring_share == 0.66
    assert np.allclose(np.linalg.norm(ch._rays[0][1:] + ch._rays[1][1:] * ch._rays[2][1:, None]
                                      - ch._led_pos, axis=1), 0.66 * 0.003, rtol=1e-6)
    now = _knife_edge_rms(ch, dist)
    before = _knife_edge_rms(*_gaussian_channel(0.75))
    assert now < 0.042 < before, (now, before)
    # the edge far out on either side: all clear, all blocked
    u, e1, _ = _frame(ch)
    for x, clear in ((0.01, 1.0), (-0.01, 0.0)):
        ch.spheres = (np.array([ch._led_pos - 0.01 * u + (x + 50.0) * e1]), np.array([50.0]))
        assert ch._aperture_clear(dist) == clear


def _gaussian_in_disc(centre_m: float, radius_m: float, w0: float) -> float:
    """The share of a Gaussian beam (1/e^2 radius w0) inside a disc of ``radius_m`` whose
    centre is ``centre_m`` off the beam's axis: a 2-d midpoint sum over the disc (1201^2
    points), independent of the package's ``fraction_on_disc``."""
    n = 1201
    s = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    x, y = np.meshgrid(s * radius_m, s * radius_m)
    inside = x * x + y * y <= radius_m * radius_m
    density = 2.0 / (math.pi * w0 * w0) * np.exp(-2.0 * ((x + centre_m) ** 2 + y * y) / w0**2)
    return float(np.sum(density * inside) * (2.0 * radius_m / n) ** 2)


def test_a_bubble_at_a_laser_blocks_the_gaussians_share():
    """Bubbles of 1-4 mm 2 cm in front of the 3 mm waist at random offsets up to 6 mm: the
    rays' blocked share against the Gaussian's share of the bubble's shadow (the tangent cone
    from the point receiver, ``_shadowed``'s geometry) by a midpoint sum; RMS nearer than at
    the uniform disc's placement (measured 0.0662 against 0.0677: seven rays resolve a
    bubble no finer)."""
    rng = np.random.default_rng(5)
    n, delta = 300, 0.02
    radii = rng.uniform(0.001, 0.004, n)
    offsets = 0.006 * np.sqrt(rng.uniform(0.0, 1.0, n))
    angles = rng.uniform(0.0, 2 * math.pi, n)
    rms = {}
    for share in (None, 0.75):
        ch, dist = _gaussian_channel(share)
        u, e1, e2 = _frame(ch)
        errors = []
        for rho, r, a in zip(radii, offsets, angles, strict=True):
            centre = ch._led_pos - delta * u + r * (math.cos(a) * e1 + math.sin(a) * e2)
            ch.spheres = (np.array([centre]), np.array([rho]))
            got = 1.0 - ch._aperture_clear(dist)
            w = centre - ch._pd_pos
            along = float(w @ u)
            shadow = dist * math.tan(math.asin(rho / math.sqrt(w @ w)))
            errors.append(got - _gaussian_in_disc(r * dist / along, shadow, 0.003))
        rms[share] = float(np.sqrt(np.mean(np.square(errors))))
    assert rms[None] < rms[0.75], rms
    assert rms[None] < 0.07, rms
