"""A sliver of a quadrant detector's spot on its edge: the differences say which side it is on.

``receivers.quadrant_reading`` counts a spot's sunflower sample points on either side of each
split line where the spot overlaps the detector's edge. A sliver smaller than one point's share
of the spot (1 / 2048) held none of them, and the differences were 0 / 1: (0, 0), a centred
spot, while the sum (the exact overlap) still had light. Zoo case 78 (tune half) with its
servo uncompensated read (0, 0) at 2.2 deg off a 1.6 deg half field of view every period and
its belief held the gimbal there, sure it was aligned, all 60 s (docs/history/zoo.md, "The
quadrant's sliver"). The differences of such a sliver are the signs of the detector's edge
point nearest the spot's centre: the limit of the exact ones as the sliver shrinks.
"""

from __future__ import annotations

import math

import pytest

import uwoc_mj
from uwoc_mj.optics import receivers

#: Zoo case 78's quadrant receiver (focal length, spot and detector radii, m).
F, A, R = 0.03484606657189789, 0.0007553649282793058 / 2, 0.0019678880917719894 / 2


def _spot(pan_deg: float, tilt_deg: float) -> tuple[float, float, float, float]:
    """(vz, cx, cy, offset) of the spot for a source at (pan, tilt) off the axis."""
    vx, vy = math.tan(math.radians(pan_deg)), math.tan(math.radians(tilt_deg))
    n = math.sqrt(1.0 + vx * vx + vy * vy)
    vx, vy, vz = vx / n, vy / n, 1.0 / n
    cx, cy = -F * vx / vz, -F * vy / vz
    return vz, cx, cy, math.hypot(cx, cy)


READINGS = [receivers.quadrant_reading]
if receivers._NATIVE is not None:
    READINGS.append(receivers._NATIVE.quadrant)


@pytest.mark.parametrize("reading", READINGS, ids=lambda f: f.__module__ or "compiled")
@pytest.mark.parametrize("pan, tilt", [(0.253, -2.219), (-2.219, -0.253), (2.236, 0.0),
                                       (0.0, -2.236), (1.581, 1.581)])
def test_a_sliver_under_one_sample_point_reads_its_sides_not_the_centre(reading, pan, tilt):
    vz, cx, cy, offset = _spot(pan, tilt)
    # The sliver: light on the detector, less than one sample point's share of the spot.
    assert 0.0 < receivers.disc_overlap_fraction(offset, A, R) < 1.0 / receivers._SUNFLOWER_N
    rho, d_pan, d_tilt = reading(A, R, vz, cx, cy, offset)
    assert rho > 0.0
    assert (d_pan, d_tilt) == (float((cy > 0) - (cy < 0)), -float((cx > 0) - (cx < 0)))
    assert abs(d_pan) + abs(d_tilt) >= 1.0  # never (0, 0): the spot is not centred


def test_the_sliver_reading_is_the_same_in_python_and_compiled():
    if receivers._NATIVE is None:
        pytest.skip("uwoc_mj.optics._receivers not built")
    for k in range(200):  # across the edge, where the sliver shrinks to nothing
        e = 1.9 + 0.4 * k / 199
        for pan, tilt in ((e, 0.1), (-0.3, e), (-e, -e / 7)):
            args = (A, R, *_spot(pan, tilt))
            got = receivers._NATIVE.quadrant(*args)
            want = receivers.quadrant_reading(*args)
            assert all(g == w or (math.isnan(g) and math.isnan(w))
                       for g, w in zip(got, want, strict=True)), (pan, tilt, got, want)


#: The zoo's tune case 78 (2026 draw, per-case stream), kept whole: a quadrant receiver 2.2 deg
#: off a still transmitter at 2.4 m, a 1.6 deg half field of view.
ZOO_078 = {
    "name": "zoo_078", "seed": 721, "duration_s": 5.0,
    "water": {"preset": "coastal", "current_m_s": [0.0, 0.0, 0.0],
              "surface_z_m": 31.811294400180017},
    "transmitter": {"position_m": [2.3682445921366995, 0.0, 2.0],
                    "wavelength_nm": 509.59552199635766, "beam": "gaussian",
                    "divergence_deg": 1.9660777230192348,
                    "beam_waist_m": 0.001234407734882558,
                    "optical_power_w": 0.09011015959884772, "drift": {"kind": "none"}},
    "receiver": {"optics": "quadrant", "focal_length_m": 0.03484606657189789,
                 "detector_diameter_m": 0.0019678880917719894,
                 "spot_diameter_m": 0.0007553649282793058,
                 "aperture_diameter_m": 0.048970930174358863, "axes": ["pan", "tilt"],
                 "initial_pan_deg": -2.168706640011854,
                 "initial_tilt_deg": 0.24744770008137287,
                 "gimbal": {"compensation": "off"}},
    "channel": {"model": "physical"},
    "estimator": {"kind": "belief"},
    "controller": {"kind": "lqr"},
}


def test_the_belief_finds_a_quadrant_started_on_the_sliver_with_the_servo_uncompensated():
    """Zoo case 78, ``--stress uncompensated``: out of view all 60 s while its detector read
    (0, 0); with the sliver's sides read, in view within 2 s and to the end (measured 25 Dec
    2026: from 0.9 s)."""
    trace = uwoc_mj.simulate(ZOO_078).trace
    seen = trace["pointing_loss_db"] < 10.0
    assert not seen[0]
    t = trace["t_s"]
    assert seen[t >= 2.0].all()
