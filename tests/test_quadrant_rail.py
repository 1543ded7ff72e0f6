"""A quadrant receiver's data amplifiers, one a quadrant (optics/link.py,
``Link.quadrant_saturates``; docs/photodetector.md, "Saturation"): an off-centre spot puts most
of the light on one quadrant, whose amplifier reaches its rail first. The split of the spot
checked by hand against the docs' half-difference formula at two offsets; a run held off
centre is down saturated where its centred spot would not be, the trace's ``saturated`` (the
pointing ADC's clip) staying 0; the pointing ADC's own per-quadrant clip, what the tracker's
sum and differences then read, by hand."""

import math

import numpy as np
import pytest
from helpers import run, scenario

from uwoc_mj.sim.hardware import build_link


def _segment_difference(t: float) -> float:
    """D(s) = (2 / pi) (asin t + t sqrt(1 - t^2)), t = s / a (docs/optics.md), by hand."""
    t = max(-1.0, min(1.0, t))
    return (2.0 / math.pi) * (math.asin(t) + t * math.sqrt(1.0 - t * t))


#: A quadrant receiver 2 m from a 1 W, 2 deg laser in still coastal water: 0.82 mA a quadrant
#: centred, under the 1.35 mA rail (13.5 V over 10 kOhm); one axis, held 0.2 deg off.
CLOSE = dict(duration_s=2.0, water={"preset": "coastal"},
             transmitter={"beam": "gaussian", "divergence_deg": 2.0, "optical_power_w": 1.0,
                          "position_m": [2.0, 0.0, 2.0]},
             receiver={"optics": "quadrant", "axes": ["pan"]},
             controller={"kind": "none"},
             channel={"model": "physical"}, estimator={"kind": "quadrant"})


def test_the_largest_quadrants_rail_at_two_offsets_by_hand():
    link = build_link(scenario(**CLOSE))
    optics, pd = link.optics, link.data_detector
    assert link.rail_share == 0.25
    f, a = optics.focal_m, optics.spot_radius_m
    rail_a = 13.5 / 1e4
    standing = 0.25 * (pd.amps_per_watt * pd.background_power_w + 1e-10)
    for t, d_hand in ((0.5, 0.6090), (1.0, 1.0)):
        # D(0.5) = (2/pi)(asin 0.5 + 0.5 sqrt 0.75) = (2/pi)(0.5236 + 0.4330) = 0.6090
        assert _segment_difference(t) == pytest.approx(d_hand, abs=1e-4)
        psi = math.atan(t * a / f)  # a pan error whose spot is t spot radii off the split
        shares = optics.respond(0.0, math.sin(psi), math.cos(psi)).quadrants
        share = max(shares) / sum(shares)
        assert share == pytest.approx((1.0 + _segment_difference(t)) / 4.0, rel=1e-12)
        # the largest quadrant at its rail: R share P + standing = rail
        p_rail = (rail_a - standing) / (pd.amps_per_watt * share)
        assert p_rail == pytest.approx(link.saturation_power_w / (1.0 + d_hand), rel=1e-4)
        assert link.quadrant_saturates(p_rail * (1 + 1e-9), shares)
        assert not link.quadrant_saturates(p_rail * (1 - 1e-9), shares)
        assert not link.saturates(p_rail)  # the whole detector's aligned rail is not reached
    # centred, the step's rail is the aligned one's
    centred = optics.respond(0.0, 0.0, 1.0).quadrants
    p = link.saturation_power_w
    assert link.quadrant_saturates(p, centred) and not link.quadrant_saturates(
        p * (1 - 1e-9), centred)


def test_a_spot_held_off_centre_is_down_saturated_where_a_centred_one_is_not():
    centred_world, centred = run(**CLOSE)
    tc = centred.trace
    assert np.all(tc.column("link_state") == 0)  # the centred spot: up every step
    off = {**CLOSE, "receiver": {**CLOSE["receiver"], "initial_pan_deg": 0.2}}
    world, r = run(**off)
    t = r.trace
    link = build_link(world.scenario)
    optics, pd = link.optics, link.data_detector
    # by hand, step by step: the spot t = f tan(psi) / a off the split line, its largest
    # quadrant (1 + D) / 4 of the light; at its rail when R share P + standing >= 1.35 mA
    standing = 0.25 * (pd.amps_per_watt * pd.background_power_w + 1e-10)
    psi = t.column("off_axis_rad")
    share = np.array([(1.0 + _segment_difference(optics.focal_m * math.tan(p)
                                                 / optics.spot_radius_m)) / 4.0 for p in psi])
    current = pd.amps_per_watt * share * t.column("received_power_w") + standing
    expected = np.where(current >= 13.5 / 1e4, 4.0, 0.0)
    assert np.all(expected == 4.0)  # 0.2 deg off: D = 1 (the spot wholly on one half)
    assert np.array_equal(t.column("link_state"), expected)
    assert not np.any(t.column("saturated"))  # the pointing ADC did not clip
    m = r.metrics()
    assert m["data_saturated_fraction"] == 1.0 and m["throughput_bps"] == 0.0


