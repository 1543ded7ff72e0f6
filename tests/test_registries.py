"""A kind of every family, registered from outside the package, is a scenario away.

This module registers a toy beam, receiver, signal chain, drift, tracker and controller, as a
user's own module would (docs/architecture.md, "Adding a kind"), runs a scenario that names
them all, and checks each did what it says; then it removes them again.
"""

import math
import tomllib
from dataclasses import dataclass

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.config import Invalid, param
from uwoc_mj.errors import UserInputError
from uwoc_mj.motion.drift import DRIFTS, Drift
from uwoc_mj.optics.beams import BEAMS, Beam
from uwoc_mj.optics.chains import CHAINS, SignalChain
from uwoc_mj.optics.receivers import RECEIVERS, ReceiverOptics, Response
from uwoc_mj.runner import Run
from uwoc_mj.scenario import dumps, from_dict, key_reference_markdown
from uwoc_mj.tracking.control import CONTROLLERS, AxisPlant, ControllerConfig, StateFeedback
from uwoc_mj.tracking.registry import TRACKERS, TrackerConfig, TrackerKind


class UniformCone(Beam):
    """A toy beam: the same intensity everywhere inside a cone, none outside."""

    @dataclass(frozen=True)
    class Config:
        cone_deg: float = param(20.0, lo=1.0, hi=80.0, doc="half-angle of the cone")

    def __init__(self, config, power_w):
        super().__init__(config, power_w)
        self.cos_cone = math.cos(math.radians(config.cone_deg))

    @property
    def on_axis_intensity_w_sr(self):
        return self.power_w / (2 * math.pi * (1 - self.cos_cone))  # P over the cone's solid angle

    def pattern(self, cos_theta):
        return 1.0 if cos_theta >= self.cos_cone else 0.0

    @property
    def drawn_half_angle_rad(self):
        return math.radians(self.config.cone_deg)


class Pinhole(ReceiverOptics):
    """A toy receiver: all the light inside its field of view reaches the detector."""

    @dataclass(frozen=True)
    class Config:
        aperture_diameter_m: float = param(0.01, lo=1e-4, hi=1.0, doc="aperture")
        fov_deg: float = param(40.0, lo=1.0, hi=170.0, doc="full field of view")

    def __init__(self, config):
        super().__init__(config)
        self.half_fov_rad = math.radians(config.fov_deg) / 2
        self.cos_half_fov = math.cos(self.half_fov_rad)

    def respond(self, vx, vy, vz):
        return Response(1.0 if vz >= self.cos_half_fov else 0.0, math.nan, math.nan,
                        (math.nan,) * 4)


class Ideal(SignalChain):
    """A toy chain: V_d is the signal itself, no noise, a fixed gain."""

    signal_dependent_noise = False

    @dataclass(frozen=True)
    class Config:
        gain_v_m2: float = param(500.0, lo=1.0, hi=1e6, doc="volts of x1 per unit")

    @property
    def gain_v(self):
        return self.config.gain_v_m2

    def read(self, signal_v, power_w, unit_noise):
        return signal_v

    def _quadrant(self, signal_v, unit_noise):
        return signal_v

    def noise_variance(self, signal_v):
        return 0.0


class Push(Drift):
    """A toy drift: a constant force on the hull."""

    @dataclass(frozen=True)
    class Config:
        force_n: tuple[float, float, float] = param((0.0, 0.5, 0.0), lo=-10.0, hi=10.0,
                                                    doc="the force")

        def validate(self):
            if not any(self.force_n):
                raise Invalid("force_n", "expected a force that is not zero")

    def _drive(self, k, t):
        self.wrench[:3] = self.config.force_n


class Stare(TrackerKind):
    """A toy tracker: no scan, believes it is aligned, x1 is the last reading."""

    default_lqr_r = 55.0

    @dataclass(frozen=True)
    class Config(TrackerConfig):
        search: bool = param(False, doc="search when lost")

    def __init__(self, n_axes=1):
        self.n_axes = n_axes
        self.reset()

    @classmethod
    def from_config(cls, config, context):
        return cls(context.n_axes)

    def reset(self):
        self.x, self.nis = np.array([0.0, 0.0, 0.0]), math.nan

    def scan_deg(self, k):
        return 0.0, 0.0

    def step(self, reading, u_prev):
        self.x = np.array([reading.v_d, 0.0, 0.0])
        return self.x

    def coast(self, u_prev, gimbal_rate_deg=None):
        return self.x

    def axis_view(self, x, axis=0):
        return x

    def controller_indices(self):
        return (1, 2)

    def axis_model(self):
        return np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.0], [1.0]])


class Nudge:
    """A toy controller: a constant change of rate, whatever the estimate."""

    @dataclass(frozen=True)
    class Config(ControllerConfig):
        step_deg: float = param(0.01, lo=-1.0, hi=1.0, doc="u every period")

    @staticmethod
    def from_config(config, plant: AxisPlant):
        nudge = StateFeedback((0.0, 0.0))
        nudge.command = lambda x_hat: config.step_deg
        nudge.plant = plant
        return nudge


TOYS = [(BEAMS, "uniform_cone", UniformCone), (RECEIVERS, "pinhole", Pinhole),
        (CHAINS, "ideal", Ideal), (DRIFTS, "push", Push), (TRACKERS, "stare", Stare),
        (CONTROLLERS, "nudge", Nudge)]

