"""The lens and quadrant receivers' compiled responses (optics/receivers.c) against their
Python reference (optics/receivers.py): equal bit for bit, nan and signed zeros included, on
whole spots, spots on the detector's edge (the sunflower count) and spots off it."""

import math
import random
import warnings

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.optics import receivers
from uwoc_mj.optics.receivers import LensReceiver, QuadrantDetector

native = receivers._NATIVE
pytestmark = pytest.mark.skipif(native is None, reason="uwoc_mj.optics._receivers not built")

CONFIGS = [QuadrantDetector.Config(),  # the defaults: a 0.2 mm spot on a 2 mm detector
           QuadrantDetector.Config(spot_diameter_m=0.0015),  # a wide spot: mostly on the edge
           QuadrantDetector.Config(focal_length_m=0.05, detector_diameter_m=0.001,
                                   spot_diameter_m=0.0005)]


def _same(a: float, b: float) -> bool:
    """Equal, with the same sign (0.0 and -0.0 apart), or both nan."""
    return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1.0, a)
                                                 == math.copysign(1.0, b))


@pytest.fixture
def python_only(monkeypatch):
    """receivers.py with its Python arithmetic only: the reference."""
    def use():
        monkeypatch.setattr(receivers, "_overlap", receivers.disc_overlap_fraction)
        monkeypatch.setattr(receivers, "_quadrant_reading", receivers.quadrant_reading)
        monkeypatch.setattr(receivers, "_NATIVE", None)
    return use


def _angles(seed: int, n: int, reach: float) -> list[float]:
    rng = random.Random(seed)
    return ([rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-7.0, math.log10(reach))
             for _ in range(n)] + [0.0, -0.0, math.nan, reach, -reach, 90.0, 180.0])


@pytest.mark.parametrize("config", CONFIGS)
def test_the_compiled_cuts_are_the_pythons_bit_for_bit(config, python_only):
    from uwoc_mj.sim.pointing import _SLOPE_STEP_DEG

    optics = QuadrantDetector(config)
    aligned = optics.aligned_fraction()
    fast = optics.compiled_cuts(aligned, _SLOPE_STEP_DEG)
    python_only()
    h_deg, h_rad = _SLOPE_STEP_DEG, math.radians(_SLOPE_STEP_DEG)

    def rho(theta_deg):
        t = math.radians(theta_deg)
        return optics.respond(0.0, math.sin(t), math.cos(t)).fraction / aligned

    def qpd(e_rad):
        return optics.respond(0.0, -math.sin(e_rad), math.cos(e_rad)).qpd_pan

    reach = 2.0 * math.degrees(optics.half_fov_rad)  # past the field of view's edge
    for x in _angles(1, 3000, reach):
        assert _same(fast[0](x), rho(x)), x
        assert _same(fast[1](x), (rho(x + h_deg) - rho(x - h_deg)) / (2 * h_deg)), x
        e = math.radians(x)
        assert _same(fast[2](e), qpd(e)), e
        assert _same(fast[3](e), (qpd(e + h_rad) - qpd(e - h_rad)) / (2 * h_rad)), e
    a, r = optics.spot_radius_m, optics.detector_radius_m
    edge = [x for x in _angles(1, 3000, reach)
            if r - a < abs(math.tan(math.radians(x))) * optics.focal_m < r + a]
    assert edge  # the sunflower count was among the cases compared


