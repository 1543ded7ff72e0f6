"""The check at a run's head (``run_record``, 20 s of motion) against ``uwoc-mj check`` (the
whole motion) on a short docking approach that closes only after the head's window (fresh19's
s03, finding F3): the head judged INFEASIBLE on its first 20 s where the whole motion brings
the link within; a head refusal is now made on the standalone check's window, so the two give
the same verdict. And a beam fixed to the hull judged against the pointing sample's own in-view
level, not only the data margin (fresh19's s14, finding F4)."""

from __future__ import annotations

import pytest

from uwoc_mj.design.check import INFEASIBLE, MOTION_SIMULATION_S, check, run_record
from uwoc_mj.scenario import load
from uwoc_mj.sim.world import World

START_M, SPEED_M_S, DURATION_S = 42.0, 1.0, 50.0
DOCKING = f"""\
name = "short_docking"
duration_s = {DURATION_S}
[water]
preset = "clear_ocean"
surface_z_m = 100.0
[transmitter]
position_m = [{START_M}, 0.0, 2.0]
optical_power_w = 2.0
half_power_angle_deg = 20.0
wavelength_nm = 520.0
[transmitter.drift]
kind = "path"
waypoints_m = [[2.0, 0.0, 2.0]]
speed_m_s = {SPEED_M_S}
loop = false
[channel]
sunlight = 0.0
"""


def _written(folder, name: str, text: str):
    path = folder / f"{name}.toml"
    path.write_text(text)
    return load(path)


@pytest.fixture(scope="module")
def docking(tmp_path_factory):
    return _written(tmp_path_factory.mktemp("docking"), "short_docking", DOCKING)


def test_the_window_alone_refuses_what_the_whole_motion_passes(docking):
    """The premise: the range closes (18.98 m) at about 23 s, after the head's 20 s."""
    window = check(docking, motion_s=MOTION_SIMULATION_S)
    whole = check(docking)
    assert window.motion_s == MOTION_SIMULATION_S and not window.feasible
    assert whole.motion_s == DURATION_S and whole.feasible
    assert any("the motion brings it within at 2" in v.reason for v in whole.verdicts)


def test_the_run_head_agrees_with_the_standalone_check(docking):
    whole = check(docking)
    head = run_record(docking, World(docking))
    assert head["feasible"] == whole.feasible
    assert head["motion_s"] == DURATION_S
    assert [v["reason"] for v in head["verdicts"]] == [v.reason for v in whole.verdicts]


def test_a_head_refusal_on_the_whole_motion_stays(tmp_path):
    """Too short a run for the approach (it closes at about 23 s of 24 s): both refuse, the
    head on the whole motion."""
    short = _written(tmp_path, "shorter_docking",
                     DOCKING.replace(f"duration_s = {DURATION_S}", "duration_s = 24.0"))
    head = run_record(short, World(short))
    assert head["feasible"] is False and not check(short).feasible
    assert head["motion_s"] == 24.0


# F4: a beam fixed to the hull, budgeted against the pointing sample's own in-view level (fresh19's
# s14: a 1 deg laser 40 m away in pure sea, its hull moving 2 m sideways, a lens and a PIN on the
# paper chain): the data margin lasts to 2.08 deg off the beam, the sample (0.193 V aligned
# against a 0.158 V level) only to 0.32 deg, and the still gimbal's run was in view 11.3 %.
FIXED_BEAM = """\
name = "fixed_laser_40m"
duration_s = 40.0
[water]
preset = "pure_sea"
surface_z_m = 100.0
[transmitter]
position_m = [40.0, 0.0, 2.0]
beam = "gaussian"
divergence_deg = 1.0
optical_power_w = 1.0
wavelength_nm = 450.0
[transmitter.drift]
kind = "path"
waypoints_m = [[40.0, 2.0, 2.0]]
speed_m_s = 0.1
[receiver]
optics = "lens"
spot_diameter_m = 0.001
[estimator]
kind = "belief"
[channel]
sunlight = 0.0
"""


