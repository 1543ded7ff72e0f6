"""benchmarks/oracle_light.py: the gimbal pointed at the truth, and the zoo's light available
(``zoo.light_at_receiver``) against what that perfectly pointed receiver sees (docs/zoo.md,
"Light available")."""

import numpy as np
import pytest


@pytest.fixture(scope="module")
def tool(load_benchmark):
    return load_benchmark("oracle_light")


def _swaying(power_w: float) -> dict:
    """A lens receiver 5 m from a 2 deg laser whose hull sways 0.6 m sideways over 8 s (its
    beam, fixed to the hull, leaves the receiver at the swing's ends), started 1 deg off."""
    return {
        "name": "hand_sway", "seed": 3, "duration_s": 6.0,
        "water": {"preset": "clear_ocean"},
        "transmitter": {"position_m": [5.0, 0.0, 2.0], "wavelength_nm": 520.0,
                        "beam": "gaussian", "divergence_deg": 2.0, "beam_waist_m": 1e-3,
                        "optical_power_w": power_w,
                        "drift": {"kind": "sway", "amplitude_m": [0.0, 0.6, 0.0],
                                  "period_s": 8.0}},
        "receiver": {"optics": "lens", "focal_length_m": 0.02, "detector_diameter_m": 0.002,
                     "spot_diameter_m": 0.0004, "aperture_diameter_m": 0.029,
                     "axes": ["pan"], "initial_pan_deg": 1.0},
        "channel": {"model": "physical"},
        "estimator": {"kind": "circular_scan"},
        "controller": {"kind": "lqr"},
    }


def test_the_oracle_points_at_the_truth_and_the_zoo_light_is_what_it_sees(tool):
    trace, scenario = tool.oracle_run(_swaying(0.003))
    t = trace["t_s"]
    # The truth (the trace's own misalignment) within a tenth of the 2.86 deg half field of
    # view once the start's 1 deg is taken up; no scan: the detector is the axis.
    assert np.degrees(np.abs(trace["phi_rad"][t >= 1.0])).max() < 0.3
    assert np.degrees(np.abs(trace["psi_rad"])).max() < 1e-3  # at rest (the joint jostled)
    assert np.all(trace["pointing_loss_db"] < 10.0)  # in view by the zoo's measure all run
    lit = tool.zoo.light_at_receiver(trace, scenario)
    seen = trace["in_view"] > 0.5  # the detector's signal above its in-view level
    assert 0.2 < seen.mean() < 0.9  # the beam leaves the receiver and comes back
    assert np.array_equal(lit, seen)  # period by period


def test_judge_counts_what_the_oracle_sees_against_the_zoo_light(tool):
    case = {"table": _swaying(0.003),
            "info": {"index": 0, "family": "lens_focused", "motion": "sway",
                     "turbulence": False, "half_fov_deg": 2.86}}
    r = tool.judge(case)
    assert r["disagree"] == 0 and r["in_view"] == 1.0
    assert r["sees_light"] == r["light_available"] < 0.9
    assert r["rms_deg"] < 0.3


def test_the_2026_report_half_is_not_run(tool, monkeypatch):
    monkeypatch.setattr("sys.argv", ["oracle_light.py", "--zoo-seed", "2026", "--half", "all"])
    with pytest.raises(SystemExit, match="only --half tune"):
        tool.main()