@pytest.mark.parametrize("config", CONFIGS)
def test_the_compiled_response_in_3d_is_the_pythons_bit_for_bit(config, python_only):
    optics = QuadrantDetector(config)
    lens = LensReceiver(LensReceiver.Config(**dataclasses_fields(config)))
    rng = random.Random(2)
    reach = 2.0 * optics.half_fov_rad
    directions = []
    for _ in range(3000):
        theta, azimuth = reach * rng.random() ** 2, rng.uniform(0.0, 2.0 * math.pi)
        directions.append((math.sin(theta) * math.cos(azimuth),
                           math.sin(theta) * math.sin(azimuth), math.cos(theta)))
    directions += [(0.0, 0.0, 1.0), (0.0, -0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0)]
    fast = [(optics.respond(*v), lens.respond(*v)) for v in directions]
    python_only()
    for v, (quadrant, bare_lens) in zip(directions, fast, strict=True):
        for got, want in ((quadrant, optics.respond(*v)), (bare_lens, lens.respond(*v))):
            flat_got = [got.fraction, got.qpd_pan, got.qpd_tilt, *got.quadrants]
            flat_want = [want.fraction, want.qpd_pan, want.qpd_tilt, *want.quadrants]
            assert all(map(_same, flat_got, flat_want)), (v, got, want)


@pytest.mark.parametrize("config", CONFIGS)
def test_the_compiled_quadrant_respond_is_its_python_reference_bit_for_bit(config):
    """``quadrant_respond`` (receivers_module.c) against ``_respond_python`` on random
    directions: inside the field of view, on the detector's edge, off it, behind the lens,
    on the axis with signed zeros, and not finite."""
    optics = QuadrantDetector(config)
    rng = random.Random(5)
    reach = 2.0 * optics.half_fov_rad
    directions = []
    for _ in range(4000):
        theta, azimuth = reach * rng.random() ** 2, rng.uniform(0.0, 2.0 * math.pi)
        scale = rng.choice([1.0, 1.0, 0.5, 3.0])  # not always a unit vector
        directions.append((scale * math.sin(theta) * math.cos(azimuth),
                           scale * math.sin(theta) * math.sin(azimuth),
                           scale * math.cos(theta) * rng.choice([1.0, 1.0, 1.0, -1.0])))
    directions += [(0.0, 0.0, 1.0), (-0.0, -0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0),
                   (0.0, 0.0, 0.0), (math.nan, 0.0, 1.0), (0.0, math.inf, 1.0)]
    a, r = optics.spot_radius_m, optics.detector_radius_m
    edge = 0
    for v in directions:
        got = native.quadrant_respond(optics.focal_m, a, r, *v)
        want = optics._respond_python(*v)
        assert all(map(_same, [got[0], got[1], got[2], *got[3]],
                       [want.fraction, want.qpd_pan, want.qpd_tilt, *want.quadrants])), v
        assert optics.respond(*v) == receivers.Response(*got) or math.isnan(got[1])
        if v[2] > 0.0 and r - a < optics.focal_m * math.hypot(v[0], v[1]) / v[2] < r + a:
            edge += 1
    assert edge  # the sunflower count was among the cases compared


def dataclasses_fields(config) -> dict:
    import dataclasses

    return {f.name: getattr(config, f.name) for f in dataclasses.fields(config)}


def test_the_compiled_overlap_and_split_match_hand_values():
    a, r = 1e-4, 1e-3
    assert native.overlap(0.0, a, r) == 1.0  # the whole spot on the detector
    assert native.overlap(r + a, a, r) == 0.0  # just off it
    # Two equal discs a radius apart overlap by r^2 (2 pi / 3 - sqrt(3) / 2).
    assert native.overlap(r, r, r) == pytest.approx((2 * math.pi / 3 - math.sqrt(3) / 2)
                                                    / math.pi, rel=1e-14)
    # A whole spot off centre by half its radius: D = (2/pi)(asin 0.5 + 0.5 sqrt 0.75).
    rho, d_pan, d_tilt = native.quadrant(a, r, 1.0, 0.0, 0.5 * a, 0.5 * a)
    assert rho == 1.0 and d_tilt == -0.0
    assert d_pan == pytest.approx(2 / math.pi * (math.pi / 6 + 0.5 * math.sqrt(0.75)),
                                  rel=1e-15)
    # Half the spot off the edge at +y: every counted point lies at y > 0.
    assert native.quadrant(a, r, 1.0, 0.0, r, r)[1] == 1.0


