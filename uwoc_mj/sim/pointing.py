"""One end's pointing: which tracker, which controllers, which search, built for one channel.

``estimator.kind`` picks the tracker (``tracking/registry.py``'s ``TRACKERS``); it is built
from its config and a :class:`~uwoc_mj.tracking.registry.TrackerContext` that carries the
end's receiver optics' responses as functions (the tracking room takes numbers and functions, so the
optics' physics is handed over here, where both rooms may be used):

- the circular scan's rho(theta) / rho(0) of the detector (cos for the bare photodiode, the
  lens's field-of-view edge for a lens) and its slope;
- the quadrant detector's qpd_pan against the pointing error and its slope.

``controller.kind`` picks the controllers (``tracking/control.py``'s ``CONTROLLERS``): one
per axis, designed on the tracker's own model of an axis (LQR and LQI with the tracker's R
unless the scenario gives one). With ``estimator.search`` the loop searches for the
transmitter after ``estimator.search_after_s`` without signal (``tracking/acquisition.py``'s
spiral, or a widening sweep on one axis) and hands back to the tracker on the first sample
with signal.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from uwoc_mj.config import Invalid
from uwoc_mj.errors import UserInputError
from uwoc_mj.optics.channel import Channel
from uwoc_mj.optics.link import Link
from uwoc_mj.scenario import Gimbal, Scenario
from uwoc_mj.sim.gimbal import encoder_count_rad
from uwoc_mj.tracking.acquisition import SpiralSearch
from uwoc_mj.tracking.control import AxisPlant, make_controllers
from uwoc_mj.tracking.registry import TrackerContext
from uwoc_mj.tracking.supervisor import Supervisor, coast_follow_periods
from uwoc_mj.tracking.trackers import TRACKERS

#: Step of the central differences that give the optics' response slopes.
_SLOPE_STEP_DEG = 1e-4


@dataclass
class Pointing:
    """What the loop drives the gimbal with: the supervisor of one tracker, its controllers
    and the search (``tracking/supervisor.py``)."""

    tracker: object
    controllers: list
    search: SpiralSearch | None
    supervisor: Supervisor
    context: TrackerContext

    def rebuild(self, tracker=None, controllers=None) -> None:
        """A user's tracker or controllers in place of the scenario's: a new supervisor."""
        self.tracker = self.tracker if tracker is None else tracker
        self.controllers = self.controllers if controllers is None else controllers
        old = self.supervisor
        self.supervisor = make_supervisor(self.tracker, self.controllers, self.search,
                                          self.context, old.search_after,
                                          old.fit_periods, old.fit_at_start and
                                          hasattr(self.tracker, "start_from"))


#: The search's spiral pitch and path speed per period, in half fields of view: turns 1.5
#: apart overlap (the field of view is 2 wide) and a step of 1 keeps the transmitter inside
#: for at least one sample as the pattern passes. The path runs at that speed up to a quarter
#: of the gimbal's rate limit, or up to the whole limit for a tracker that
#: ``searches_at_top_speed`` (the search's ``top_speed_deg``).
SEARCH_PITCH_FOVS = 1.5
SEARCH_SPEED_FOVS = 1.0
#: The search's first spiral reaches this many half fields of view; every other one after it
#: twice as far as the last (acquisition.py).
SEARCH_FIRST_RADIUS_FOVS = 2.5
#: The search's reach (deg): pan turns freely, the tilt joint stops at +-86 deg.
SEARCH_MAX_RADIUS_DEG = 170.0
SEARCH_MAX_TILT_DEG = 75.0


def make_search(context: TrackerContext) -> SpiralSearch:
    """A spiral (two axes) or a widening sweep (one) sized by the detector's field of view
    and the gimbal's rate limit (deg per period)."""
    hf, limit = context.half_fov_deg, context.rate_limit_deg
    return SpiralSearch(n_axes=context.n_axes, pitch_deg=SEARCH_PITCH_FOVS * hf,
                        speed_deg=min(SEARCH_SPEED_FOVS * hf, 0.25 * limit),
                        slew_deg=0.25 * limit, max_radius_deg=SEARCH_MAX_RADIUS_DEG,
                        max_tilt_deg=SEARCH_MAX_TILT_DEG, rate_limit_deg=limit,
                        first_radius_deg=SEARCH_FIRST_RADIUS_FOVS * hf,
                        top_speed_deg=min(SEARCH_SPEED_FOVS * hf, limit))


