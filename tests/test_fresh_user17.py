"""fresh17 (25 Dec 2026): an aquaculture and harbour-inspection engineer's first day, from
README.md and docs/ alone (the session's notes: 15 scenario files and 23 of misuse). Each
test fails before its fix:

- a link of 5 km (``link.length_m = 5000``, within its documented range) ended
  ``uwoc-mj check`` and every run's head with ``OverflowError`` (the power that closes an
  8904 dB shortfall, 10^890 W, computed as a float): a traceback, exit 1;
- a net's strands (4 mm bars) across a link with a 7-ray aperture
  (``channel.aperture_radius_m`` = 0.02) were judged by the one central line: "no light
  reaches the detector 100 % of the run", INFEASIBLE, where the run had the light 98 % of
  the time, dimmed to 4/7-6/7 by the bars;
- 8 m waves on 3 m of water (beyond Miche's breaking limit, 2.5 m) were simulated without a
  word: the linear waves' orbital velocity (7.5 m/s at the surface) passed the phase speed
  (5.3 m/s) and the hull surfed a crest 100 m away in 20 s;
- a long title (a scenario's name, an interrupted run's note) ran off both sides of
  states.png and phase.png and over its neighbour on geometry.png;
- the video's V_d on the physical chain did not say its reference gain, and
  ``Result.video`` drew no field-of-view ring;
- an LED half-power angle in radians (0.52) ran unsaid;
- an APD whose daylight alone saturates its amplifier crashed the check;
- envelope.png's legend hid a corner point.
"""

import itertools
import math

import matplotlib.pyplot as plt
import pytest

import uwoc_mj
from uwoc_mj.cli import main
from uwoc_mj.motion.drift import wave_number


def test_a_link_far_beyond_its_budget_is_checked_without_an_overflow(tmp_path, capsys):
    path = tmp_path / "far.toml"
    path.write_text("[link]\nlength_m = 5000.0\n")
    assert main(["check", str(path), "--no-motion"]) == 1  # infeasible, not a traceback
    out = capsys.readouterr().out
    [line] = [x for x in out.splitlines() if "the budget closes only within" in x]
    assert "raise transmitter.optical_power_w (or average_power_w), lower" in line
    # a shortfall a power within the key's range closes still gets its figure
    near = uwoc_mj.check({"link": {"length_m": 8.0}}, motion=False).verdict_lines()
    [line] = [x for x in near if "the budget closes only within" in x]
    assert "raise transmitter.optical_power_w from 0.2 W to >= " in line


NET = {"duration_s": 10.0, "transmitter": {"emitter_diameter_m": 0.02},
       "channel": {"aperture_radius_m": 0.02},
       "obstacles": [{"position_m": [1.5, 0.0, 2.0], "half_size_m": [0.002, 0.5, 0.002]},
                     {"position_m": [1.5, 0.0, 2.01], "half_size_m": [0.002, 0.002, 0.5]}]}


def test_strands_that_cover_part_of_the_aperture_dim_the_link_and_do_not_cut_it():
    lines = uwoc_mj.check(NET, motion=False).verdict_lines()
    assert not [x for x in lines if x.startswith("INFEASIBLE")], lines
    [line] = [x for x in lines if "part of the aperture's rays" in x]
    # at the start the horizontal strand covers the centre and the ring's rays at 0 and
    # 180 deg (z = 0 on the aperture): 4 of 7 clear, the run's own first clear_fraction
    r = uwoc_mj.simulate(NET, duration_s=0.5)
    assert r.trace["clear_fraction"][0] == pytest.approx(4 / 7)
    assert "dimmed to 0.57 of its clear level" in line
    # one ray (no aperture): the strands stand in the line itself, as before
    one = {**NET, "channel": {"aperture_radius_m": 0.0}, "transmitter": {}}
    assert [x for x in uwoc_mj.check(one, motion=False).verdict_lines()
            if x.startswith("INFEASIBLE: the line of sight is blocked at the start by "
                            "obstacles[0], obstacles[1]")]
    # a box over the whole aperture still cuts it
    wall = {**NET, "obstacles": [{"position_m": [1.5, 0.0, 2.0],
                                  "half_size_m": [0.01, 0.5, 0.5]}]}
    assert [x for x in uwoc_mj.check(wall, motion=False).verdict_lines()
            if x.startswith("INFEASIBLE") and "no light reaches the detector" in x]