@pytest.fixture(scope="module")
def fixed_beam(tmp_path_factory):
    return _written(tmp_path_factory.mktemp("fixed"), "fixed_laser_40m", FIXED_BEAM)


def test_a_fixed_beam_is_refused_where_its_sample_leaves_the_in_view_level(fixed_beam):
    import math

    import numpy as np

    result = check(fixed_beam)
    assert not result.feasible  # main 137ca5b: feasible, "down >= 28 %"

    from uwoc_mj.design.check import _FIXED_VIEW_KEY, _pointing_sample_v, simulate_motion

    (verdict,) = [v for v in result.verdicts if "pointing sample, aligned" in v.reason]
    assert verdict.level == INFEASIBLE
    assert "transmitter.steering" in verdict.change and "channel.gain_v_m2" in verdict.change
    # The angle by hand: the Gaussian beam's exp(-2 theta^2 / w^2) (w the 1/e^2 half-angle, 1
    # deg) at the sample's ratio over the level, against the margin's 2.08 deg.
    world = World(fixed_beam)
    sample_v, in_view_v, rho = _pointing_sample_v(world)
    by_hand = 1.0 * math.sqrt(math.log(sample_v / in_view_v) / 2.0)
    assert result.pointing[_FIXED_VIEW_KEY] == pytest.approx(by_hand, rel=2e-3)
    assert 0.25 < by_hand < 0.4
    # The share in view named is the motion's aligned sample at the level, the still gimbal's
    # (11.3 % in fresh19's run of the same file).
    m = simulate_motion(fixed_beam, world, fixed_beam.duration_s)
    share = float(np.mean(m.los & (np.nan_to_num(m.x1_v) * rho >= in_view_v)))
    assert 0.05 < share < 0.2 and m.los.all()
    assert f"clear, {1.0 - share:.0%} of the 40 s simulated" in verdict.reason
    head = run_record(fixed_beam, World(fixed_beam))
    assert head["feasible"] is False



# A zoo link (report half, case 147 of seed 2026, measured at ee40801): a 7 deg beam fixed
# to a hull on a random walk 2.8 m away in pure sea, into a focused lens on the physical
# chain; the belief's run was lit all 60 s (`light_available` 1.00) and in view 0.997.
LIT_ALL_RUN = {
    "name": "zoo_147", "seed": 988, "duration_s": 60.0,
    "water": {"preset": "pure_sea", "surface_z_m": 16.28894336828393},
    "transmitter": {"position_m": [2.8059773548660654, 0.0, 2.0],
                    "wavelength_nm": 470.88619214160644, "beam": "gaussian",
                    "divergence_deg": 7.02067971564788, "beam_waist_m": 0.001974722661793018,
                    "optical_power_w": 0.10906655127057274,
                    "drift": {"kind": "random_walk", "sigma_n": 0.18964759266072026,
                              "tau_s": 12.589710046614636}},
    "receiver": {"optics": "lens", "focal_length_m": 0.025134425872215215,
                 "detector_diameter_m": 0.0025115573195708136,
                 "spot_diameter_m": 0.00044625355201726753,
                 "aperture_diameter_m": 0.036772873538496016, "axes": ["pan", "tilt"],
                 "initial_pan_deg": -0.8391806477970238,
                 "initial_tilt_deg": 0.22804168924319346},
    "channel": {"model": "physical"}, "estimator": {"kind": "belief"},
}


def test_the_physical_chain_is_not_judged_at_the_starts_level():
    """On the physical chain the automatic gain moves the noise floor, and so the in-view
    level, with the light: the fixed beam's sample is not judged against the start's level
    there. Judged so, the link above was refused (its sample 39.6 dB over the start's level,
    "under it" 61 % of the motion) though lit all run and held; the data margin's verdict
    is left to judge the beam."""
    result = check(LIT_ALL_RUN)
    assert not [v for v in result.verdicts if "pointing sample, aligned" in v.reason]
    assert result.feasible