def make_supervisor(tracker, controllers, search, context: TrackerContext,
                    search_after_periods: int, fit_periods: int, fit_at_start: bool
                    ) -> Supervisor:
    return Supervisor(tracker, controllers, search, n_axes=context.n_axes,
                      half_fov_deg=context.half_fov_deg, response=context.response,
                      qpd_response=context.qpd_response, rate_limit_deg=context.rate_limit_deg,
                      search_after_periods=search_after_periods, fit_periods=fit_periods,
                      fit_at_start=fit_at_start and hasattr(tracker, "start_from"),
                      scan_reach_deg=context.scan_reach_deg,
                      coast_follow=coast_follow_periods(context.period_s))


#: How many arguments a remembered response keeps before it starts afresh.
_REMEMBERED = 64


def remembered(f: Callable[[float], float]) -> Callable[[float], float]:
    """``f``, a pure function of one float, remembering its last values: a tracker asks for
    the response of the constant optics at the same angle several times a period (its
    prediction, its Jacobian, a slope's central difference). Zero is never remembered, so
    that 0.0 and -0.0 (one key) each get their own value."""
    values: dict[float, float] = {}

    def cached(x: float) -> float:
        if x == 0.0:
            return f(x)
        value = values.get(x)
        if value is None:
            if len(values) >= _REMEMBERED:
                values.clear()
            value = values[x] = f(x)
        return value

    cached.__wrapped__ = f
    cached.pure = True  # its values never change (tracking/supervisor.py shares its tables)
    return cached


#: The responses of each receiver optics built in this process, by kind and config: the
#: same functions (and so the supervisor's tables of them) for every world and episode.
_RESPONSES: dict = {}
_MAX_RESPONSES = 32


def optics_responses(channel: Channel) -> tuple:
    """(response, slope, qpd response, qpd slope) of the channel's receiver optics (the last
    two None without quadrants), built once per optics kind and config."""
    optics = channel.optics
    try:
        key = (type(optics), optics.config, channel.rho_aligned)
        hash(key)
    except TypeError:  # a config that cannot be a key: built afresh
        key = None
    found = _RESPONSES.get(key) if key is not None else None
    if found is None:
        found = _responses(channel)
        if key is not None:
            if len(_RESPONSES) >= _MAX_RESPONSES:
                _RESPONSES.clear()
            _RESPONSES[key] = found
    return found


def _responses(channel: Channel) -> tuple:
    """:func:`optics_responses` built: the optics' compiled cuts where it has them (each
    ``pure``, its ``__wrapped__`` the Python evaluation through ``respond``, the same values
    bit for bit: tests/test_receivers_native.py), else the remembered Python ones."""
    python = (*_circular_response(channel),
              *(_quadrant_response(channel) if channel.quadrant else (None, None)))
    compiled = channel.optics.compiled_cuts(channel.rho_aligned, _SLOPE_STEP_DEG)
    if compiled is None:
        return python
    out = []
    for fast, slow in zip(compiled, python, strict=True):
        if fast is None or slow is None:
            out.append(slow)
            continue
        fast.__wrapped__, fast.pure = slow.__wrapped__, True
        out.append(fast)
    return tuple(out)


def _circular_response(channel: Channel):
    """rho(theta) / rho(0) of the receiver optics and its slope per degree."""
    optics, aligned = channel.optics, channel.rho_aligned

    @remembered
    def response(theta_deg: float) -> float:
        t = math.radians(theta_deg)
        return optics.respond(0.0, math.sin(t), math.cos(t)).fraction / aligned

    @remembered
    def slope(theta_deg: float) -> float:
        h = _SLOPE_STEP_DEG
        return (response(theta_deg + h) - response(theta_deg - h)) / (2 * h)

    return response, slope


def _quadrant_response(channel: Channel):
    """qpd_pan as a function of the pan pointing error e (rad; the sign of phi), and its slope
    per radian. A positive error puts the LED clockwise of the axis: towards the site's -y."""
    optics = channel.optics

    @remembered
    def response(e_rad: float) -> float:
        return optics.respond(0.0, -math.sin(e_rad), math.cos(e_rad)).qpd_pan

    @remembered
    def slope(e_rad: float) -> float:
        h = math.radians(_SLOPE_STEP_DEG)
        return (response(e_rad + h) - response(e_rad - h)) / (2 * h)

    return response, slope