def test_waves_beyond_their_breaking_height_are_named():
    waves = {"duration_s": 5.0, "water": {"surface_z_m": 3.0},
             "transmitter": {"drift": {"kind": "waves", "height_m": 8.0}}}
    lines = uwoc_mj.check(waves, motion=False).verdict_lines()
    [line] = [x for x in lines if "Miche" in x]
    # by hand: T = 8 s, h = 3 m: k = 0.1496 /m from w^2 = g k tanh(k h) (w = 0.785 rad/s,
    # tanh(k h) = 0.421), L = 42.0 m, H_max = 0.142 x 42.0 x 0.421 = 2.51 m; the orbital
    # velocity at the surface pi H / T / tanh(k h) = 7.47 m/s, the phase speed w / k = 5.25
    k = wave_number(8.0, 3.0)
    assert k == pytest.approx(0.1496, abs=5e-4)
    assert 0.142 * 2 * math.pi / k * math.tanh(k * 3.0) == pytest.approx(2.51, abs=0.01)
    assert line.startswith("WARNING: transmitter.drift.height_m = 8 m exceeds the highest wave")
    assert "(2.51 m, Miche's limit" in line and "7.47 m/s, exceeds the phase speed 5.25" in line
    assert "lower transmitter.drift.height_m to <= 2.51 m" in line
    # the shipped waves, and waves within the limit, get none
    for name in ("drift_waves", "bluerov2_waves"):
        assert not [x for x in uwoc_mj.check(name, motion=False).verdict_lines() if "Miche" in x]
    calm = {**waves, "transmitter": {"drift": {"kind": "waves", "height_m": 2.4}}}
    assert not [x for x in uwoc_mj.check(calm, motion=False).verdict_lines() if "Miche" in x]


def _inside_and_apart(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)  # a closed figure's canvas draws nothing
    canvas.draw()
    renderer = canvas.get_renderer()
    frame = fig.bbox
    titles = [t for t in [fig._suptitle, *(ax.title for ax in fig.axes)]
              if t is not None and t.get_text()]
    assert titles
    boxes = [t.get_window_extent(renderer) for t in titles]
    for t, box in zip(titles, boxes, strict=True):
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1, t.get_text()
    assert not [(a.get_text(), b.get_text())
                for (a, x), (b, y) in itertools.combinations(zip(titles, boxes, strict=True), 2)
                if x.overlaps(y)]


def test_a_long_title_stays_inside_its_figure(tmp_path):
    import dataclasses
    import unittest.mock

    from uwoc_mj.outputs.plots import geometry_axes, phase_figure, states_axes

    name = "s09_wall_survey_path (incomplete: its trace ends at 105.1 s of 400 s)"
    r = uwoc_mj.simulate({"name": "s09_wall_survey_path", "duration_s": 0.5,
                          "estimator": {"kind": "target_motion"}})
    trace = {key: r.trace[key] for key in r.trace}
    scenario = dataclasses.replace(r.scenario, name=name)
    for fig in (states_axes(trace, scenario), geometry_axes(trace, scenario, 30.0)):
        _inside_and_apart(fig)
        plt.close(fig)
    saved = {}
    real = plt.Figure.savefig

    def keep(fig, *args, **kwargs):
        saved["fig"] = fig
        return real(fig, *args, **kwargs)

    with unittest.mock.patch.object(plt.Figure, "savefig", keep):
        phase_figure(trace, scenario, tmp_path / "phase.png")
    _inside_and_apart(saved["fig"])
    # a short title keeps its one line
    fig = states_axes(trace, r.scenario)
    assert "\n" not in fig._suptitle.get_text()
    plt.close(fig)