def test_the_pointing_adcs_own_clip_is_per_quadrant_and_the_differences_lie():
    """The pointing chain's four ADCs at a fixed gain: the spot's largest quadrant clips at
    the top code while the others read their light, so the sum is short and the difference
    says less than the spot's offset (by hand from the shares and the codes)."""
    fixed = {**CLOSE, "channel": {"model": "physical", "gain_control": "fixed",
                                  "transimpedance_v_a": 7e3}}
    from uwoc_mj.sim.hardware import build_chain

    s = scenario(**fixed)
    chain = build_chain(s, build_link(s))
    full, lsb = chain.full_scale_v, chain.lsb_v
    top = full - lsb
    # Each quadrant's noise-free ADC volts: P share R Z; with the light 3 / 4 : 1 / 4 across
    # the split and 16 mW on the detector, R = 0.356 A/W at 520 nm, at 7e3 V/A: 14.95 V on
    # each of the two bright quadrants (past the 10 V rail: they clip) and 4.98 V on the
    # others; the pan difference reads (2 x 10 - 2 x 4.98) / (2 x 10 + 2 x 4.98) = 0.335,
    # not the spot's 0.5.
    power, vpw = 0.016, chain.volts_per_watt
    shares = (0.375, 0.375, 0.125, 0.125)  # (y+x-, y+x+, y-x+, y-x-): pan half 3/4
    total, pan, tilt = chain.read_quadrants(power * vpw, shares, 1.0, (0.0,) * 4)
    assert chain.saturated
    amps = chain._amps_per_watt
    volts = [min(top, round(power * sh * amps * chain.gain_v_a / lsb) * lsb) for sh in shares]
    assert volts[0] == volts[1] == top and volts[2] < top
    scale = chain.z_ref / chain.gain_v_a
    hand_total = sum(volts) * scale
    assert total == pytest.approx(hand_total, rel=1e-12)
    assert pan == pytest.approx((volts[0] + volts[1] - volts[2] - volts[3]) / sum(volts),
                                rel=1e-12)
    assert pan == pytest.approx(0.335, abs=1e-3)  # the spot's is 0.5: the clip makes it lie
    assert tilt == pytest.approx(0.0, abs=1e-12)


def test_the_check_warns_of_the_pointing_error_that_saturates_a_quadrant():
    """1 W: centred, 9.13 mW puts 0.81 mA on each quadrant, under 1.35 mA; the largest share
    at the rail is 1.35 mA less the background's quarter over R P, 0.42 by hand, reached on
    one axis at D(t) = 4 x 0.42 - 1 (t = 0.55), a pointing error of atan(0.55 a / f) =
    0.16 deg; the run above held 0.21 deg off was down saturated throughout. At 0.2 W even the
    whole spot on one quadrant stays under: no warning."""
    from uwoc_mj.design.check import check

    [rail] = [v for v in check(scenario(**CLOSE), motion=False).verdicts
              if "largest quadrant saturates off centre" in v.reason]
    assert rail.level == "warning"
    assert "a pointing error of 0.16 deg on one axis puts 42% of it on one quadrant" in \
        rail.reason
    link = build_link(scenario(**CLOSE))
    pd = link.data_detector
    standing = 0.25 * (pd.amps_per_watt * pd.background_power_w + 1e-10)
    power = float(rail.reason.split("of the ")[1].split(" mW")[0]) * 1e-3
    needed = (13.5 / 1e4 - standing) / (pd.amps_per_watt * power)
    assert needed == pytest.approx(0.42, abs=0.01)
    # bisect D(t) = 4 needed - 1 by hand
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _segment_difference(mid) < 4 * needed - 1 else (lo, mid)
    optics = link.optics
    assert math.degrees(math.atan(hi * optics.spot_radius_m / optics.focal_m)) == \
        pytest.approx(0.16, abs=0.005)
    faint = {**CLOSE, "transmitter": {**CLOSE["transmitter"], "optical_power_w": 0.2}}
    assert not [v for v in check(scenario(**faint), motion=False).verdicts
                if "saturates" in v.reason]
