"""Defects a marine-robotics user met on a first day (session 13, 24 Dec 2026), each pinned
by a test that failed before its fix."""

import math

import mujoco
import numpy as np
import pytest
from test_registries import Stare

import uwoc_mj
from uwoc_mj.motion.drift import pushed_body
from uwoc_mj.sim.world import World
from uwoc_mj.tracking.light_evidence import LightEvidence
from uwoc_mj.tracking.registry import TRACKERS

ROV_WALK = {"transmitter.vehicle": "bluerov2_heavy", "transmitter.drift.sigma_n": 0.5}


def test_a_random_walk_push_on_a_bluerov2_acts_at_its_centre_of_mass():
    # The vehicle's hull body is massless (its mass is the welded vehicle body's), and MuJoCo
    # applies xfrc_applied at a body's own centre of mass: the hull's was 5 m from the hull
    # (at the world's [0, 0, 4] for a hull at [5, 0, 2] yawed 180 deg). The push must act
    # where the hull's mass is, the subtree's centre of mass MuJoCo computes.
    s = uwoc_mj.load_scenario("drift_random_walk").with_(ROV_WALK)
    world = World(s)
    model, data = world.model, world.data
    mujoco.mj_forward(model, data)
    hull = world.ids.tx_body
    pushed = pushed_body(model, hull)
    np.testing.assert_allclose(data.xipos[pushed], data.subtree_com[hull], atol=1e-9)
    # The default hull carries its own mass: pushed where it always was.
    default = World(uwoc_mj.load_scenario("drift_random_walk"))
    assert pushed_body(default.model, default.ids.tx_body) == default.ids.tx_body


def test_a_bluerov2_pushed_by_a_random_walk_keeps_its_attitude():
    # A 0.5 N walk through the centre of mass makes no torque; the attitude hold (2 rad/s,
    # up to 14.7 N m in pitch) keeps the hull level. Before the fix the push, 5 m off the
    # hull, pitched it by 35.7 deg within 1.2 s (and a 2 N walk tumbled it at 249 deg/s).
    r = uwoc_mj.simulate("drift_random_walk", duration_s=3.0, overrides=ROV_WALK)
    t = r.trace
    tilt = np.degrees(np.abs(np.c_[t["tx_roll_rad"], t["tx_pitch_rad"]])).max()
    yaw = np.degrees(np.abs(np.unwrap(t["tx_yaw_rad"]) - t["tx_yaw_rad"][0])).max()
    assert tilt < 0.1 and yaw < 0.1, (tilt, yaw)
    # and the walk still pushes it: the hull moves (the force is not lost on the way)
    moved = math.hypot(t["tx_x_m"][-1] - t["tx_x_m"][0], t["tx_y_m"][-1] - t["tx_y_m"][0])
    assert moved > 0.01, moved


def test_a_turn_of_one_sample_shows_no_gradient():
    # first_light_periods defaults to 1 for a user's kind: the supervisor's turn is then one
    # sample, whose trend (jj = 0) cannot be taken out. fit() divided by it.
    for kernel in ("python", "c"):
        turn = LightEvidence(1, 1, kernel=kernel)
        turn.sample(math.log(5.0), [3.0])
        assert turn.fit() is None
        two = LightEvidence(2, 1, kernel=kernel)
        two.sample(math.log(5.0), [3.0, -2.0])
        assert two.fit() is None


class Dither(Stare):
    """A user's scanning tracker that leaves first_light_periods at its default (1): the
    toy stare's kind with pan dithered +-5 deg and phi from each pair of samples,
    V = x1 cos(phi + psi)."""

    def reset(self):
        self._prev, self.nis = None, math.nan
        self.x = np.zeros(3)

    def scan_deg(self, k):
        return (5.0 if k % 2 == 0 else -5.0), 0.0

    def step(self, reading, u_prev):
        psi, v = float(reading.psi_deg[0]), float(reading.v_d)
        if self._prev is not None and abs(psi - self._prev[0]) > 1e-9 and v + self._prev[1] > 0:
            p0, v0 = self._prev
            vp, vm = (v, v0) if psi > p0 else (v0, v)
            a = math.radians(abs(psi - p0) / 2)
            phi = math.degrees(math.atan(-(vp - vm) / (vp + vm) / math.tan(a)))
            self.x = np.array([(vp + vm) / 2, phi, 0.0])
        self._prev = (psi, v)
        return self.x

    def coast(self, u_prev, gimbal_rate_deg=None):
        self._prev = None
        return self.x


@pytest.fixture()
def dither():
    TRACKERS.register("fresh13_dither")(Dither)
    yield
    TRACKERS.unregister("fresh13_dither")


def test_a_users_scanning_tracker_with_the_default_first_light_runs(dither):
    # Before the fix the supervisor's light-evidence test raised ZeroDivisionError at the
    # first move the P controller asked for (0.2 s into the run).
    r = uwoc_mj.simulate("default", duration_s=3.0, controller="p",
                         overrides={"estimator.kind": "fresh13_dither"})
    assert r.trace.rows == 30
    assert np.all(np.isfinite(r.trace["phi_rad"]))
    assert np.any(r.trace["u"] != 0.0)  # the controller moved the gimbal


def test_the_videos_text_box_calls_the_half_field_of_view_so():
    # receiver.fov_deg is the full field of view (60 deg by default); the text box gave its
    # half as "FOV 30.0", which reads as a scenario with a 30 deg field of view.
    from uwoc_mj.outputs import video

    r = uwoc_mj.simulate("default", duration_s=0.3)
    world = World(r.scenario)
    trace = {name: r.trace[name] for name in r.trace}
    with video.FrameRenderer(world.model, trace, width=160, height=120,
                             half_fov_deg=30.0) as renderer:
        lines = [text for text, _ in renderer._text_lines(0.1, 1)]
    off = np.degrees(abs(trace["off_axis_rad"][1]))
    assert f"off axis {off:.1f} deg (half FOV 30.0)" in lines, lines


def test_a_still_gimbal_out_of_view_is_not_called_a_divergence_unnoticed(tmp_path):
    # `uwoc-mj run --still` of a survey line that leaves the field of view: the still kind's
    # estimate is "aligned" by construction (tracking/still.py), so the summary's warning
    # "the estimate diverged unnoticed" said something false of the baseline.
    from uwoc_mj.runner import summary
    from uwoc_mj.scenario import STILL_GIMBAL

    survey = {"transmitter.position_m": [6.0, -3.0, 2.0], "transmitter.drift.kind": "path",
              "transmitter.drift.waypoints_m": [[6.0, 6.0, 2.0]],
              "transmitter.drift.speed_m_s": 0.5, "transmitter.drift.loop": False}
    still = uwoc_mj.simulate("default", duration_s=20.0, overrides={**survey, **STILL_GIMBAL})
    values = dict(still.metrics, wall_time_s=1.0, realtime_factor=20.0)
    assert values["in_view_fraction"] < 0.5  # out of view: the condition the warning names
    assert "diverged unnoticed" not in summary(values, tmp_path)
    # the warning stays for a tracker that estimates: the same values named as the paper's
    values["estimator"] = "paper"
    assert "diverged unnoticed" in summary(values, tmp_path)