TOY_SCENARIO = {
    "duration_s": 3.0,
    "water": {"current_m_s": [0.0, 0.0, 0.0]},
    "transmitter": {"beam": "uniform_cone", "cone_deg": 25.0, "drift": {"kind": "push"}},
    # Continuous rate commands: the toy's 0.002 deg nudge is under half the servo's unit.
    "receiver": {"optics": "pinhole", "gimbal": {"velocity_unit_rad_s": 0.0}},
    "channel": {"model": "ideal", "gain_v_m2": 400.0},
    "estimator": {"kind": "stare"},
    "controller": {"kind": "nudge", "step_deg": 0.002},
}


@pytest.fixture(scope="module")
def toys():
    for registry, name, cls in TOYS:
        registry.register(name)(cls)
    yield
    for registry, name, _ in TOYS:
        registry.unregister(name)


def test_a_toy_of_every_family_runs_in_a_scenario_that_names_it(toys):
    s = scenario(**TOY_SCENARIO)
    run = Run(s)
    trace = run.simulate()
    d, pd_axis = trace.column("d_m"), trace.column("off_axis_rad")
    # Beam x receiver x chain: V_d = C e^{-cd} / d^2 inside the cone and the field of view.
    c = s.water.attenuation_at(s.transmitter.wavelength_nm)
    expected = 400.0 * np.exp(-c * d) / d**2 * (pd_axis < math.radians(20.0))
    np.testing.assert_allclose(trace.column("v_d"), expected, rtol=1e-12)
    # The power: P / (2 pi (1 - cos 25 deg)) e^{-cd} / d^2 times the aperture (filter 0.9).
    area = math.pi * 0.005**2
    power = 0.2 / (2 * math.pi * (1 - math.cos(math.radians(25.0)))) * area * 0.9
    np.testing.assert_allclose(trace.column("received_power_w"),
                               power * np.exp(-c * d) / d**2, rtol=1e-12)
    # The push drift carries the free hull along +y; the tracker's x1 is the reading.
    y = trace.column("tx_y_m")
    assert y[-1] - y[0] > 0.01 and np.all(np.diff(y[5:]) > 0)
    np.testing.assert_array_equal(trace.column("x1_hat"), trace.column("v_d"))
    # The controller nudges the rate by 0.002 deg a period every period (eq. 6).
    np.testing.assert_allclose(trace.column("u"), 0.002)
    rate = np.degrees(trace.column("gimbal_rate_cmd_rad_s")) * 0.1
    np.testing.assert_allclose(np.diff(rate), 0.002, atol=1e-12)
    # The controller was designed on the tracker's plant, with the tracker's own R.
    assert run.loop.receiver.controllers[0].plant.lqr_r == 55.0
    assert run.metrics()["controller"] == "nudge"


def test_a_toy_kinds_keys_are_checked_written_and_documented(toys):
    s = scenario(**TOY_SCENARIO)
    text = dumps(s)
    assert 'beam = "uniform_cone"' in text and "cone_deg = 25.0" in text
    assert '[controller]\nkind = "nudge"' in text and "step_deg = 0.002" in text
    assert from_dict(tomllib.loads(text), "<again>") == s.resolved()
    with pytest.raises(UserInputError, match=r"transmitter.cone_deg: expected a value <= 80"):
        scenario(transmitter={"beam": "uniform_cone", "cone_deg": 90.0})
    with pytest.raises(UserInputError, match='transmitter.cone_deg: expected only with '
                                             'transmitter.beam = "uniform_cone"'):
        scenario(transmitter={"cone_deg": 30.0})
    with pytest.raises(UserInputError, match="transmitter.drift.force_n: expected a force"):
        scenario(transmitter={"drift": {"kind": "push", "force_n": [0.0, 0.0, 0.0]}})
    table = key_reference_markdown()
    for row in ("| `transmitter.cone_deg` | `20.0` | [1, 80] | uniform_cone: half-angle",
                "| `receiver.fov_deg` | `bare: 60.0; pinhole: 40.0` |",
                "`controller.step_deg`", "| `transmitter.drift.force_n` |"):
        assert row in table, row
    assert "`stare`" in table and "`ideal`" in table


def test_a_kind_changed_through_a_dotted_key_takes_its_own_defaults(toys):
    """A scenario holds settings only for the kinds it uses: changing a kind drops the old
    kind's keys, and the new kind takes its defaults or the values set beside it."""
    s = scenario(**TOY_SCENARIO)
    lqr = s.with_({"controller.kind": "lqr"})
    assert lqr.controller.kind == "lqr" and lqr.resolved().controller.r == 55.0  # the tracker's
    back = lqr.with_({"controller.kind": "nudge"})
    assert back.controller == type(s.controller)(period_s=s.controller.period_s)
    gaussian = s.with_({"transmitter.beam": "gaussian", "transmitter.divergence_deg": 2.0})
    assert gaussian.transmitter.beam.kind == "gaussian"
    assert gaussian.transmitter.beam.divergence_deg == 2.0
    cone = gaussian.with_({"transmitter.beam": "uniform_cone"}).transmitter.beam
    assert cone == type(s.transmitter.beam)()  # 20 deg, its default, not the 25 deg of before


def test_a_name_the_registry_does_not_have_is_refused_with_the_choices():
    with pytest.raises(UserInputError, match=r"receiver.optics: expected one of 'bare', "
                                             r"'lens', 'quadrant'.*, got 'lense' \(did you "
                                             r"mean 'lens'\?\)"):
        scenario(receiver={"optics": "lense"})
    with pytest.raises(ValueError, match="registered already"):
        BEAMS.register("gaussian")(UniformCone)
    with pytest.raises(TypeError, match="Config of its own"):
        class Copy(UniformCone):
            """A kind that forgot its own Config."""
        BEAMS.register("copy")(Copy)
    assert "copy" not in BEAMS
