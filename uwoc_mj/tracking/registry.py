"""The trackers' family: :data:`TRACKERS`, the keys they share, and what they are built from.

A tracker (``estimator.kind``) turns each control period's :class:`~uwoc_mj.tracking.
readings.Reading` into a pointing estimate, in the paper's units (degrees, one step per
control period). Each kind is a class registered here with ``@TRACKERS.register("name")``;
its ``Config`` subclasses :class:`TrackerConfig`, and ``cls.from_config(config, context)``
builds it from a :class:`TrackerContext` (numbers and functions: tracking knows no optics and
no MuJoCo). Kinds live in their own modules (``paper_tracker.py``, ``target_motion.py``,
``circular_scan.py``, ``quadrant.py``, ``belief.py``, ``still.py``); ``tracking/trackers.py``
imports them all.

The interface a tracker kind offers the loop (``sim/loop.py``), the supervisor and the
abstract model (``tracking/abstract.py``) is :class:`TrackerContract`; :data:`TRACKERS`
checks it when a kind registers (a class without ``coast`` is refused then, naming it), and
its ``Config`` must derive from :class:`TrackerConfig`. Subclassing :class:`TrackerKind` gives
the class attributes and class methods their defaults.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

from uwoc_mj.config import Registry, param
from uwoc_mj.tracking.control import DEFAULT_LQR_R
from uwoc_mj.tracking.fading import FADING_MODES

if TYPE_CHECKING:
    import numpy as np

    from uwoc_mj.tracking.readings import Reading


class TrackerContract(Protocol):
    """What a tracker kind is: its class (checked when it registers) and the object
    ``from_config`` builds (angles in degrees, rates in degrees per control period, V_d in
    volts; x = [x1 (V), phi (deg), phidot (deg/period), ...], per axis as :meth:`axis_view`
    lays it out)."""

    #: The kind's keys: a frozen dataclass deriving from :class:`TrackerConfig`.
    Config: ClassVar[type]
    #: R of LQR/LQI designed for it, when ``controller.r`` is not given.
    default_lqr_r: ClassVar[float]
    #: Fraction of the LQR's feed-forward of the target's bearing acceleration applied.
    alpha_feedforward: ClassVar[float]
    #: Restart from "the target is on the detector's axis" when a search finds the link.
    reacquires_on_first_light: ClassVar[bool]
    #: Reads a quadrant detector's normalised differences (needs receiver optics with them).
    reads_qpd: ClassVar[bool]
    #: Pointing axes it estimates (1: pan; 2: pan and tilt).
    n_axes: int
    #: The current estimate (the last ``step`` or ``coast``).
    x: np.ndarray
    #: The last update's normalised innovation squared (nan after a coast).
    nis: float

    @classmethod
    def from_config(cls, config: Any, context: TrackerContext) -> TrackerContract:
        """The tracker for this config on this loop (:class:`TrackerContext`)."""

    @classmethod
    def first_light_periods(cls, config: Any, n_axes: int) -> int:
        """Samples a first-light fit takes (1: a kind without a scan)."""

    @classmethod
    def start_scan_deg(cls, config: Any, n_axes: int) -> tuple[float, float] | None:
        """Where the scan stage starts (pan, tilt; deg), or None for the stage at zero."""

    def reset(self) -> None:
        """Back to the start of a run (x from the config's x0, or from the first sample)."""

    def scan_deg(self, k: int) -> tuple[float, float]:
        """The scan stage's target angles (pan, tilt; deg) for control tick k."""

    def step(self, reading: Reading, u_prev: Any) -> np.ndarray:
        """Predict and update on this period's sample; ``u_prev`` the u the gimbal got
        (eq. 6; per axis with two). Returns x."""

    def coast(self, u_prev: Any, gimbal_rate_deg: Any = None) -> np.ndarray:
        """Predict only (no usable sample); ``gimbal_rate_deg`` the encoders' rate over the
        period that ended. Returns x."""

    def axis_view(self, x: np.ndarray, axis: int = 0) -> np.ndarray:
        """What axis ``axis``'s controller reads of x: [x1, phi, phidot, ...]."""

    def controller_indices(self) -> tuple[int, ...]:
        """Where the controllers' state sits in :meth:`axis_view` (e.g. (1, 2): phi,
        phidot)."""

    def axis_model(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of one axis in the controllers' state, for their design."""

    # Optional: what the supervisor (and the design check) use when a kind has it.
    __optional__ = ("axis_floats", "start_from", "reacquire", "nis_dim", "uses_dark_samples",
                    "tolerates_scintillation", "uses_qpd", "supports_move",
                    "believes_in_view", "search_radius_deg", "level_variance", "view_margin",
                    "view_gain", "widen", "turn_snr", "searches_at_top_speed", "reads_cliff",
                    "scan_key", "holds_still", "fixed_fading", "first_light_scan_deg",
                    "kernel", "sure_in_view", "sure_periods", "refits_unexplained_light",
                    "compiled_period", "left_still_axis", "fit_rate_span_fovs",
                    "move_decided", "view_hold", "coasted_bearing", "dark_follow",
                    "follows_in_dark", "confidence", "in_view_deg", "gain_v", "take_rate",
                    "learns_level_once", "longest_period_s", "holds_scan_within_margin",
                    "level_fall_ratio")

    def axis_floats(self, x: Any, axis: int = 0) -> Sequence[float]:
        """:meth:`axis_view`'s numbers as Python floats, from x or ``x.tolist()``: the
        supervisor then hands these to the controllers that read floats (``reads_floats``)."""

    def scan_key(self) -> Any:
        """A value equal from one call to the next while :meth:`scan_deg`'s pattern stays the
        same (the attributes it is computed from): the supervisor then keeps what it took from
        the pattern instead of asking ``scan_deg`` for a whole turn again."""

    def first_light_scan_deg(self, k: int, in_view: bool) -> tuple[float, float]:
        """The scan stage's (pan, tilt; deg) at tick k of a first-light fit, where it differs
        from :meth:`scan_deg`; ``in_view``: the fit's first sample lit with no search since
        the last fit (the transmitter in view of the gimbal's axis)."""

    def compiled_period(self) -> tuple | None:
        """Its period with the supervisor's steady one compiled into one call, or None: (the
        function, this tracker, then what it reads, ``Supervisor._compiled_plan``); the paper
        tracker's (``period.c``, its filter compiled in), the target-motion, circular-scan
        and quadrant trackers' (``kalman_native.steady_period``: their own ``step`` called
        from it; the quadrant's linear range in C). A
        kind without it runs the supervisor's Python methods."""

    def left_still_axis(self) -> None:
        """The supervisor turns the gimbal off the axis where it was left (a search, a slew)
        or found the light off it (a first-light fit whose first sample was dark): the
        gimbal is no longer where a still gimbal would be (the belief's hold,
        docs/trackers.md)."""

    def start_from(self, x1: float, phi_deg: Any, phi_std_deg: float) -> None:
        """Restart from a first-light fit: aligned signal x1 (V), pointing error (deg per
        axis) and its standard deviation. Without it a run never fits first light, and
        after a search that finds the light (or a caught divergence) the tracker restarts
        from its own prior, ``reset()`` (``Supervisor._start_tracker``; until fresh20 such a
        run stopped there with an AttributeError)."""

    def reacquire(self, reading: Reading, phi_std_deg: float) -> None:
        """Restart from "on the detector's axis" after a search (``abstract.py``)."""

    #: Degrees of freedom of ``nis`` (0 after a coast).
    nis_dim: int
    #: Which arithmetic its periods run: "c" (compiled, ``belief_native.COMPILED``) or its
    #: reference ("numpy"); the supervisor sums the light's turn the same way.
    kernel: str
    #: Takes dark samples among lit ones (a response that covers the field of view's edge).
    uses_dark_samples: ClassVar[bool]
    #: The strongest scintillation index (sigma_I^2) the kind was measured to hold the link
    #: at, or None where nothing was measured (the design check warns beyond it).
    tolerates_scintillation: ClassVar[float | None]
    #: The longest control period (controller.period_s, s) the kind was measured to hold the
    #: zoo's links at, or None where nothing was measured (the design check warns beyond it).
    longest_period_s: ClassVar[float | None]
    #: Its searches run at the pattern's top speed (``SpiralSearch.top_speed_deg``), not at
    #: the quarter of the gimbal's rate limit the others' keep to.
    searches_at_top_speed: ClassVar[bool]
    #: Reads a quadrant detector's normalised differences when the receiver has them, without
    #: needing them (``reads_qpd`` needs them): the design check then asks no slope of the
    #: response's level.
    uses_qpd: ClassVar[bool]
    #: It never turns the gimbal (the still kind): the supervisor then adds no step of its own
    #: beyond a quadrant detector's linear range, as for a controller that does not steer.
    holds_still: ClassVar[bool]
    #: How a kind whose config has no ``fading`` choice treats turbulence, one of
    #: ``fading.FADING_MODES`` (the metric ``estimator_fading``; :func:`fading_treatment`).
    fixed_fading: ClassVar[str | None]
    #: A first-light fit of a turn lit at every sample that its response cannot explain (the
    #: fit's score past ``supervisor.FIT_MISFIT_P``'s chi-square quantile) is refused: the
    #: supervisor holds the gimbal and takes the turn again (fading wrote the turn's
    #: modulation where the response has no edge within it: a bare photodiode's cosine).
    refits_unexplained_light: bool
    #: The bearing rates (half fields of view per period, either side of 0) its first-light
    #: fit also tries for a moving transmitter (``supervisor.fit_moving_light``); the
    #: supervisor starts it from that fit (``start_from(..., rate_deg=, rate_std_deg=)``)
    #: where the rate explains the turn better than a still transmitter by more than
    #: ``supervisor.MOVING_FIT_P`` allows. 0 or absent: the still fit alone.
    fit_rate_span_fovs: float
    #: Its likelihood is the whole calibrated response, a focused lens's flat top and cliff
    #: included: the design check asks no slope of the level, only that the line of sight
    #: cross the band where the response falls slowly enough to be seen there.
    reads_cliff: ClassVar[bool]
    #: It learns the aligned level x1 at first light and follows it afterwards only by its
    #: process noise on x1 (``estimator.q_diag``'s first entry, stated at
    #: ``readings.REFERENCE_X1_V`` and scaled with the first sample's x1 squared): the design
    #: check warns where the aligned level along the motion changes by more than that follows
    #: (a docking approach, ``check.LEVEL_FOLLOW_RATIO``).
    learns_level_once: ClassVar[bool]
    #: For such a kind, the fall of the aligned level from first light (x, on one gimbal axis
    #: and on two) it was measured to hold against: the design check warns beyond it
    #: (``check.level_fall_ratio``; absent, ``check.LEVEL_FALL_DEFAULT`` on both).
    level_fall_ratio: ClassVar[tuple[float, float]]
    #: While the supervisor refuses its moves (the gimbal a still gimbal), it keeps its scan
    #: within the data link's margin less its reading error (the belief's
    #: ``_small_margin_cap_deg``): the design check judges its scan's cost on the data link
    #: at first light only where the motion leaves the gimbal nothing to follow
    #: (``check._held_within_margin``).
    holds_scan_within_margin: ClassVar[bool]

    # A kind that keeps a posterior over the bearing (``belief.py``) may also say:
    def supports_move(self, u: Any, rate_now_deg: Any) -> bool:
        """Whether the posterior supports the controllers' move ``u`` (per axis) from the rate
        now; the supervisor holds instead where it does not."""

    def believes_in_view(self) -> bool:
        """Whether the coasted posterior still puts the transmitter in view through a loss of
        light; the search waits while it does."""

    def move_decided(self, made: bool) -> None:
        """The supervisor made the controllers' move (``made``) or refused it (a gated hold:
        ``supports_move``, the light's or the fading's test), told after each controlled
        period: a probe is worth its cost only while it can change what the gimbal does."""

    #: Whether the posterior was sure of the transmitter in view at the move last asked
    #: about (``supports_move``).
    sure_in_view: bool

    def sure_periods(self) -> float:
        """How many periods a bearing the posterior was sure of stays credible without
        light: light lost within them is held through on that bearing, not searched for.
        Read only with :attr:`sure_in_view` (and ``supports_move``): the hold needs all."""

    def search_radius_deg(self) -> float:
        """How far from the last bearing the coasted posterior puts the transmitter: a search
        after a loss covers that far, then parks the gimbal on the last confident bearing."""

    def level_variance(self, lag_periods: int) -> float:
        """The fading's mean square change of log V over ``lag_periods``: the supervisor then
        checks each move against the light the last turn of the scan measured, and makes it
        only towards that light, or where the kind says the view needs it
        (``light_evidence.py``)."""

    #: A move is needed for the view when its ``view_gain`` reaches this.
    view_margin: ClassVar[float]
    #: What the last :meth:`supports_move` found the move gains of the view over a hold.
    view_gain: float
    #: And the view a hold keeps there (U_hold, 0-1): with ``fit_rate_span_fovs``, lit
    #: samples while the posterior expects less than ``supervisor.CONTRADICTED_VIEW`` in
    #: view moving or held (``lost_periods`` in a row) take the posterior as diverged.
    view_hold: float

    def coasted_bearing(self) -> tuple[list[float], list[float], list[float]]:
        """Per axis the coasted posterior's offset of the transmitter from the gimbal's axis
        (deg), its bearing rate and the rate's std (deg a period): with
        ``fit_rate_span_fovs``, light lost while the rate at the last lit sample was fast
        (``supervisor.MOVING_LOSS_FOVS``) is searched for from that offset, drifting at that
        rate, not held on the last sure bearing."""

    #: Whether the supervisor follows :meth:`dark_follow` through a loss of light while
    #: tracking (``dark_follow.py``).
    follows_in_dark: bool

    def dark_follow(self) -> Any:
        """Light lost while tracking, the posterior sure of the transmitter in view at the
        last lit sample: a ``dark_follow.DarkFollow`` from that sample's bearing and rate,
        which the gimbal follows in the dark (the supervisor, where ``follows_in_dark``)."""

    #: With ``coasted_bearing``: how sure the posterior is (0-1); the supervisor keeps the
    #: bearings of the lit periods at ``supervisor.SWAY_CONFIDENCE`` or more and fits a sway
    #: to them (``sway.py``), judged against ``in_view_deg``, the in-view radius (deg).
    confidence: float
    in_view_deg: float
    #: The aligned signal (V) a posterior started on a sway's path keeps (``start_from``'s x1).
    gain_v: float

    def take_rate(self, rate_deg: Sequence[float], std_deg: Sequence[float]) -> None:
        """A measurement of the bearing's rate per axis (deg a period) and its std, made
        apart from the samples (the supervisor's fitted sway, ``sway.py``): taken into the
        posterior's rate."""

    def widen(self) -> None:
        """The samples contradict the posterior (they measured the light against a move it
        says the view needs): widen it."""

    def turn_snr(self) -> float:
        """The largest |h|^2 (``light_evidence.py``'s first harmonic of log V) its response
        puts into a turn of the scan without fading, over the fading's mean square change of
        log V over a turn: a move the view needs is made on the posterior's word only where
        a few turns of it stand above the fading's bound (``supervisor.py``)."""


TRACKERS = Registry("estimator", doc="the tracker: paper (the paper's EKF and scan), "
                    "target_motion, circular_scan, quadrant, belief, still: the gimbal left "
                    "still (docs/trackers.md)",
                    contract=TrackerContract)

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class TrackerConfig:
    """The keys every tracker has: when it coasts, and the search for a lost transmitter."""

    min_signal_v: float | None = param(
        None, lo=0.0, hi=1e6, unset="the in-view level (metrics.in_view_sigmas noise floors)",
        doc="below this V_d the tracker coasts (predicts, no update)")
    search: bool = param(True, doc="search for the transmitter (a spiral) when the link is "
                         "lost")
    search_after_s: float = param(2.0, lo=0.0, hi=1e4,
                                  doc="search after this long without signal (before it, "
                                  "coast: a blockage hides a target that is still where "
                                  "predicted)")


TRACKERS.config_base = TrackerConfig


# Keys several kinds share, each default in one place.
def x0_param():
    return param(None, lo=-1e6, hi=1e6, unset="x1 from the first sample, the angles 0",
                 doc="x_hat_0 [V, deg, deg/period] (the bearing trackers use its x1)")


def r_diag_param():
    return param(None, lo=0.0, hi=1e9, lo_open=True,
                 unset="the signal chain's own noise at the measured level",
                 doc="R_EKF diagonal, V^2 (the bearing trackers use the first); given, the "
                 "chain's signal-dependent noise is still added")


def first_x1(config) -> float | None:
    """x0's x1 (V), or None: from the first sample."""
    return None if config.x0 is None else float(config.x0[0])


def first_r(config) -> float:
    """R_EKF's first entry (V^2); 0 when unset (the loop then adds the chain's noise)."""
    return 0.0 if config.r_diag is None else float(config.r_diag[0])


def q_diag_param():
    return param((1e-4, 1e-3, 1e-4), lo=0.0, hi=1e9, lo_open=True,
                 doc="Q_EKF diagonal (target_motion: the first, as the gain's relative walk)")


def fading_param():
    return param("estimated", choices=FADING_MODES,
                 doc="turbulence in the filter: estimated from its own innovations, told the "
                 "channel's sigma_I^2 (oracle: what a receiver could not know), or ignored "
                 "(docs/optics.md)")


@dataclass(frozen=True)
class TrackerContext:
    """What a tracker is built from besides its config: the loop's numbers and the receiver
    optics' responses (functions; ``sim/pointing.py`` makes them from the optics)."""

    n_axes: int = 1
    period_s: float = 0.1
    rate_limit_deg: float = 27.5  # the gimbal's rate limit, deg per control period
    half_fov_deg: float = 30.0  # the receiver's half field of view
    #: rho(theta) / rho(0) of the detector at off-axis angle theta (deg), and its slope.
    response: Callable[[float], float] | None = None
    response_slope: Callable[[float], float] | None = None
    #: A quadrant detector's qpd_pan against the pointing error (rad), and its slope.
    qpd_response: Callable[[float], float] | None = None
    qpd_response_slope: Callable[[float], float] | None = None
    #: The turbulence the channel applies (for filters told it: ``fading = "oracle"``).
    scintillation_index: float = 0.0
    coherence_time_s: float = 0.5
    #: How far the scan stage reaches (deg): the farthest a sample can look off the gimbal.
    scan_reach_deg: float = 20.0
    #: One count of the gimbal's encoder (deg; 0: exact): the encoder's rate is in counts.
    encoder_step_deg: float = 0.0
    #: The other end points its beam (or beacon) with a gimbal of its own, so the level this
    #: end receives aligned (x1) changes whenever it turns: a steered transmitter seen from
    #: the receiver, and the receiver seen from a steered transmitter.
    partner_steered: bool = False
    #: The link's optical margin to its target BER (dB) with both ends aligned at the start
    #: distance, unfaded: 10 log10 of the power on the detector over the power at which the
    #: data link meets its BER (``optics/link.py``'s ``Link.aligned_margin_db``, the design
    #: check's "margin to the target BER"). A pointing loss beyond it takes the data link
    #: down. None where the loop does not say (a tracker built outside a run): a kind reads
    #: it, or not, as it likes.
    link_margin_db: float | None = None


class TrackerKind:
    """The class attributes and class methods of :class:`TrackerContract`, with their
    defaults: a tracker kind subclasses it and writes the methods."""

    #: R of LQR/LQI designed for it, when ``controller.r`` is not given.
    default_lqr_r = DEFAULT_LQR_R
    #: Fraction of the LQR's feed-forward of the target's bearing acceleration applied.
    alpha_feedforward = 1.0
    #: Restart from "the target is on the detector's axis" when a search finds the link.
    reacquires_on_first_light = False
    #: Reads a quadrant detector's normalised differences (needs receiver optics with them).
    reads_qpd = False
    #: The strongest scintillation index (sigma_I^2) the kind was measured to hold the link
    #: at (docs/optics.md, docs/zoo.md), or None where nothing was measured: the design
    #: check (``design/check.py``) warns beyond it, and says nothing without one.
    tolerates_scintillation: float | None = None
    #: The longest control period (``controller.period_s``, s) the kind was measured to hold
    #: the links it serves at (docs/zoo.md), or None where nothing was measured: the design
    #: check warns beyond it, and says nothing without one.
    longest_period_s: float | None = None
    #: How the kind treats turbulence where its config has no ``fading`` choice (one of
    #: ``fading.FADING_MODES``), or None where it does not say (:func:`fading_treatment`).
    fixed_fading: str | None = None

    @classmethod
    def first_light_periods(cls, config, n_axes: int) -> int:
        """Samples a first-light fit takes (``supervisor.py``): one cycle of the kind's scan
        pattern (1: a kind without a scan)."""
        scan = getattr(config, "scan_deg", None)
        return len(scan) if scan else 1

    @classmethod
    def start_scan_deg(cls, config, n_axes: int) -> tuple[float, float] | None:
        """Where the scan stage starts (pan, tilt; deg), or None for the stage at zero."""
        return None


def fading_treatment(config) -> str | None:
    """How the tracker of ``config`` treats turbulence (the metric ``estimator_fading``): its
    ``fading`` choice where its config has one, else its kind's ``fixed_fading`` (the belief:
    "estimated", it learns the fading online; the still kind: "ignored"), else None."""
    chosen = getattr(config, "fading", None)
    if chosen is not None:
        return chosen
    return getattr(TRACKERS.of(config), "fixed_fading", None)


def control_holds_still(tracker, controllers: Sequence) -> bool:
    """Whether the control step leaves the gimbals still: the tracker (a kind or the object
    it builds) holds still (``holds_still``: the still kind, whose estimate always says
    aligned), or a controller does not turn the gimbal towards its estimate (``steers =
    False``: the open loop of ``controller.kind = "none"``). The supervisor then adds no step
    of its own (a quadrant detector's linear range, ``quadrant_recovery.py``); a search may
    still turn the gimbals (:func:`gimbals_held`)."""
    return (bool(getattr(tracker, "holds_still", False))
            or not all(getattr(c, "steers", True) for c in controllers))


def gimbals_held(tracker, controllers: Sequence, search: bool) -> bool:
    """Whether nothing turns the gimbals all run: the control step leaves them still
    (:func:`control_holds_still`) and no search runs (``search``: the tracker's config asks
    for one; a kind that holds still never searches). They then never reverse, so their
    backlash never opens (``uwoc-mj run --still``, ``scenario.STILL_GIMBAL``; the design
    check's ``held``)."""
    return control_holds_still(tracker, controllers) and (
        not search or bool(getattr(tracker, "holds_still", False)))
