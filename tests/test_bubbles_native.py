"""The bubbles' compiled arithmetic against its Python references: a plume's live bubbles
(``Occluders._bubbles``, sim/tick_module.c) bit for bit, and the aperture's seven rays and
their test against the bubbles (``Channel._aperture_clear``, optics/channel.c): the same rays
bit for bit and the same clear fraction, with bubbles on, beside and grazing the rays."""

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.optics import channel_native
from uwoc_mj.runner import Run
from uwoc_mj.sim import tick_native

pytestmark = pytest.mark.skipif(
    channel_native.module() is None or tick_native.module() is None,
    reason="uwoc_mj.optics._channel or uwoc_mj.sim._tick is not built")

PLUMES = [{"position_m": [2.5, 0.0, 0.0], "rate_hz": 40.0, "radius_m": 0.003},
          {"position_m": [2.0, 0.3, 0.5], "rate_hz": 15.0, "radius_m": 0.008,
           "spread_m_s": 0.05}]


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def _loop(**extra):
    s = scenario(duration_s=20.0, channel={"aperture_radius_m": 0.01}, bubble_plumes=PLUMES,
                 water={"surface_z_m": 4.0, "current_m_s": [0.02, -0.01, 0.0]}, **extra)
    loop = Run(s).loop
    loop.begin()
    return loop


def test_the_compiled_bubbles_are_the_references_at_every_time():
    occ = _loop().occluders
    assert len(occ.plumes) == 2 and occ._native is not None
    live = 0
    for t in np.concatenate([np.linspace(0.0, 20.0, 401), occ.plumes[0].release_s[:50]]):
        for plume in occ.plumes:
            centres, radii = occ._bubbles(plume, float(t))
            want_c, want_r = occ._bubbles_python(plume, float(t))
            assert centres.shape == want_c.shape and _bits(centres) == _bits(want_c)
            assert _bits(radii) == _bits(want_r)
            live += len(radii)
    assert live > 1000  # bubbles alive, some of them at the surface already


def test_the_compiled_aperture_test_is_the_references_with_bubbles_on_the_rays():
    loop = _loop()
    ch = loop.receiver.channel
    assert ch._native is not None
    dist = ch.geometry().distance_m
    rng = np.random.default_rng(7)
    pd, led = ch._pd_pos.copy(), ch._led_pos.copy()
    fractions = set()
    for i in range(1500):
        n = int(rng.integers(0, 40))
        along = rng.uniform(-0.05, 1.05, n)[:, None]
        centres = pd + along * (led - pd) + rng.normal(0.0, 0.012, (n, 3))
        radii = rng.uniform(0.001, 0.01, n)
        if i % 5 == 0 and n:  # a bubble grazing the central ray: its radius its distance
            w = centres[0] - pd
            radii[0] = float(np.linalg.norm(w - (w @ ch._ray_dir) * ch._ray_dir))
        ch.spheres = (centres, radii)
        got = ch._aperture_clear(dist)
        rays = [r.copy() for r in ch._rays]
        want = ch._aperture_clear_python(dist)
        assert got == want
        assert all(_bits(a) == _bits(b) for a, b in zip(rays, ch._rays, strict=True))
        fractions.add(want)
    assert len(fractions) >= 6  # from all seven rays blocked to none


def test_the_aperture_rays_and_the_plumes_arrays_are_held_for_the_run():
    """The aperture's compiled calls and the plumes' take their unchanging arrays as held
    buffers (acquired once, not at every call): capsules in the arrays' places, each array
    exported while they live (a resize is refused), and the same rays as the arrays give."""
    loop = _loop()
    ch = loop.receiver.channel
    assert all(type(a).__name__ == "PyCapsule" for a in ch._aperture_args)
    for plume in loop.occluders.plumes:
        assert all(type(a).__name__ == "PyCapsule" for a in plume.held)
        with pytest.raises(ValueError, match="reference"):
            plume.release_s.resize(plume.release_s.size + 1)
    with pytest.raises(ValueError, match="reference"):
        ch._rays[0].resize(30)
    dist = ch.geometry().distance_m
    ch.spheres = (np.zeros((0, 3)), np.zeros(0))
    held = ch._aperture_clear(dist)
    rays = [r.copy() for r in ch._rays]
    assert held == ch._aperture_clear_python(dist)
    assert all(_bits(a) == _bits(b) for a, b in zip(rays, ch._rays, strict=True))


def test_the_compiled_aperture_test_refuses_mismatched_bubbles():
    ch = _loop().receiver.channel
    starts, directions, lengths = ch._rays
    d = ch.data
    with pytest.raises(ValueError, match="centres"):
        ch._native.aperture_unblocked(starts, directions, lengths, 127, np.zeros((3, 3)),
                                      np.zeros(2), d.site_xpos, ch.ids.rx_photodiode_site,
                                      ch._ray_dir, 5.0, 0.0075)