@dataclass(frozen=True)
class PointingConfig:
    """What one end's pointing is built from: the scenario's tracker (``estimator``) and
    ``controller`` configs, the ``axes`` it points, its own ``gimbal``'s servo (the encoder's
    count), the channel's turbulence (for trackers told it) and ``scenario`` (its name, for
    messages). Both ends run the scenario's tracker kind and controllers on the receiver's
    ``axes``, each on its own servos; ``partner_steered``: the other end points with a gimbal
    too (``TrackerContext.partner_steered``)."""

    scenario: str
    estimator: Any
    controller: Any
    axes: tuple[str, ...]
    gimbal: Gimbal
    scintillation_index: float
    coherence_time_s: float
    partner_steered: bool = False

    @classmethod
    def of(cls, s: Scenario, gimbal: Gimbal, partner_steered: bool = False) -> PointingConfig:
        """Scenario ``s``'s pointing on the servos ``gimbal``."""
        return cls(scenario=s.name, estimator=s.estimator, controller=s.controller,
                   axes=s.receiver.axes, gimbal=gimbal,
                   scintillation_index=s.channel.scintillation_index,
                   coherence_time_s=s.channel.coherence_time_s,
                   partner_steered=partner_steered)

    @property
    def period_s(self) -> float:
        """The control period (s): the controller's."""
        return self.controller.period_s


def start_distance_m(channel: Channel, start_qpos: np.ndarray,
                     scratch: mujoco.MjData | None = None) -> float:
    """The distance (m) between ``channel``'s LED and photodiode sites in the start pose
    ``start_qpos``, computed in ``scratch`` (an MjData of the channel's model, its qpos
    overwritten; None: a new one), whatever state the run's own data is in."""
    if scratch is None:
        scratch = mujoco.MjData(channel.model)
    scratch.qpos[:] = start_qpos
    mujoco.mj_kinematics(channel.model, scratch)
    ids = channel.ids
    return float(np.linalg.norm(scratch.site_xpos[ids.tx_led_site]
                                - scratch.site_xpos[ids.rx_photodiode_site]))


def tracker_context(p: PointingConfig, channel: Channel, rate_limit_deg: float,
                    distance_m: float | None = None,
                    data_link: Link | None = None) -> TrackerContext:
    """What the tracker of ``p`` is built from besides its config; with ``distance_m`` (the
    start distance, :func:`start_distance_m`) the data link's aligned margin there
    (``TrackerContext.link_margin_db``: ``data_link``, the data beam into the data detector,
    in the channel's water; None: the channel's own link, the data link where the ends point
    on the beam itself), else None. Where the ends point on beacons the channel's link is
    the beacon's, whose margin is not the one the data link has to spend (fresh12's s06: the
    beacon's -7.31 dB where the design check says +1.51 dB)."""
    response, slope, *qpd = optics_responses(channel)
    margin = (None if distance_m is None
              else (data_link or channel.link).aligned_margin_db(distance_m,
                                                                 channel.attenuation))
    return TrackerContext(
        n_axes=len(p.axes), period_s=p.period_s,
        rate_limit_deg=rate_limit_deg,
        half_fov_deg=math.degrees(channel.optics.half_fov_rad), response=response,
        response_slope=slope, qpd_response=qpd[0], qpd_response_slope=qpd[1],
        scintillation_index=p.scintillation_index,
        coherence_time_s=p.coherence_time_s,
        encoder_step_deg=math.degrees(encoder_count_rad(p.gimbal)),
        partner_steered=p.partner_steered, link_margin_db=margin)


def build_pointing(p: PointingConfig, channel: Channel, rate_limit_deg: float,
                   distance_m: float | None = None,
                   data_link: Link | None = None) -> Pointing:
    """The tracker, one controller per axis and the search of ``p`` on ``channel``; the
    tracker told ``data_link``'s margin at ``distance_m`` (:func:`tracker_context`)."""
    e = p.estimator
    context = tracker_context(p, channel, rate_limit_deg, distance_m, data_link)
    kind = TRACKERS.of(e)
    tracker = kind.from_config(e, context)
    try:
        controllers = make_controllers(p.controller, AxisPlant.of(tracker), context.n_axes)
    except Invalid as error:  # weights with no stabilising gain on this tracker's model
        raise UserInputError(f"{p.scenario}: controller.{error.key}: "
                             f"{error.expected}") from None
    search = make_search(context) if e.search else None
    # The first-light fit's samples: the kind's, or those its tracker takes at this
    # control period where it says (``held_fit_periods``: the belief on a quadrant detector).
    fit_periods = kind.first_light_periods(e, context.n_axes)
    held = getattr(tracker, "held_fit_periods", None)
    if held is not None:
        fit_periods = held(fit_periods)
    supervisor = make_supervisor(
        tracker, controllers, search, context,
        max(1, round(e.search_after_s / p.period_s)), fit_periods,
        getattr(e, "x0", None) is None)
    return Pointing(tracker=tracker, controllers=controllers, search=search,
                    supervisor=supervisor, context=context)