def test_the_pointing_responses_are_the_compiled_cuts_with_their_reference():
    from uwoc_mj.runner import Run

    loop = Run(scenario(duration_s=0.2, receiver={"optics": "quadrant", "axes": ["pan", "tilt"]},
                        channel={"model": "physical"}, estimator={"kind": "quadrant"})).loop
    context = loop.receiver.pointing.context
    for f in (context.response, context.response_slope, context.qpd_response,
              context.qpd_response_slope):
        assert f.pure and f.func in (native.lens_cut, native.lens_cut_slope, native.qpd_cut,
                                     native.qpd_cut_slope)
        for x in (0.3, -0.02, 1e-3):
            assert _same(f(x), f.__wrapped__(x))


def test_the_sample_points_refuse_a_wrong_shape():
    with pytest.raises(ValueError, match="float64"):
        native.sample(np.zeros(3))
    native.sample(receivers._UNIT_DISC)  # stored again: unchanged


def test_without_the_build_the_receivers_use_their_python(monkeypatch):
    import importlib
    import types

    from uwoc_mj.optics import receivers_native

    real = importlib.import_module

    def refuse(name, *args):
        if name == receivers_native.MODULE:
            raise ImportError("no _receivers")
        return real(name, *args)

    monkeypatch.setattr(receivers_native, "_loaded", {})
    monkeypatch.setattr(importlib, "import_module", refuse)
    assert receivers_native.module(receivers._UNIT_DISC) is None
    old = types.SimpleNamespace(layout=receivers_native.LAYOUT - 1)  # another receivers.c
    monkeypatch.setattr(receivers_native, "_loaded", {})
    monkeypatch.setattr(importlib, "import_module", lambda name, *args: old)
    with pytest.warns(RuntimeWarning, match="rebuild it"):
        assert receivers_native.module(receivers._UNIT_DISC) is None
    # A kind whose cuts are not compiled: pointing.py evaluates respond, remembered.
    monkeypatch.setattr(receivers, "_NATIVE", None)
    assert QuadrantDetector(QuadrantDetector.Config()).compiled_cuts(1.0, 1e-4) is None


def test_an_optional_extension_is_none_unbuilt_or_stale_and_loaded_once(monkeypatch):
    """resources.optional_extension, behind the receivers', channel's and tick's loaders: None
    when the import fails or any expected attribute (layout, a count) differs, cached."""
    import importlib
    import types

    from uwoc_mj.resources import build_command, optional_extension

    imports = []
    built = types.SimpleNamespace(layout=2, n_params=8)

    def load(name, *args):
        imports.append(name)
        if name == "absent":
            raise ImportError(name)
        return built

    monkeypatch.setattr(importlib, "import_module", load)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # neither an absent build nor a current one warns
        absent = {}
        assert optional_extension(absent, "absent", {"layout": 2}) is None
        assert "problem" not in absent
        cache = {}
        assert optional_extension(cache, "fits", {"layout": 2, "n_params": 8}) is built
        assert optional_extension(cache, "fits", {"layout": 2, "n_params": 8}) is built
    # A stale build (built, from other C files) is not used, and says so once: what differs
    # and the command that rebuilds it.
    for name, expected, differs in (("stale", {"layout": 2, "n_params": 7}, "n_params 8, "
                                     "expected 7"),
                                    ("old", {"layout": 2, "n_count": 8}, "n_count None, "
                                     "expected 8")):
        stale = {}
        with pytest.warns(RuntimeWarning) as warned:
            assert optional_extension(stale, name, expected) is None
            assert optional_extension(stale, name, expected) is None
        assert len(warned) == 1 and str(warned[0].message) == stale["problem"]
        assert stale["problem"].startswith(f"{name} was built from other C files ({differs})")
        assert build_command() in stale["problem"]
    assert imports == ["absent", "fits", "stale", "old"]