def test_the_videos_v_d_says_its_reference_gain_on_the_physical_chain(tmp_path):
    """fresh17's s05 (a quadrant receiver on the physical chain): the video's text box read
    "V_d = 39.80 V" beside a +-10 V ADC, as states.png's axis did before fresh15; and
    ``Result.video`` drew no field-of-view ring, which ``run --video`` does."""
    import unittest.mock

    from uwoc_mj.outputs import video

    physical = uwoc_mj.simulate("quadrant", duration_s=0.3)
    paper = uwoc_mj.simulate("default", duration_s=0.3)
    assert video.overlay_of(physical.scenario)["v_d_reference_v_a"] == 1e8
    assert video.overlay_of(paper.scenario)["v_d_reference_v_a"] is None
    for result, reference in ((physical, " at 1e+08 V/A"), (paper, "")):
        columns = {key: result.trace[key] for key in result.trace}
        with video.FrameRenderer(result._world.model, columns, width=64, height=48,
                                 **video.overlay_of(result.scenario)) as renderer:
            [line] = [text for text, _ in renderer._text_lines(0.2, 1)
                      if text.startswith("V_d = ")]
        assert line.endswith(" V" + reference), line
    seen = {}

    def capture(*args, **kwargs):
        seen.update(kwargs)

    with unittest.mock.patch.object(video, "render_video", capture):
        physical.video(tmp_path / "v.mp4", width=64, height=48)
    assert seen["v_d_reference_v_a"] == 1e8
    assert seen["half_fov_deg"] == pytest.approx(video.overlay_of(physical.scenario)[
        "half_fov_deg"]) and seen["half_fov_deg"] < 5.0


def test_an_led_half_angle_written_in_radians_is_named():
    """fresh17's m21: 0.52 (30 deg in radians) in transmitter.half_power_angle_deg ran a beam
    of Lambertian order 16 800 and a range of 17.9 m where the LED has 5.5 m, unsaid."""
    lines = uwoc_mj.check({"transmitter": {"half_power_angle_deg": 0.52}},
                          motion=False).verdict_lines()
    [line] = [x for x in lines if "in radians" in x]
    # by hand: m = -ln 2 / ln cos(0.52 deg) = 0.6931 / 4.118e-5 = 1.68e4; 0.52 rad = 29.8 deg
    assert line.startswith("WARNING: transmitter.half_power_angle_deg = 0.52 deg is a beam "
                           "narrower than LED optics make (a Lambertian order of 1.68e+04)")
    assert "0.52 rad is 29.8 deg" in line
    for angle in (2.0, 30.0):
        lines = uwoc_mj.check({"transmitter": {"half_power_angle_deg": angle}},
                              motion=False).verdict_lines()
        assert not [x for x in lines if "in radians" in x]


def test_an_apd_whose_background_alone_saturates_is_checked_without_a_traceback():
    """fresh17's m26: an APD at M = 1e4 behind a quadrant lens by day: the daylight's DC alone
    reaches the amplifier's swing (the rail at 0 W), and the check's advice rounded the power
    that fits, 0 W, to three digits: "ValueError: math domain error", a traceback, exit 1."""
    apd = {"transmitter": {"wavelength_nm": 532.0},
           "receiver": {"optics": "quadrant", "detector": {"kind": "apd", "apd_gain": 1e4}},
           "estimator": {"kind": "quadrant"}}
    lines = uwoc_mj.check(apd, motion=False).verdict_lines()
    [line] = [x for x in lines if "the data receiver's amplifier saturates" in x]
    assert line.startswith("INFEASIBLE")
    assert "(the background's DC alone reaches the swing: " in line  # and its volts (fresh18)
    assert "it saturates with no signal at all" in line and "from 0 mW" not in line


def test_the_envelopes_legend_hides_no_point():
    """fresh17's envelope of s02 (link.length_m 5-25 m x c 0.05-0.4 /m): the legend, inside
    the plane's upper right, sat over the corner point (25 m, 0.40 /m)."""
    from uwoc_mj.design.envelope import Axis, Envelope, envelope_figure

    x, y = Axis("link.length_m", None, 5.0, 25.0), Axis("water.attenuation_per_m", None,
                                                          0.05, 0.4)
    rows = [{"link.length_m": a, "water.attenuation_per_m": b, "holds_lqr": a + 50 * b < 20,
             "level": 0} for a in (5.0, 15.0, 25.0) for b in (0.05, 0.225, 0.4)]
    env = Envelope(x, y, ["lqr"], rows, [], 9, 25, (5.0, 0.0875))
    fig = envelope_figure(env, 0.95, "link_up_fraction")
    fig.canvas.draw()
    ax = fig.axes[0]
    legend = ax.get_legend().get_window_extent(fig.canvas.get_renderer())
    points = ax.transData.transform([(r["link.length_m"], r["water.attenuation_per_m"])
                                     for r in rows])
    assert not [tuple(p) for p in points if legend.contains(*p)]
    assert legend.y1 < ax.get_window_extent().y0  # under the plane, inside the figure
    assert legend.y0 >= 0.0
    plt.close(fig)
