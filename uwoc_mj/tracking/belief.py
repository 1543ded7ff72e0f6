"""The "belief" tracker: a point-mass (grid) filter over the transmitter's bearing, and a
gimbal that moves only as far as that posterior supports.

**Frame.** Per axis (pan, and tilt with two), b is the transmitter's bearing in the gimbal's
encoder frame (deg): the angle the gimbal would read pointing at it. G is the gimbal's angle,
integrated from the readings' encoder rates, and the pointing error is phi = G - b, with the
sign and the kinematics of ``bearing_ekf.py`` (phi_k = phi_{k-1} + g_{k-1} - omega_{k-1},
omega = b_k - b_{k-1}). The detector looks phi + psi off the transmitter on each axis (psi the
scan stage's angle), theta = sqrt(a_pan^2 + a_tilt^2) off its axis.

**The belief.** Weights on a grid of N points per axis (N^2 with two axes) over b, centred on
the posterior mean and spanning +-:data:`ZOOM_SIGMAS` posterior standard deviations (between
:data:`MIN_SPAN_FOVS` and :data:`MAX_SPAN_FOVS` half fields of view); the grid is re-centred
and zoomed (resampled, linear interpolation of the density) when the posterior has moved or
sharpened or widened past it. Prediction: the grid moves with the target's estimated bearing
rate (its coordinates shift, the weights stay) and diffuses by the bearing's random walk
(:data:`BEARING_WALK_FOVS` half fields of view per period, scaled by the motion's noise
learnt online from the samples' normalised innovations, plus the encoder's rate variance),
a Gaussian kernel per axis applied once the accumulated variance reaches a quarter of a grid
step. The bearing rate is a small Kalman filter per axis on (b, omega), constant velocity,
fed each period with the grid update's equivalent linear measurement: the z and R that turn
the grid's prior moments (m-, v-) into its posterior ones (m+, v+), 1/R = 1/v+ - 1/v-.

**The likelihood** is the receiver's own calibrated response: the sample V = A g(theta) +
noise, g = rho(theta) / rho(0) of the receiver optics (``TrackerContext.response``, tabulated
once as log g), A the aligned signal times the fading. The gain is not known: each grid node
carries its own L = log A, a scalar Kalman filter given the transmitter at that node
(Rao-Blackwellised: a common variance P_L, a mean per node), with a random walk (the link's
gain and the slow part of the fading) and a white part w (the fast part of the fading). Given
a node, log V ~ N(L + log g, s = P_L + w + D_m / 2 + sigma_n^2 / V^2 +
:data:`MODEL_LOG_VARIANCE`); a node stands for its grid cell, so its likelihood is the
cell's: the variance widened by c_i = (change of log g across the node's own cell)^2 / 12 (at
most the steepest slope's where g >= 0.05, times the cell) and normalised by sqrt(s / (s +
c_i)), so that a likelihood sharper than the grid does not fall between its nodes while a
node on a flat top keeps the sample's own spread (widened everywhere by the cliff's steepest
slope, a focused lens's flat-top samples said next to nothing: ``tests/test_belief.py``
against brute-force Bayes). That is the fading marginalised: the integral of the log-normal
fading against the sample is closed-form in log V (exact when the detector's noise is small
against V; the noise enters by the delta method), so a deep fade is explained by the fading
wherever the grid puts the transmitter, and moves the belief little. Each node's likelihood
also carries a floor, :data:`OUTLIER` (relative to a perfectly explained sample): a sample no
pointing explains says nothing about pointing. A dark sample (below the in-view level, among
lit ones) has likelihood P(A g < V + 2 sigma_n); on a response with no edge within the scan
stage's reach (a bare photodiode's cosine) it is kept until the next lit sample of its scan
cycle and taken then, on the detector's direction it had (a whole dark cycle, which the
supervisor coasts through, is a blockage or a loss: its darks are dropped,
:meth:`BeliefTracker._defer_dark`). A quadrant detector's normalised differences
add q = h(phi + psi) + N(0, :data:`QPD_VARIANCE` + sigma_n^2 / V^2 + (slope cell)^2 / 12)
per axis.

**The fading, estimated from the receiver's own samples.** With r_k = log V_k - E[log g_k]
(the posterior's), the running mean squares (window :data:`FADING_WINDOW` periods) of its
differences over m = :data:`FADING_LAG` periods and over 2 m, whole turns of the scan circle
(where the scan's own modulation cancels), each squared difference clipped at
:data:`FADING_CLIP` times its window's robust mean square (a median's): D_m = m q + 2 w
and D_2m = 2 m q + 2 w for a walk q and a white part w give both (q = (D_2m - D_m) / m,
w = (D_m - m q) / 2, neither below zero): the fading's variance and its coherence, as the
random walk of L (q, at least :data:`GAIN_WALK`) and the white w. The likelihood's variance
also takes D_m / 2, the fading's variance over a scan's span (:attr:`scan_fading`): fading
that decorrelates over a scan or slower moves V within a turn of the circle as the scan's
own modulation does, and the walk's Kalman filter, tracking the level from one sample to
the next, leaves that part to be read as pointing.

**Control from the belief.** What the controllers read (:attr:`x`, ``bearing_ekf``'s layout
with order 1) is the posterior mean of phi and the bearing rate, scaled by the confidence
c = clip((s_hi - s) / (s_hi - s_lo), 0, 1), s the largest axis's posterior std of b, s_lo
and s_hi :data:`SHARP_FOVS` and :data:`FLAT_FOVS` of the half field of view (a posterior
flat over the field of view has std 0.5-0.58 of it). Flat evidence (c = 0) reads phi = 0 and
a still target: the LQR stops the gimbal, and a still gimbal sends no command. The scan
stage circles the pointing axis as the circular scan does (radius 2 s, never below where the
response has a slope, ``circular_scan.edge_radius_deg``): the probe that gains information,
inside the field of view; a quadrant detector needs none. On a flat-topped response (a focused
lens) the circle is centred where the posterior puts the transmitter instead, scaled by the
confidence (:meth:`BeliefTracker.scan_deg`). On a response with no edge within the stage's
reach (a bare photodiode's cosine: the circle at the 20 deg reach, its far side past a 30 deg
field stop wherever the pointing error passes 10 deg) each point of the circle is pulled in
towards the axis as far as keeps the detector within the in-view radius (within the angle
whose pointing loss spends the data link's present margin, ``TrackerContext.link_margin_db``
moved by the receiver's own level since, and within the first-light turn's radius while the
supervisor refuses the moves the circle informs: :meth:`BeliefTracker._spend_deg`) less
:data:`FAR_SIDE_SIGMAS` posterior stds of the believed bearing, :data:`FADING_STD_INFLATION`
times that where a turn says little against the fading (where the fading is measured
and a turn can carry the bearing against it; else the circle is the first-light turn's,
:data:`PULL_IN_TURN_SNR`), the first-light turn is a
third of the half field of view where the axis sees the transmitter, and the gain's walk is
floored at :data:`NO_EDGE_GAIN_WALK`, so that the circle's first harmonic, not the stop's
crossings, centres the gimbal; a first-light fit that the response cannot explain there is
refused and the turn taken again with the gimbal held (:attr:`refits_unexplained_light`,
``supervisor.FIT_MISFIT_P``): the turn's modulation is then the fading's.

Acquisition is the supervisor's (``supervisor.py``): its search and first-light fit, after
which :meth:`BeliefTracker.start_from` lays the grid around the fit (its std at least
:data:`START_STD_FOVS` half fields of view); on a lens or a quadrant detector the fit also
tries a transmitter moving over the turn (:attr:`BeliefTracker.fit_rate_span_fovs`,
``supervisor.fit_moving_light``), and where that is taken the rate filters start from its
rate (std at least :data:`START_RATE_STD_SHARE` of it). Numbers in, numbers out (the tracking room):
degrees and control periods.
"""

from __future__ import annotations

import bisect
import math
import operator
from collections.abc import Callable
from dataclasses import dataclass
from math import sqrt

import numpy as np

from uwoc_mj.config import param
from uwoc_mj.tracking import belief_native
from uwoc_mj.tracking.bearing_ekf import axis_model, encoder_rate_variance
from uwoc_mj.tracking.circular_scan import (
    EDGE_RESPONSE,
    POINTS_PER_CIRCLE,
    edge_radius_deg,
    falls_to_deg,
)
from uwoc_mj.tracking.dark_follow import DarkFollow, WalkHistory, fused_rate, learnt_tau_s
from uwoc_mj.tracking.registry import (
    TRACKERS,
    TrackerConfig,
    TrackerContext,
    TrackerKind,
    r_diag_param,
)
from uwoc_mj.tracking.supervisor import (
    IN_VIEW_RESPONSE,
    TURN_SIGNAL_OFFSETS,
    ResponseTable,
)

#: The grid spans this many posterior standard deviations either side of the mean.
ZOOM_SIGMAS = 5.0
#: The grid's half-span, in half fields of view: at least (resolution for a sharp belief:
#: N points over 0.05 of the half field of view) and at most (the supervisor declares a loss
#: beyond 1.5).
MIN_SPAN_FOVS = 0.05
MAX_SPAN_FOVS = 2.0
#: The transmitter's bearing random walk per control period, in half fields of view (std):
#: a sway of the zoo's moves the bearing by up to a few tenths of a half field of view a
#: period, which the rate filter follows; the walk covers its changes.
BEARING_WALK_FOVS = 0.05
#: The bearing rate's random walk per period (std), in half fields of view per period.
RATE_WALK_FOVS = 0.01
#: The motion's noise learnt online (covariance matching on the samples' innovations): each
#: period with a sample (lit, or dark among lit ones) the process noise's scale s (on the
#: bearing's walk and the rate's walk alike) moves by exp(PROCESS_GAIN (min(NIS,
#: PROCESS_NIS_CAP) - 1)), NIS the sample's
#: probability integral transform under the prior's predictive mixture made a chi-square
#: of one degree (``_predictive_nis``, a dark sample's in expectation given that it was
#: dark, ``_dark_predictive_of``; with a quadrant detector the differences' moment-matched
#: one, ``_difference_nis``: the sum's level is the gain's), so that its mean is driven to 1
#: (a prior as wide as its errors); s within 1 .. PROCESS_SCALE_MAX, the diffusion kernels
#: rebuilt when s has moved by a factor PROCESS_REBUILD since they were.
PROCESS_GAIN = 0.05
PROCESS_NIS_CAP = 9.0
PROCESS_SCALE_MAX = 100.0
PROCESS_REBUILD = 1.25
#: The bearing rate's prior std after a first-light fit, in half fields of view per period.
RATE_PRIOR_FOVS = 0.02
#: The rates a first-light fit tries for a moving transmitter, either side of 0, in half
#: fields of view per period (``supervisor.fit_moving_light``): the zoo's fastest sways peak
#: at 0.2-0.4 (docs/history/zoo.md, "Lens and quadrant cases the belief loses").
FIT_RATE_SPAN_FOVS = 0.4
#: The std of a moving fit's rate is taken as at least this share of the rate itself: the
#: fit reads the rate's mean over a turn of the scan (0.8 s), and a sway's rate turns over
#: its swing; held tighter (its grid's 0.025 half fields of view a period), the posterior
#: carried on at the turn's rate after the sway had turned and the light held the gimbal
#: (zoo seed 2032's 61, a defocused one-axis sway: in view 0.83 with a still fit, 0.33 with
#: the moving fit's rate held to its spread, 0.94 with it at half the rate; docs/zoo.md).
START_RATE_STD_SHARE = 0.5
#: The confidence's corners, in half fields of view of the posterior std: sharp (track
#: fully) and flat (hold).
SHARP_FOVS = 0.1
FLAT_FOVS = 0.3
#: The first-light fit's std is taken as at least this (half fields of view): a fit of one
#: scan cycle is a point estimate, its spread optimistic under fading.
START_STD_FOVS = 0.2
#: The circle is aimed at the posterior (:meth:`BeliefTracker.scan_deg`) where the response
#: stays within FLAT_TOP_RESPONSE of its peak out to FLAT_TOP_SHARE of the circle's smallest
#: radius: the zoo's focused lenses 0.999 or more, its defocused lenses and bare photodiode
#: 0.98 or less.
FLAT_TOP_RESPONSE = 0.99
FLAT_TOP_SHARE = 0.8
#: Variance of log V the response model leaves out (a 5 % model error).
MODEL_LOG_VARIANCE = 0.05 ** 2
#: The likelihood floor of a grid point, relative to a sample it explains perfectly.
OUTLIER = 1e-3
#: Points of the response table over 0 to its reach (the nearest is taken: 1e-4 of the
#: reach apart, a few thousandths of a degree for a narrow field of view).
RESPONSE_TABLE_POINTS = 10001
#: The floor of log g (below it a sample with signal is as unlikely as the floor allows).
LOG_RESPONSE_FLOOR = math.log(1e-6)
#: A quadrant difference's variance besides the detector's noise (model error of the table).
QPD_VARIANCE = 1e-4
#: The gain's random walk per period (variance of log A): a swaying Gaussian beam changes
#: the received gain by up to 30 % a second (circular_scan.EMBODIED_GAIN_WALK).
GAIN_WALK = 3e-3
#: The gain's walk's floor where the response has no edge within the scan stage's reach (a
#: bare photodiode's cosine, :attr:`BeliefTracker.rides_edge` False): there a turn of the
#: circle modulates log V by a few % only (10 deg off axis at 20 deg of radius, ln cos 10 deg
#: - ln cos 30 deg = 0.13 peak to peak, a first harmonic of 0.064), the order of
#: GAIN_WALK's 5.5 % a period (its std, sqrt 3e-3), and a floor that high reads the circle's
#: first harmonic as the gain's walk; the walk is then what the samples measure
#: (:meth:`BeliefTracker._fading_python`), down to this.
NO_EDGE_GAIN_WALK = 3e-5
#: The variance of L after a first-light fit (10 % on the aligned signal).
START_GAIN_VARIANCE = 0.01
#: The fading's white part before the samples have said anything (variance of log V).
WHITE_PRIOR = 0.01
#: The fading estimate's window (periods) and its lag (periods): whole turns of the scan's
#: circle, so that the scan's own modulation of V cancels in the differences.
FADING_WINDOW = 50.0
FADING_LAG = POINTS_PER_CIRCLE
#: Each squared difference enters the running mean at most FADING_CLIP times the window's
#: robust mean square (the median of its last FADING_WINDOW squared differences over
#: :data:`CHI2_1_MEDIAN`), once the window holds a turn of them: a burst of samples the
#: posterior's log g did not explain (the transmitter over a lens's edge, a lost and found
#: view) is not read as fading, while log-normal fading (Gaussian differences of log V,
#: beyond the clip once in 370) is measured at its variance (the clipped mean is 0.995 of
#: the true one) and a turn that shows a stronger fading raises the median within a window.
FADING_CLIP = 9.0
#: The median of a chi-square of one degree (scipy.stats.chi2.ppf(0.5, 1)): a Gaussian
#: difference's median square over its mean square.
CHI2_1_MEDIAN = 0.45493642311957283
#: The fading is taken as measured (for the supervisor's test of a move against it,
#: :meth:`BeliefTracker.level_variance`) once its prior's weight in the running mean has
#: fallen to this: a turn's differences, (1 - 1 / FADING_WINDOW)^FADING_LAG.
FADING_MEASURED_WEIGHT = (1.0 - 1.0 / FADING_WINDOW) ** FADING_LAG
#: Without a noise figure, a dark sample is taken as below this fraction of the gain.
DARK_FRACTION = 0.05
#: A move is made only if it raises the posterior's expected in-view fraction by at least
#: MOVE_MARGIN, or leaves it at least SURE_IN_VIEW (the posterior sure the transmitter stays
#: in view): the expected gain must exceed the expected loss by more than the grid's own
#: rounding.
MOVE_MARGIN = 0.01
SURE_IN_VIEW = 0.999
#: A search after a loss covers the coasted posterior's mean offset and this many of its
#: stds beyond the in-view radius (:meth:`BeliefTracker.search_radius_deg`).
SEARCH_SIGMAS = 1.0
#: Points of the in-view fraction's table, evenly spaced in r^2 from 0 to its reach (R + a)^2:
#: steps of a few thousandths of a degree near the view's edge for a narrow field of view.
IN_VIEW_TABLE_POINTS = 1024


def _libm_acos(x: np.ndarray) -> np.ndarray:
    """acos of each entry by the C library, as belief.c's table takes it: numpy's arccos is
    its own SIMD code on CPUs with AVX-512 (SVML), which differs from the C library's in the
    last bit for about one argument in ten; the table is built once per scan radius, so the
    loop over its points costs nothing that matters."""
    return np.fromiter(map(math.acos, x.tolist()), float, x.size)
#: Where the response has no edge within the stage's reach, the circle's points are pulled in
#: towards the gimbal's axis so that the detector stays within the in-view radius less
#: FAR_SIDE_SIGMAS posterior stds of where the posterior puts the transmitter
#: (:meth:`BeliefTracker.scan_deg`): the far side of a 20 deg circle crosses a 30 deg field
#: stop wherever the pointing error passes 10 deg, and each crossing is a period out of view
#: that a still gimbal keeps in view.
FAR_SIDE_SIGMAS = 2.0
#: A response whose first point at or under EDGE_RESPONSE within the stage's reach is under
#: this share of it has fallen off a field stop, not down a slope (:func:`falls_off_stop`).
STOP_RESPONSE = 0.5


def falls_off_stop(response: Callable[[float], float], reach_deg: float) -> bool:
    """Whether ``response`` (relative, 1 on axis, deg) falls to EDGE_RESPONSE within
    ``reach_deg`` off a field stop rather than down a slope: at the first angle where it is
    at or under EDGE_RESPONSE (bisection) it is under STOP_RESPONSE of it. A bare
    photodiode's cosine cut at a stop inside the reach is 0 there; a lens's response,
    however focused, falls continuously and is found at EDGE_RESPONSE itself. Such a
    response has no edge for the circle to ride (:attr:`BeliefTracker.rides_edge`)."""
    if response(reach_deg) > EDGE_RESPONSE:
        return False
    return response(falls_to_deg(response, EDGE_RESPONSE, reach_deg)) < (STOP_RESPONSE
                                                                          * EDGE_RESPONSE)
#: ... once a turn of the circle can carry the bearing against the fading (the turn's signal
#: over the fading, :meth:`BeliefTracker.turn_snr`, at least this) and a turn of samples has
#: measured the fading: before, or under a fading that swamps the cosine's first harmonic,
#: the posterior's spread is no bound on its error (a fit read on the fading's side, 2-3
#: stds off), and the circle is the first-light turn's (:data:`FIT_RADIUS_FOVS`) whatever
#: the posterior says: in view wherever the transmitter is within the in-view radius less
#: that of the axis, as a still gimbal with the transmitter that far in.
PULL_IN_TURN_SNR = 0.1
#: Where a turn can say little of the bearing against the fading (:meth:`BeliefTracker.turn_snr`
#: under FADING_INFLATION_TURN_SNR), the posterior's std is taken as FADING_STD_INFLATION
#: times its own in the circle's pull-in (:meth:`BeliefTracker._pulled_in`): the posterior
#: is overconfident there. Measured on the zoo's bare photodiodes (tuning seeds 2026's tune
#: half and 2027, 60 s each, per period and axis, benchmarks/belief_calibration.py's z
#: binned by turn_snr): turbulent, mean z^2 1.35 (turn_snr under 0.05), 2.26 (0.05-0.1),
#: 1.83 (0.1-0.2), 1.45 (0.2-0.5); calm 0.53 (0.2-0.5), 0.18 (0.5-1), 0.02-0.06 above 1.
#: 1.5 is the square root of the largest, 2.26: the far point's FAR_SIDE_SIGMAS stds become
#: three of the posterior's own.
FADING_INFLATION_TURN_SNR = 0.5
FADING_STD_INFLATION = 1.5
#: The first-light turn's radius where the response has no edge within the stage's reach, in
#: half fields of view (:meth:`BeliefTracker.first_light_scan_deg`): the fit's turn stays in
#: view for a transmitter within 1 - FIT_RADIUS_FOVS of the half field of view.
FIT_RADIUS_FOVS = 1.0 / 3.0
#: Where the response has no edge within the stage's reach, the gimbal held still: once it has
#: been at rest (no rate commanded) for HELD_STILL_PERIODS periods, a whole turn of the
#: circle, under a fading that swamps the turn (:meth:`BeliefTracker.turn_snr` under
#: :data:`PULL_IN_TURN_SNR`, measured) whose white part, the part a turn's trend cannot take
#: out, is the channel's (the turn's signal under :data:`FADING_INFLATION_TURN_SNR` of it
#: alone, :meth:`BeliefTracker.white_turn_snr`: a moving transmitter's level, a walk, raises
#: D_m, not the white part), the gimbal is a still gimbal (:attr:`BeliefTracker.held_still`):
#: the circle at rest on the axis and every move refused, until the turn's signal rises to
#: :data:`PULL_IN_TURN_SNR`, the gimbal turns (a search) or a fit starts the belief again.
HELD_STILL_PERIODS = POINTS_PER_CIRCLE
#: A hold is made only on HOLD_LEVEL_PERIODS lit samples in a row at rest (two turns, the
#: fading estimate's longest lag's window: the light had steadily), and the mean log V of
#: that window is its reference (:meth:`BeliefTracker._hold_still`).
HOLD_LEVEL_PERIODS = 2 * POINTS_PER_CIRCLE + 1
#: A hold is let go, and not made again until the gimbal has moved, where the mean log V of the
#: last HOLD_LEVEL_PERIODS lit samples in a row has stayed under the reference less
#: HOLD_LEVEL_SIGMAS sqrt(D_2m) (D_2m at the hold: the fading's mean square change of log V
#: over two turns) for HOLD_FALL_PERIODS periods in a row: the transmitter's own level trends
#: (a walk carries it off its beam or away, and a gimbal held still loses it), which pure
#: fading does not beyond its coherence time; 3 s is 1.5 of the longest coherence the zoo
#: draws (2 s). A deep fade of a strong, slow fading passes the level bound for a second or
#: so (zoo seed 2030's 16 and 104, sigma_I^2 0.22 and 0.16, 1.2 and 1.8 s coherence: let go
#: there on the first window under the bound, the gate let a move through on a posterior 28
#: and 31 deg off the truth and the view was lost: docs/trackers.md).
HOLD_LEVEL_SIGMAS = 3.0
HOLD_FALL_PERIODS = 30
#: A hold is made only while the gimbal has turned by at most HOLD_TRAVEL_FOVS half fields
#: of view (on each axis, the sum of its rates over the periods tracked) from the axis it
#: started on, and the supervisor has not turned it (a search, a slew:
#: :meth:`BeliefTracker.left_still_axis`): held there, it keeps the still gimbal's view of a
#: transmitter within the in-view radius less that of the still gimbal's axis. Held farther
#: off, a transmitter the still gimbal keeps walks out of the held gimbal's view.
HOLD_TRAVEL_FOVS = 0.1
#: A hold is let go where the turn's signal over D_m (:meth:`BeliefTracker.turn_snr`) rises
#: to HOLD_RELEASE_TURN_SNR, twice the :data:`PULL_IN_TURN_SNR` it is made under: where it
#: hovers at the threshold (zoo seed 2034's 104: 0.08-0.10), a hold let go at it leaves the
#: gate a posterior the rest taught no bearing.
HOLD_RELEASE_TURN_SNR = 2.0 * PULL_IN_TURN_SNR
#: A hold let go (:meth:`BeliefTracker._hold_still`) refuses every move for HOLD_SETTLE_PERIODS
#: periods more, a whole turn of the circle: while held the circle is at rest on the axis, so
#: the supervisor's test of a move against the light the last turn measured
#: (``light_evidence.py``) has no turn to test (its scan angles all 0, or the turn forgotten:
#: the scan stage idle) and lets every move through, and the posterior, which the rest taught
#: no bearing, would be acted on alone (zoo seed 2035's 40: let go at 3.8 s, a move of
#: -0.9 deg at 4.0 s, two samples into the turn, and the axis 12 -> 15 deg off: docs/trackers.md).
HOLD_SETTLE_PERIODS = POINTS_PER_CIRCLE
#: A quadrant detector's first-light fit (it has no scan turn to run: its differences read
#: the bearing at every sample) holds the gimbal at most QPD_FIT_S (the zoo's 0.1 s times
#: POINTS_PER_CIRCLE samples), in fewer samples at a longer control period, and never fewer
#: than QPD_FIT_MIN_PERIODS (:meth:`BeliefTracker.held_fit_periods`): the transmitter moves
#: on while the gimbal holds, and at 5 Hz the eight samples' 1.6 s let a 2.6 deg/s sway carry
#: the zoo's quadrant case 6 off a 2 deg view before the fit (in view 0.400 at
#: controller.period_s 0.2, 0.993 with four samples: docs/history/zoo.md, "The belief at a
#: slow control rate").
QPD_FIT_S = 0.8
QPD_FIT_MIN_PERIODS = 3


#: The data link's present margin (:meth:`BeliefTracker.present_margin_db`) is read from the
#: mean log level of this many lit samples in a row (two turns of the circle: under a
#: log-normal fading of variance s^2 the mean's std is s / 4).
MARGIN_LEVEL_PERIODS = 2 * POINTS_PER_CIRCLE

#: dB per neper of power (10 / ln 10): a log level's change in dB.
DB_PER_NEPER = 10.0 / math.log(10.0)

#: The present margin's reading error (:meth:`BeliefTracker.margin_error_db`) is this many
#: standard errors of the change of the window's mean level since the first whole window
#: (each window's samples' std over sqrt(:data:`MARGIN_LEVEL_PERIODS`)). Where the margin is
#: read positive by more than it, an aligned axis surely keeps the data link, and while the
#: supervisor refuses the moves the circle informs, the circle spends at most the margin less
#: this error (:meth:`BeliefTracker._small_margin_cap_deg`; fresh18's
#: s11, Kekatos's range at a 0.002 dB margin: docs/trackers.md).
MARGIN_ERROR_STDS = 2.0


#: With two axes and the compiled kernel, the diffusion's two products (``_advance``) are
#: belief.c's (``uwoc_belief_diffuse``: numpy's dot's bits, the call's overhead saved) on
#: grids of up to this many points per axis: OpenBLAS computes a product of up to 64^3
#: multiply-adds in one thread (its gemm's threshold), in the order belief.c repeats;
#: beyond, numpy's dot.
DIFFUSE_NATIVE_POINTS = 64


#: With two axes, :meth:`BeliefTracker.axis_view`'s entries of x per axis.
_AXIS_VIEW = (np.array([0, 1, 2, 5]), np.array([0, 3, 4, 6]))
#: :meth:`BeliefTracker.axis_floats`'s getters of those entries (a tuple of them).
_AXIS_ITEMS = tuple(operator.itemgetter(*(int(i) for i in v)) for v in _AXIS_VIEW)
#: :meth:`BeliefTracker.turn_signal`'s circle (cos w, sin w at the turn's points, w = 2 pi j
#: / N) and its offsets' indices 0 .. TURN_SIGNAL_OFFSETS - 1 (floats), made once.
_TURN_W = 2.0 * math.pi * np.arange(POINTS_PER_CIRCLE) / POINTS_PER_CIRCLE
_TURN_CIRCLE = (np.cos(_TURN_W), np.sin(_TURN_W), np.arange(TURN_SIGNAL_OFFSETS, dtype=float))
#: The compiled fading's constants (belief_module.c's ``fading``): the lag, the running mean's
#: weight, the gain's walk, the clip's window (differences) and the clip over the window's
#: median.
_FADING_CONSTANTS = (FADING_LAG, 1.0 / FADING_WINDOW, GAIN_WALK, int(FADING_WINDOW),
                     FADING_CLIP / CHI2_1_MEDIAN)
#: The compiled process noise's constants (belief_module.c's ``process_scale``).
_PROCESS_CONSTANTS = (PROCESS_GAIN, PROCESS_NIS_CAP, PROCESS_SCALE_MAX,
                      math.log(PROCESS_REBUILD))


def _clipped(window: list, ordered: list, square: float) -> float:
    """``square`` appended to ``window`` and put in order into ``ordered`` (the same values
    sorted; past FADING_WINDOW entries the first of ``window`` leaves both), and returned at
    most :data:`FADING_CLIP` times the window's median over :data:`CHI2_1_MEDIAN` (the
    middle entry, or the mean of the two middle ones) once the window holds FADING_LAG
    entries (belief_module.c's ``clipped``)."""
    window.append(square)
    bisect.insort(ordered, square)
    if len(window) > _FADING_CONSTANTS[3]:
        del ordered[bisect.bisect_left(ordered, window.pop(0))]
    n = len(ordered)
    if n < FADING_LAG:
        return square
    h = n // 2
    median = ordered[h] if n % 2 else 0.5 * (ordered[h - 1] + ordered[h])
    return min(square, _FADING_CONSTANTS[4] * median)


#: [(ndtr into its argument, ndtri)], once asked (:func:`_normal`).
_NORMAL: list = []


def _normal():
    """(Phi written into a float64 array and returned, Phi^-1 of a float): belief.c's ndtr
    and ndtri (scipy.special's to the bit: tests/test_belief_native.py), or scipy's where the
    compiled arithmetic is not built (imported then, about 0.2 s: at the kind's build)."""
    if not _NORMAL:
        if belief_native.missing() is None:
            functions = belief_native.functions()
            c_ndtr, c_ndtri = functions[8], functions[9]

            def ndtr_into(x: np.ndarray) -> np.ndarray:
                c_ndtr(x, x)
                return x

            _NORMAL.append((ndtr_into, c_ndtri))
        else:
            from scipy.special import ndtr, ndtri

            _NORMAL.append((lambda x: ndtr(x, out=x), lambda p: float(ndtri(p))))
    return _NORMAL[0]


def _interpolation_matrix(new: np.ndarray, old: np.ndarray) -> np.ndarray:
    """M with (M @ f_old) = f linearly interpolated at ``new`` (0 outside ``old``; both
    evenly spaced, increasing)."""
    n_old = old.size
    f = (new - old[0]) * (1.0 / (old[1] - old[0]))
    ok = (f >= 0.0) & (f <= n_old - 1)
    i0 = np.clip(np.floor(f).astype(int), 0, n_old - 2)
    frac = f - i0
    m = np.zeros((new.size, n_old))
    rows = np.nonzero(ok)[0]
    m[rows, i0[rows]] = 1.0 - frac[rows]
    m[rows, i0[rows] + 1] = frac[rows]
    return m


def _diffusion_matrix(distance_d2: np.ndarray, distance: np.ndarray,
                      cells2_variance: float) -> np.ndarray:
    """Column-stochastic Gaussian kernel on an evenly spaced grid, K[i, j] = exp(-(i - j)^2 /
    (2 v)) over its column's sum: ``distance_d2`` the squared index distances 0, 1, 4, ...
    (the exponential taken once per distance), ``distance`` |i - j| per entry,
    ``cells2_variance`` v, the variance in grid steps squared."""
    k = np.exp(distance_d2 * (-0.5 / cells2_variance))[distance]
    return k * (1.0 / k.sum(axis=0))


class RateFilter:
    """Per axis, a constant-velocity Kalman filter on (b, omega) fed by equivalent linear
    measurements of b (deg, deg per period). Its covariance is kept as three floats (var_b,
    cov, var_omega), :attr:`p` the matrix they make."""

    __slots__ = ("b", "omega", "var_b", "cov", "var_omega", "q_omega")

    def __init__(self, b: float, var_b: float, var_omega: float, q_omega: float) -> None:
        self.b, self.omega = float(b), 0.0
        self.var_b, self.cov, self.var_omega = float(var_b), 0.0, float(var_omega)
        self.q_omega = float(q_omega)

    @property
    def p(self) -> list[list[float]]:
        """The covariance of (b, omega)."""
        return [[self.var_b, self.cov], [self.cov, self.var_omega]]

    def predict(self) -> None:
        a, c, d = self.var_b, self.cov, self.var_omega
        self.b += self.omega
        self.var_b, self.cov, self.var_omega = a + 2 * c + d, c + d, d + self.q_omega

    def update(self, z: float, r: float) -> None:
        a, c, d = self.var_b, self.cov, self.var_omega
        s = a + r
        kb, ko = a / s, c / s
        nu = z - self.b
        self.b += kb * nu
        self.omega += ko * nu
        self.var_b, self.cov, self.var_omega = (1 - kb) * a, (1 - kb) * c, d - ko * c

    def set_b(self, b: float, var_b: float) -> None:
        """Take the grid's moments of b, keeping the correlation with omega."""
        scale = math.sqrt(max(var_b, 1e-30) / max(self.var_b, 1e-30))
        self.b = float(b)
        self.var_b, self.cov = float(var_b), self.cov * scale

    def take_moments(self, b_minus: float, var_minus: float, b_plus: float,
                     var_plus: float) -> None:
        """A grid update's prior (b-, v-) and posterior (b+, v+) moments of b: set_b(b-,
        v-), then, if v+ < v- (1 - 1e-9), the update with the equivalent linear measurement
        (1/R = 1/v+ - 1/v-, z = R (b+ / v+ - b- / v-)), then set_b(b+, v+); the same
        arithmetic in one call."""
        # max(x, 1e-30) as a conditional (the same selection, nan included): no calls.
        a = self.var_b
        c = self.cov * sqrt((1e-30 if 1e-30 > var_minus else var_minus)
                            / (1e-30 if 1e-30 > a else a))
        a = float(var_minus)
        if var_plus < var_minus * (1.0 - 1e-9):
            r = 1.0 / (1.0 / var_plus - 1.0 / var_minus)
            z = r * (b_plus / var_plus - b_minus / var_minus)
            s = a + r
            kb, ko = a / s, c / s
            self.omega += ko * (z - float(b_minus))
            a, c, self.var_omega = (1 - kb) * a, (1 - kb) * c, self.var_omega - ko * c
        self.cov = c * sqrt((1e-30 if 1e-30 > var_plus else var_plus)
                            / (1e-30 if 1e-30 > a else a))
        self.b = float(b_plus)
        self.var_b = float(var_plus)


@TRACKERS.register("belief")
class BeliefTracker(TrackerKind):
    """The module's grid filter and belief-gated control (module docstring).

    Keyword arguments: ``n_axes``; ``half_fov_deg``; ``response(theta_deg)`` (relative, 1 on
    axis); ``qpd_response(e_rad)`` or None; ``rate_limit_deg`` (deg per period);
    ``scan_reach_deg``; ``encoder_step_deg``; ``grid_points`` per axis (one axis: twice as
    many, less one); ``scan`` (circle the scan stage: None, when there is no quadrant
    detector); ``learn`` (False: the gain L and the fading stay at their priors, ``gain_v``
    and ``white_variance``, for tests); ``bearing_walk_deg``, ``rate_walk_deg`` and
    ``rate_prior_deg`` (stds per period; None: the module's, in half fields of view);
    ``outlier``, the likelihood's floor (:data:`OUTLIER`); ``kernel``, "c" (the compiled
    grid arithmetic, ``belief_native.py``: a run's) or "numpy" (the reference it is tested
    against).
    """

    @dataclass(frozen=True)
    class Config(TrackerConfig):
        r_diag: tuple[float, float] = r_diag_param()
        grid_points: int = param(31, lo=11, hi=201,
                                 doc="points of the belief's grid per axis (one axis: twice "
                                 "as many, less one)")
        hold_still: bool = param(
            True, doc="under a fading that swamps the scan's turn, hold the gimbal as a still "
            "gimbal (circle and moves stopped) once it has rested a turn with the light, on "
            "the axis it started on; while held its lit samples carry no bearing (the "
            "posterior is the motion model's prediction, the rate at its prior: only a dark "
            "sample moves it); let go where the turn's signal returns or the level keeps "
            "falling, every move refused for a turn more; a bare photodiode's only (a lens's "
            "circle rides its edge, a quadrant detector has none: never held there); false: "
            "never held (docs/history/trackers.md, 'A hold let go settles a turn')")

    reacquires_on_first_light = True
    #: The strongest sigma_I^2 the zoo draws (benchmarks/zoo.py); how it fares there is in
    #: docs/zoo.md.
    tolerates_scintillation = 0.3
    #: Its constants are per control period, chosen at the zoo's 0.1 s: on the zoo's tune
    #: half at 0.2 s it lost four feasible lens links with the light there and fell below the
    #: still gimbal in six cases (one at 0.1 s); at 0.05 s every case with the light there held
    #: (docs/zoo.md, "The trackers on links the zoo does not draw"). The check warns beyond.
    longest_period_s = 0.1
    #: Its response covers the field of view's edge: a dark sample is a measurement.
    uses_dark_samples = True
    #: Its searches run at the pattern's top speed (``supervisor.py``: a half field of view
    #: per period, up to the gimbal's whole rate limit): on the bare photodiode's 30 deg a
    #: sweep at a quarter of the rate limit leaves a transmitter started outside the view
    #: dark for 2.5-6 s (docs/trackers.md, "Acquisition").
    searches_at_top_speed = True
    #: With a quadrant detector its likelihood is the differences' (and it does not scan).
    uses_qpd = True
    #: Its likelihood is the response itself: on a focused lens's flat top the bearing is
    #: read where the response falls off (docs/trackers.md).
    reads_cliff = True
    #: It asks the servo's command path for backlash take-up and error feedback
    #: (``receiver.gimbal.compensation = "auto"``).
    compensates_servo = True
    #: While its moves are refused its circle keeps the margin less its reading error
    #: (:meth:`_small_margin_cap_deg`; the design check reads it).
    holds_scan_within_margin = True
    #: It has no ``fading`` choice: it learns the fading's variance and coherence from its own
    #: samples (the module docstring), so the metric ``estimator_fading`` says "estimated".
    fixed_fading = "estimated"
    order = 1
    #: The gain of the expected in-view fraction over a hold from which a move is needed for
    #: the view (:meth:`supports_move`; the supervisor asks no more of such a move).
    view_margin = MOVE_MARGIN
    #: What is wrong with its compiled grid arithmetic (None: it loads).
    native_missing = staticmethod(belief_native.missing)

    @classmethod
    def first_light_periods(cls, config, n_axes: int) -> int:
        return POINTS_PER_CIRCLE

    def held_fit_periods(self, periods: int) -> int:
        """The samples its first-light fit takes at its control period (the supervisor's
        ``fit_periods``; ``periods``, the kind's :meth:`first_light_periods`, a scanned
        turn's points): a scanned response's turn whole, a quadrant detector's at most
        :data:`QPD_FIT_S` of them (at least :data:`QPD_FIT_MIN_PERIODS`; ``periods`` at
        the zoo's 0.1 s, 4 at 0.2 s)."""
        if self._qpd is None or self.scan:
            return periods
        held = math.floor(QPD_FIT_S / self.period_s + 1e-9)
        return min(periods, max(QPD_FIT_MIN_PERIODS, held))

    @classmethod
    def from_config(cls, config: Config, context: TrackerContext) -> BeliefTracker:
        return cls(n_axes=context.n_axes, half_fov_deg=context.half_fov_deg,
                   response=context.response, qpd_response=context.qpd_response,
                   rate_limit_deg=context.rate_limit_deg,
                   scan_reach_deg=context.scan_reach_deg,
                   encoder_step_deg=context.encoder_step_deg,
                   grid_points=config.grid_points,
                   r=0.0 if config.r_diag is None else float(config.r_diag[0]),
                   link_margin_db=context.link_margin_db, hold_still=config.hold_still,
                   period_s=context.period_s)

    @property
    def can_hold_still(self) -> bool:
        """Whether the gimbal can be held as a still gimbal (:meth:`_hold_still`): a scanned
        response with no edge within the stage's reach (a bare photodiode's cosine). A lens's
        circle rides its edge, where a turn's crossings carry the bearing whatever the fading,
        and a quadrant detector has no circle to stop (its differences are the bearing)."""
        return self.scan and not self.rides_edge

    def __init__(self, *, n_axes: int = 2, half_fov_deg: float = 3.0,
                 response: Callable[[float], float] | None = None,
                 qpd_response: Callable[[float], float] | None = None,
                 rate_limit_deg: float = 27.5, scan_reach_deg: float = 20.0,
                 encoder_step_deg: float = 0.0, grid_points: int = 31, r: float = 0.0,
                 scan: bool | None = None, learn: bool = True, gain_v: float | None = None,
                 white_variance: float = WHITE_PRIOR,
                 bearing_walk_deg: float | None = None, rate_walk_deg: float | None = None,
                 rate_prior_deg: float | None = None, outlier: float = OUTLIER,
                 kernel: str = "c", link_margin_db: float | None = None,
                 hold_still: bool = False, period_s: float = 0.1) -> None:
        if n_axes not in (1, 2):
            raise ValueError(f"n_axes must be 1 or 2, got {n_axes}")
        if kernel not in (belief_native.COMPILED, "numpy"):
            raise ValueError(f"kernel must be 'c' or 'numpy', got {kernel!r}")
        self.kernel = kernel
        self._native = belief_native.functions() if kernel == belief_native.COMPILED else None
        _normal()  # resolved with the kind, not in the period of its first dark sample
        self._sums = np.zeros(5)
        # belief.c's update writes its sums, each node's log g and the quadrant terms here.
        self._update_out = np.zeros(9)
        self.n_axes = n_axes
        self.hf = float(half_fov_deg)
        response = response or (lambda t: math.cos(math.radians(t)))
        self.rate_limit_deg = float(rate_limit_deg)
        self.r = float(r)
        self.learn = bool(learn)
        self.outlier = float(outlier)
        #: Whether the gimbal may be held as a still gimbal (:meth:`_hold_still`; the
        #: ``hold_still`` key, on by default; a bare photodiode's only: docs/trackers.md).
        self.may_hold_still = bool(hold_still)
        #: The control period (s): the dark follow's decay of the rate (:meth:`dark_follow`).
        self.period_s = float(period_s)
        #: Whether the supervisor has turned the gimbal off the axis it started on, or found
        #: the light off it, in this run (:meth:`left_still_axis`): a gimbal held still is no
        #: still gimbal then.
        self.left_start = False
        #: How far the gimbal has turned from the axis it started on over the periods
        #: tracked (deg per axis, the sum of the rates read: :meth:`_hold_still`).
        self.travel_deg = [0.0] * n_axes
        self.n_points = int(grid_points) if n_axes == 2 else 2 * int(grid_points) - 1
        self._log_g_nodes = np.zeros((self.n_points,) * n_axes)
        # belief.c's update writes each node's standardised predictive residual here.
        self._z_nodes = np.zeros((self.n_points,) * n_axes)
        # ... and each node's widening of its likelihood (scratch).
        self._widen_nodes = np.zeros((self.n_points,) * n_axes)
        # The weights' own arrays (:meth:`_spare`): the diffusion's and the update's results
        # are written into whichever is not W, the diffusion's intermediate into the third.
        self._weights_pool = [np.zeros((self.n_points,) * n_axes) for _ in range(3)]
        self._lq = np.zeros(n_axes * self.n_points)
        self._u = np.linspace(-1.0, 1.0, self.n_points)
        self._ones = np.ones(self.n_points)
        index = np.arange(self.n_points)
        self._distance = np.abs(index[:, None] - index[None, :])
        self._distance_d2 = index.astype(float) ** 2
        reach = 2.0 * (MAX_SPAN_FOVS + 1.0) * self.hf + 2.0 * scan_reach_deg + 10.0
        table = ResponseTable(response, reach, points=RESPONSE_TABLE_POINTS)
        self._per_theta = (RESPONSE_TABLE_POINTS - 1) / reach
        self._log_g = np.log(np.maximum(table.values, math.exp(LOG_RESPONSE_FLOOR)))
        # The steepest slopes of log g (where g >= 0.05) and of the quadrant difference
        # (per deg): a node stands for its cell, so each likelihood is widened by its
        # response's change across the cell (:meth:`_widen_table`, at most the steepest
        # slope's; the quadrant's by (slope cell)^2 / 12).
        slope = np.abs(np.diff(self._log_g)) * self._per_theta
        # The in-view radius: the first angle where the response falls under
        # IN_VIEW_RESPONSE (the table's reach if it never does).
        out = np.nonzero(table.values < IN_VIEW_RESPONSE)[0]
        self.in_view_deg = float(table.theta[out[0]]) if out.size else float(reach)
        self.link_margin_db = None if link_margin_db is None else float(link_margin_db)
        # How far the circle's far point may put the believed bearing (_pulled_in): the
        # angle whose pointing loss spends the link's margin.
        self.margin_deg = self._margin_deg(table)
        # The response's running minimum over the table's angles, negated (non-decreasing):
        # the first angle where the response falls under a level, by one bisection
        # (:meth:`_spent_at_deg`), the same comparison as :meth:`_margin_deg`'s.
        self._falls = -np.minimum.accumulate(table.values)
        self._theta = table.theta
        #: The data link's margin read from the receiver's own level (:meth:`_take_margin`,
        #: :meth:`present_margin_db`): the first whole window's mean log level (the level at
        #: the margin told; the window, ``_margin_window``, is kept where the circle has no
        #: edge to ride and the margin is told, the only circle it bounds), and the margin
        #: at the last whole window (dB).
        self.margin_level: float | None = None
        self._present_db = self.link_margin_db
        #: The present margin's reading error (dB, :meth:`margin_error_db`): 0 for the margin
        #: told, then :data:`MARGIN_ERROR_STDS` standard errors of the windows' difference;
        #: the first whole window's variance of its mean (log V squared).
        self._present_err_db = 0.0
        self._margin_level_var = 0.0
        #: Whether the supervisor refused the controllers' last move (:meth:`move_decided`).
        self.move_refused = False
        self._view_tables: dict = {}
        self._turn_signal = None  # (the amplitude it was taken at, turn_signal())
        self._view_out = np.zeros(2)
        self._lg_slope = float(np.max(slope[table.values[1:] >= 0.05], initial=0.0))
        self._widen_tables: dict = {}
        self._qpd = None
        self._q_slope = 0.0
        if qpd_response is not None:
            self._qpd = ResponseTable(lambda t: abs(qpd_response(math.radians(t))), reach)
            self._q_slope = float(np.max(np.abs(np.diff(self._qpd.values))
                                         / np.diff(self._qpd.theta)))
        self.scan = (qpd_response is None) if scan is None else bool(scan)
        edge = edge_radius_deg(response, self.hf, scan_reach_deg)
        self.a_min_deg = max(0.3 * min(1.0, self.hf / 3.0), edge)
        self.a_max_deg = max(self.a_min_deg, min(10.0, 0.5 * self.hf))
        # Whether the scan's circle rides an edge: the response falls to EDGE_RESPONSE within
        # the stage's reach (a lens). Where the circle has none to ride (a bare photodiode's
        # cosine), the gain's walk is floored at NO_EDGE_GAIN_WALK and the circle is pulled
        # in where the posterior puts the field stop within its reach (:meth:`scan_deg`);
        # without a circle (a quadrant detector) neither: the walk keeps GAIN_WALK's floor.
        # A field stop within the reach (a bare photodiode of fov_deg under 40 deg: its
        # cosine above EDGE_RESPONSE up to the stop, nothing beyond) is a cliff with no slope
        # between: no edge to ride (:func:`falls_off_stop`). Riding it, the circle sat at
        # 0.9 of the half field of view and crossed the stop wherever the posterior was
        # 1.5 deg off (docs/zoo.md, "The trackers on links the zoo does not draw").
        self.rides_edge = (self.scan and response(scan_reach_deg) <= EDGE_RESPONSE
                           and not falls_off_stop(response, scan_reach_deg))
        # A lens or a quadrant detector never holds (the key's default, true, included): no
        # lock_state 5 to mark (sim/end.py).
        self.may_hold_still = self.may_hold_still and self.can_hold_still
        #: Whether a dark sample waits for the next lit one of its scan cycle before the
        #: grid takes it (:meth:`_defer_dark`): a response with no edge within the stage's
        #: reach (a bare photodiode's cosine).
        self.defers_darks = self.can_hold_still
        self._margin_window: list[float] | None = (
            [] if self.link_margin_db is not None and self.scan and not self.rides_edge
            else None)
        self._gain_walk = (GAIN_WALK if self.rides_edge or not self.scan
                           else NO_EDGE_GAIN_WALK)
        # Where the circle has no edge to ride, a first-light fit reads the bearing from the
        # turn's modulation of V alone, a few % that fading writes as well: a fit the
        # response cannot explain is refused and the turn taken again, the gimbal held
        # (``supervisor.FIT_MISFIT_P``). A lens's fit reads where its turn crosses the edge.
        self.refits_unexplained_light = self.scan and not self.rides_edge
        #: The rates (half fields of view per period, either side of 0) the supervisor's
        #: first-light fit tries for a moving transmitter (``supervisor.fit_moving_light``,
        #: ``MOVING_FIT_P``) where the response has an edge the turn crosses or quadrant
        #: differences (a lens, a quadrant detector); 0 on a bare photodiode's cosine (its
        #: fit reads a few % of modulation, which a rate would only fit the fading with).
        self.fit_rate_span_fovs = (FIT_RATE_SPAN_FOVS if self.rides_edge or self._qpd is not
                                   None else 0.0)
        self._fading_constants = ((FADING_LAG, 1.0 / FADING_WINDOW, self._gain_walk)
                                  + _FADING_CONSTANTS[3:])
        # A response flat over the circle's inside (a focused lens's top, to within
        # FLAT_TOP_RESPONSE out to FLAT_TOP_SHARE of the smallest radius) says nothing of
        # where on it the transmitter is: there the circle is aimed at the posterior
        # (:meth:`scan_deg`).
        inside = self._log_g[: int(FLAT_TOP_SHARE * self.a_min_deg * self._per_theta) + 1]
        self.aims = bool(self.scan and inside.min() >= math.log(FLAT_TOP_RESPONSE))
        self.scan_reach_deg = float(scan_reach_deg)
        # _finish's constants for the compiled one (deg): the spans' limits, ZOOM_SIGMAS,
        # the confidence's corners, whether the scan circles and its radius's limits.
        self._finish_constants = (MIN_SPAN_FOVS * self.hf, MAX_SPAN_FOVS * self.hf,
                                  ZOOM_SIGMAS, SHARP_FOVS * self.hf, FLAT_FOVS * self.hf,
                                  float(self.scan), self.a_min_deg, self.a_max_deg)
        walk = BEARING_WALK_FOVS * self.hf if bearing_walk_deg is None else bearing_walk_deg
        self._walk_var = walk * walk
        self._encoder_var = (encoder_rate_variance(encoder_step_deg) if encoder_step_deg
                             else 0.0)
        self._q_omega0 = (RATE_WALK_FOVS * self.hf if rate_walk_deg is None
                          else rate_walk_deg) ** 2
        self.adapt_process = True
        self._set_process_scale(1.0)
        self.rate_prior_deg = (RATE_PRIOR_FOVS * self.hf if rate_prior_deg is None
                               else float(rate_prior_deg))
        self._gain_prior = gain_v
        self._white_prior = float(white_variance)
        self.reset()

    # ---- state -------------------------------------------------------------------------
    def reset(self) -> None:
        """A prior flat over the grid's widest span around the gimbal's axis; the gain from
        the first sample with signal."""
        n = self.n_axes
        self._log_gain = None
        self._dark_log_gain = None  # the level the light left, through a dark run (_go_dark)
        self.G = [0.0] * n
        self._g_next = [0.0] * n
        # The periods in a row the gimbal has been at rest, and whether it is held as a still
        # gimbal (:attr:`held_still`).
        self._rest_periods, self.held_still = 0, False
        #: Periods left in which every move is refused after a hold let go
        #: (:data:`HOLD_SETTLE_PERIODS`).
        self.settling = 0
        self._forget_hold()
        self._lay_grid([0.0] * n, [MAX_SPAN_FOVS * self.hf] * n)
        self.W = np.full((self.n_points,) * n, 1.0 / self.n_points ** n)
        self._moments()
        self.rates = [RateFilter(0.0, self.var[a], self.rate_prior_deg ** 2,
                                 self.q_omega) for a in range(n)]
        self._gain_unknown = self._gain_prior is None
        self.process_scale = 1.0
        if self._level != 0:
            self._set_process_scale(1.0)
            self._kernel_cache = {}
            self._build_diffusion()
        self.L = np.full(self.W.shape, 0.0 if self._gain_prior is None
                         else math.log(self._gain_prior))
        self.P_L = START_GAIN_VARIANCE
        self.walk_L = self._gain_walk
        self.white = self._white_prior
        self._d1 = FADING_LAG * self._gain_walk + 2.0 * self.white
        # D_m's prior and the weight it still has in the running mean ((1 - alpha)^n after
        # n differences): level_variance takes the prior out.
        self._d1_prior, self._d1_prior_weight = self._d1, 1.0
        self._forget_darks()
        self._dm = 2 * FADING_LAG * self._gain_walk + 2.0 * self.white
        self._residuals: list[float] = []
        # The last FADING_WINDOW squared differences over one turn, the same in order, and
        # over two turns, in order (the clip's windows).
        self._squares: tuple[list[float], ...] = ([], [], [], [])
        self.scan_fading = 0.5 * self._d1 if self.learn else 0.0
        self.amplitude_deg = self.a_max_deg if self.scan else 0.0
        self.nis = math.nan
        self.confidence = 0.0
        self.view_gain = 0.0
        self.sure_in_view = False
        self.view_hold = 1.0
        self._x = None

    def _lay_grid(self, centre, half_span) -> None:
        """A grid of N points per axis centred on ``centre`` spanning +-``half_span`` (deg);
        the diffusion kernel for it: the bearing's walk over the fewest periods whose
        variance reaches a quarter of a grid step (applied every that many periods)."""
        self.centre = [float(c) for c in centre]
        self.half_span = [float(h) for h in half_span]
        self.cell = [2.0 * h / (self.n_points - 1) for h in self.half_span]
        # The likelihoods' widening by the response's change across a cell (_widen_table,
        # _qpd_variance): constant while the grid is.
        self._cell_var = [c ** 2 / 12.0 for c in self.cell]
        cell2 = max(self.cell) ** 2 / 12.0
        self._widen = self._widen_table(max(self.cell))
        self._cell_qpd_var = self._q_slope ** 2 * cell2
        self._hu = [h * self._u for h in self.half_span]
        self._update_fixed = None  # the compiled update's fixed arguments, made when asked
        # [b - centre, (b - centre)^2] per node (the numpy reference's moments; made when
        # first asked for).
        self._hu_hu2 = None
        self._kernel_cache: dict = {}
        self._build_diffusion()

    def _widen_table(self, cell: float) -> np.ndarray:
        """Per entry of the response table, the widening of a node's likelihood there: the
        change of log g across a grid cell of width ``cell`` (deg) centred on the entry's
        angle, squared over 12 (the variance of a linear change across a uniform cell), at
        most the steepest slope's where g >= 0.05 (``_lg_slope``). Kept per half cell in
        table entries."""
        h = max(1, round(0.5 * cell * self._per_theta))
        table = self._widen_tables.get(h)
        if table is None:
            cap = self._lg_slope * (2 * h / self._per_theta)
            lg = self._log_g
            if self._native is not None:  # the numpy below, in belief.c
                table = np.empty(lg.size)
                self._native[20](lg, h, cap * cap / 12.0, table)
            else:
                j = np.arange(lg.size)
                change = lg[np.minimum(j + h, lg.size - 1)] - lg[np.abs(j - h)]
                table = change * change * (1.0 / 12.0)
                np.minimum(table, cap * cap / 12.0, out=table)
            self._widen_tables[h] = table
        return table

    def _set_process_scale(self, scale: float, level: int = 0) -> None:
        """The motion's noise at ``scale`` (PROCESS_REBUILD ** ``level``) times the prior's
        (the bearing's walk, the rate's walk; the encoder's part stays)."""
        self.process_scale = float(scale)
        self._level = level
        self.q_bearing = scale * self._walk_var + self._encoder_var
        self.q_omega = scale * self._q_omega0
        for f in getattr(self, "rates", ()):
            f.q_omega = self.q_omega

    def _build_diffusion(self) -> None:
        """The diffusion kernels for the grid and :attr:`q_bearing` (kept per level of the
        process noise's scale until the grid is laid again)."""
        cached = self._kernel_cache.get(self._level)
        if cached is not None:
            self._diffuse_every, self._kernels = cached
            self._pending = 0
            return
        step = min(self.cell)
        self._diffuse_every = max(1, math.ceil(0.25 * step * step / self.q_bearing))
        var = self._diffuse_every * self.q_bearing
        # Per axis K with K[i, j] the share of node j's weight that node i gets; the tilt
        # axis's kernel is kept transposed (the weights are W[pan, tilt]: K_p W K_t^T).
        self._kernels = [self._diffusion(var / (c * c)) for c in self.cell]
        if len(self._kernels) == 2:
            self._kernels[1] = np.ascontiguousarray(self._kernels[1].T)
        self._kernel_cache[self._level] = (self._diffuse_every, self._kernels)
        self._pending = 0

    def _diffusion(self, cells2_variance: float) -> np.ndarray:
        """:func:`_diffusion_matrix` on this grid, its gather and sums in belief.c (the same
        bits) with the compiled kernel."""
        if self._native is None:
            return _diffusion_matrix(self._distance_d2, self._distance, cells2_variance)
        k = np.empty((self.n_points, self.n_points))
        self._native[6](np.exp(self._distance_d2 * (-0.5 / cells2_variance)), k)
        return k

    def _interpolation(self, new: np.ndarray, old: np.ndarray) -> np.ndarray:
        """:func:`_interpolation_matrix`, in belief.c (the same bits) with the compiled
        kernel."""
        if self._native is None:
            return _interpolation_matrix(new, old)
        m = np.empty((new.size, old.size))
        self._native[5](new, old.size, float(old[0]), float(old[1]), m)
        return m

    def _learn_process(self, nis: float) -> None:
        """The process noise's scale from this period's normalised innovation squared
        (:meth:`_predictive_nis`, with a quadrant detector :meth:`_difference_nis`; the module's
        PROCESS_* constants); the walks follow it in steps of a factor PROCESS_REBUILD (its
        nearest power), applied between diffusions."""
        if not (self.adapt_process and self.learn and math.isfinite(nis)):
            return
        if self._native is not None:  # _scale_python, compiled (the same bits)
            self.process_scale, level = self._native[16](self.process_scale, nis,
                                                         _PROCESS_CONSTANTS)
        else:
            self.process_scale, level = self._scale_python(nis)
        if self._pending == 0 and level != self._level:
            kept = self.process_scale
            self._set_process_scale(PROCESS_REBUILD ** level, level)
            self.process_scale = kept
            self._build_diffusion()

    def _scale_python(self, nis: float) -> tuple[float, int]:
        """:meth:`_learn_process`'s new scale and its level, in Python (the reference of the
        compiled one)."""
        scale = self.process_scale * math.exp(PROCESS_GAIN * (min(nis, PROCESS_NIS_CAP)
                                                              - 1.0))
        scale = min(PROCESS_SCALE_MAX, max(1.0, scale))
        return scale, round(math.log(scale) / math.log(PROCESS_REBUILD))

    def nodes(self, axis: int) -> np.ndarray:
        """The grid's bearings b on ``axis`` (deg)."""
        return self.centre[axis] + self._hu[axis]

    def _moment_sums(self, log_g=None) -> list[float]:
        """Per axis, the marginal's sums of (b - centre) and (b - centre)^2 (deg, deg^2),
        then the mean of ``log_g`` over the weights (0 without it)."""
        w = self.W
        if self._native is not None:
            hu = self._hu
            self._native[1](self.n_axes, self.n_points, w, hu[0], hu[-1], log_g is not None,
                            w if log_g is None else log_g, self._sums)
            return self._sums.tolist()
        marginals = [w] if self.n_axes == 1 else [w @ self._ones, self._ones @ w]
        if self._hu_hu2 is None:  # one product gives a marginal's moments
            self._hu_hu2 = [np.stack([x, x * x], axis=1) for x in self._hu]
        sums = [0.0] * 5
        for a, m_a in enumerate(marginals):
            sums[2 * a:2 * a + 2] = (m_a @ self._hu_hu2[a]).tolist()
        if log_g is not None:
            sums[4] = float(np.vdot(w, log_g))
        return sums

    def _moments(self, sums=None) -> None:
        """The posterior mean and variance of b per axis (deg, deg^2), from
        :meth:`_moment_sums` (``sums``, or made here); the variance includes the walk not yet
        diffused into the grid and the grid's own step."""
        sums = self._moment_sums() if sums is None else sums
        pending = self._pending * self.q_bearing
        centre, cell_var = self.centre, self._cell_var
        mean, var = [], []
        for a in range(self.n_axes):
            m, m2 = sums[2 * a], sums[2 * a + 1]
            mean.append(centre[a] + m)
            var.append(max(m2 - m * m, 0.0) + cell_var[a] + pending)
        self.mean, self.var = mean, var

    @property
    def std_deg(self) -> np.ndarray:
        """The posterior std of b (= of phi) per axis (deg)."""
        return np.sqrt(self.var)

    @property
    def phi_mean_deg(self) -> np.ndarray:
        return np.array([self.G[a] - self.mean[a] for a in range(self.n_axes)])

    @property
    def gain_v(self) -> float:
        """The aligned signal A (V): exp of the posterior mean of L."""
        return math.exp(self.log_gain)

    @property
    def W(self) -> np.ndarray:  # noqa: N802 - the weights' usual name
        """The grid's weights (sum 1), indexed [pan, tilt]."""
        return self._w

    @W.setter
    def W(self, value: np.ndarray) -> None:  # noqa: N802
        self._w, self._log_gain = value, None

    @property
    def L(self) -> np.ndarray:  # noqa: N802
        """log A per grid node: the gain given the transmitter there."""
        return self._l

    @L.setter
    def L(self, value: np.ndarray) -> None:  # noqa: N802
        self._l, self._log_gain, self._update_fixed = value, None, None

    @property
    def log_gain(self) -> float:
        """The posterior mean of L (kept from the last change of W or L)."""
        if self._log_gain is None:
            self._log_gain = float(np.vdot(self.W, self.L))
        return self._log_gain

    # ---- the interface the loop uses --------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        """[x1, phi, phidot, omega] (one axis) or [x1, phi_p, phidot_p, phi_t, phidot_t,
        omega_p, omega_t], phi and omega scaled by the confidence (a new array; made once a
        period)."""
        if self._x is None:
            self._x = self._export()
        return self._x.copy()

    def x1_hat(self) -> float:
        """:attr:`x`'s first entry, x1 (V), as a float, without copying x (what sim/end.py
        reads for the detector's noise at the estimated signal each period)."""
        if self._x is None:
            self._x = self._export()
        return self._x.item(0)

    def _export(self) -> np.ndarray:
        """:attr:`x`'s numbers (:meth:`_export_python`, compiled with the kernel: the same
        bits)."""
        if self._native is None:
            return self._export_python()
        log_gain = self._exported_log_gain()
        # Written into a new array (no list for np.array to read back: the same floats).
        return self._native[15](self.confidence, log_gain, self.G, self.mean, self._g_next,
                                self.rates, np.empty(3 * self.n_axes + 1))

    def _exported_log_gain(self) -> float:
        """The level :attr:`x` exports (its log): the one the light left through a dark run
        (:meth:`_go_dark`), else the period's, else the posterior's mean."""
        log_gain = self._dark_log_gain
        if log_gain is None:
            log_gain = self._log_gain
        return self.log_gain if log_gain is None else log_gain

    def _export_python(self) -> np.ndarray:
        c = self.confidence
        g, mean, g_next = self.G, self.mean, self._g_next
        log_gain = self._exported_log_gain()
        if self.n_axes == 1:
            omega = c * self.rates[0].omega
            return np.array([math.exp(log_gain), c * (g[0] - mean[0]), g_next[0] - omega,
                             omega])
        o0, o1 = c * self.rates[0].omega, c * self.rates[1].omega
        return np.array([math.exp(log_gain), c * (g[0] - mean[0]), g_next[0] - o0,
                         c * (g[1] - mean[1]), g_next[1] - o1, o0, o1])

    def axis_view(self, x: np.ndarray, axis: int = 0) -> np.ndarray:
        if self.n_axes == 1:
            return x
        if type(x) is np.ndarray:
            return x[_AXIS_VIEW[axis]]
        return np.array([x[0], x[1 + 2 * axis], x[2 + 2 * axis], x[5 + axis]])

    def axis_floats(self, x, axis: int = 0):
        """:meth:`axis_view`'s numbers as floats (a tuple, or for one axis the list of x),
        from ``x`` (an array, or a list of floats such as ``x.tolist()``): what the
        supervisor hands the controllers and its divergence check each period."""
        v = x.tolist() if type(x) is np.ndarray else x
        if self.n_axes == 1:
            return v
        return _AXIS_ITEMS[axis](v)

    def controller_indices(self) -> tuple[int, ...]:
        return (1, 2)

    def axis_model(self) -> tuple[np.ndarray, np.ndarray]:
        return axis_model(1, 1.0)

    def phi_std_deg(self) -> np.ndarray:
        return self.std_deg

    def scan_deg(self, k: int) -> tuple[float, float]:
        """(psi_pan, psi_tilt) at tick k on the circle of the current radius, about the
        gimbal's axis, or where the response is flat over the circle's inside (:attr:`aims`)
        about where the posterior puts the transmitter at the next sample, -c (G + g - b -
        omega) per axis (c the confidence, g the gimbal's rate over the coming period, b
        the mean bearing, omega its rate), its offset at most the in-view radius (a circle
        aimed farther would look where the axis itself cannot see) and the stage's reach
        less the radius. On a flat top the samples learn of the transmitter only where the circle
        crosses the cliff, so a circle about the axis goes dark wherever the gimbal lags
        the posterior by more than the in-view radius less the circle's; the stage, not
        the gimbal, then keeps the probe where the posterior says the light is."""
        a = self.amplitude_deg
        if not a:
            return 0.0, 0.0
        w = 2.0 * math.pi * k / POINTS_PER_CIRCLE
        pan, tilt = a * math.cos(w), (0.0 if self.n_axes == 1 else a * math.sin(w))
        if not self.rides_edge:
            return self._pulled_in(pan, tilt)
        c = self.confidence
        if not (self.aims and c > 0.0):
            return pan, tilt
        aim = [-c * (self.G[i] + self._g_next[i] - self.mean[i] - self.rates[i].omega)
               for i in range(self.n_axes)]
        room = max(min(self.scan_reach_deg - a, self.in_view_deg), 0.0)
        size = math.hypot(*aim)
        if size > room:
            aim = [v * room / size for v in aim]
        return pan + aim[0], tilt + (aim[1] if self.n_axes == 2 else 0.0)

    def _pulled_in(self, pan: float, tilt: float) -> tuple[float, float]:
        """The circle's point (``pan``, ``tilt``, deg) pulled in towards the gimbal's axis
        as little as keeps the detector within rho = min(R - k s, M) of where the posterior
        puts the transmitter at the next sample (R the in-view radius, s the widest axis's
        posterior std, k :meth:`far_side_sigmas`, inflated where the fading leaves the
        posterior overconfident; M :attr:`margin_deg`, the angle whose pointing loss spends
        the link's margin, for the believed bearing itself; the believed pointing error e =
        G + g - b - omega per axis, uncapped by the confidence): psi = t (pan, tilt) with t
        the largest in [0, 1] with |e + t psi| <= rho (0 where none is). The far point then
        leaves the view only where the transmitter is more than k s off the posterior's
        mean. Where a turn cannot carry the bearing against the fading or the fading is not
        yet measured (:data:`PULL_IN_TURN_SNR`), the point at most :data:`FIT_RADIUS_FOVS`
        half fields of view off the axis (:attr:`margin_deg` is never less), and while the
        moves are refused at most :meth:`_small_margin_cap_deg`, its direction kept: the
        detector then sees a transmitter within R - that radius of the axis, whatever the
        posterior says (fresh18's s03, a transmitter 20.33 deg off a 30.01 deg radius, is
        not: docs/trackers.md); on the axis while the gimbal is held as a
        still gimbal (:attr:`held_still`)."""
        if self.held_still:
            return 0.0, 0.0
        snr = self.turn_snr()
        if snr < PULL_IN_TURN_SNR or not self._turn_fading()[1]:
            a = math.hypot(pan, tilt)
            cap = min(FIT_RADIUS_FOVS * self.hf, self._small_margin_cap_deg())
            return (pan, tilt) if a <= cap else (pan * cap / a, tilt * cap / a)
        n = self.n_axes
        e0 = self.G[0] + self._g_next[0] - self.mean[0] - self.rates[0].omega
        e1 = (self.G[1] + self._g_next[1] - self.mean[1] - self.rates[1].omega if n == 2
              else 0.0)
        spread = self.far_side_sigmas(snr) * math.sqrt(max(self.var))
        rho = min(self.in_view_deg - spread, self._spend_deg(spread))
        if rho > 0.0 and (e0 + pan) ** 2 + (e1 + tilt) ** 2 <= rho * rho:
            return pan, tilt
        a2 = pan * pan + tilt * tilt
        ue = pan * e0 + tilt * e1
        disc = ue * ue - a2 * (e0 * e0 + e1 * e1 - rho * rho)
        if rho <= 0.0 or disc < 0.0 or a2 == 0.0:
            return 0.0, 0.0
        t = min(1.0, max(0.0, (math.sqrt(disc) - ue) / a2))
        return t * pan, t * tilt

    def _hold_still(self) -> None:
        """Whether the gimbal is held as a still gimbal from the coming period
        (:attr:`held_still`, :data:`HELD_STILL_PERIODS`), after each period's update: where
        the response has no edge within the stage's reach, set once the gimbal has been at
        rest a whole turn under a fading that swamps the turn (:meth:`turn_snr` under
        :data:`PULL_IN_TURN_SNR`, measured) and whose white part alone does
        (:meth:`white_turn_snr` under :data:`FADING_INFLATION_TURN_SNR`), on
        :data:`HOLD_LEVEL_PERIODS` lit samples in a row, and only where the gimbal is within
        :data:`HOLD_TRAVEL_FOVS` of the axis it started on (:attr:`travel_deg`, and the
        supervisor has not turned it: :attr:`left_start`); cleared when the gimbal turns, or
        the turn's signal over D_m rises to :data:`HOLD_RELEASE_TURN_SNR` or the fading is
        not measured; and cleared, not to be set again until the gimbal has moved, where the
        level has fallen under the hold's reference for :data:`HOLD_FALL_PERIODS` (the
        transmitter moves away, and a gimbal held still loses it); a hold let go other than
        by the gimbal's turn refuses every move for :data:`HOLD_SETTLE_PERIODS` more
        (:attr:`settling`, :meth:`supports_move`). Under such a fading the
        circle's samples carry no bearing a move can be made on (the supervisor's light test
        holds them), only its far point's crossings of the stop: each a period out of view
        where a still gimbal is in view (docs/trackers.md)."""
        if not self.may_hold_still:  # the key off, or a response that cannot be held on
            return
        # the periods in a row the gimbal has rested (no rate over the period just advanced)
        self._rest_periods = 0 if any(self._g_next) else self._rest_periods + 1
        if self._rest_periods == 0:
            self._moving = False
        if self.settling:
            self.settling -= 1
        release = HOLD_RELEASE_TURN_SNR if self.held_still else PULL_IN_TURN_SNR
        if self._rest_periods == 0 or not self._turn_fading()[1] or \
                self.turn_snr() >= release:
            if self.held_still and self._rest_periods:
                self.settling = HOLD_SETTLE_PERIODS
            self.held_still = False
        elif self.held_still:
            if self._level_fell():
                self.held_still, self._moving = False, True
                self.settling = HOLD_SETTLE_PERIODS
        elif self._rest_periods >= HELD_STILL_PERIODS and not self._moving and \
                not self.left_start and len(self._levels) == HOLD_LEVEL_PERIODS and \
                max(map(abs, self.travel_deg)) <= HOLD_TRAVEL_FOVS * self.hf:
            self.held_still = self.white_turn_snr() < FADING_INFLATION_TURN_SNR
            if self.held_still:
                self._hold_level = (math.fsum(self._levels) / HOLD_LEVEL_PERIODS
                                    - HOLD_LEVEL_SIGMAS * math.sqrt(max(self._dm, 0.0)))
                self._fallen = 0
                self._rates_to_prior()

    def _rates_to_prior(self) -> None:
        """A hold made: each rate filter's rate back to its prior (0, std
        :attr:`rate_prior_deg`, uncorrelated with the bearing). The hold is made where a
        turn's samples cannot carry the bearing against the fading (:meth:`_hold_still`), and
        the rate the filters took from the turns before it is the fading's (zoo seed 2026's
        160: 0.32 deg a period at the hold's start against the truth's 0.01); carried
        through a hold it runs the held posterior's mean off by the rate times the hold's
        length (docs/history/trackers.md, "The held posterior")."""
        var = self.rate_prior_deg ** 2
        for f in self.rates:
            f.omega, f.cov, f.var_omega = 0.0, 0.0, var

    def _held_prior(self) -> tuple:
        """The prior :meth:`_blind` puts back after a held period's update: the weights and
        each rate filter's state."""
        return self._w, [(f.b, f.omega, f.var_b, f.cov, f.var_omega) for f in self.rates]

    def _blind(self, held: tuple) -> None:
        """A held period's lit sample read as one that carries no bearing (:meth:`step`):
        the bearing's posterior is the motion model's prediction (``held``, from
        :meth:`_held_prior`: the weights after the period's diffusion, their moments taken as
        :meth:`coast` takes them, the rate filters after their predict), the rates not learnt
        from it and the process noise not either (its surprise is the fading's); the gain L
        per node and the fading keep what the sample taught them."""
        self.W = held[0]
        self._moments()  # as a coast takes them
        for f, (b, omega, var_b, cov, var_omega) in zip(self.rates, held[1], strict=True):
            f.b, f.omega, f.var_b, f.cov, f.var_omega = b, omega, var_b, cov, var_omega

    def left_still_axis(self) -> None:
        """The supervisor turns the gimbal off the axis where it was left (a search, a slew)
        or found the light off it (a fit whose first sample was dark,
        ``Supervisor._leave_still_axis``): from now on the gimbal is not held as a still
        gimbal (:attr:`left_start`). A still gimbal is the reference only where it has the
        light: a run started outside the field of view, or one that lost the light and
        searched, has the gimbal off the still gimbal's axis, and a hold there only loses a
        transmitter that walks off (docs/trackers.md)."""
        self.left_start = True
        self.held_still = False

    def _travel(self, rate_deg) -> None:
        """The gimbal's rate over the period just advanced (deg per period) into
        :attr:`travel_deg`."""
        for a in range(self.n_axes):
            self.travel_deg[a] += float(rate_deg[a])

    def _forget_hold(self) -> None:
        """No level window, no hold's reference, not moving (:meth:`_hold_still`)."""
        self._levels: list[float] = []
        self._hold_level = -math.inf
        self._fallen = 0
        self._moving = False

    def _take_level(self, v_d: float | None) -> None:
        """This period's log V into the window :meth:`_hold_still` compares (``v_d`` None: a
        dark sample, which empties it: the window is of lit samples in a row)."""
        if v_d is None:
            self._levels = []
            return
        self._levels.append(math.log(float(v_d)))
        if len(self._levels) > HOLD_LEVEL_PERIODS:
            del self._levels[0]

    def _level_fell(self) -> bool:
        """Whether the last :data:`HOLD_LEVEL_PERIODS` lit samples' mean log V has been under
        the hold's reference less :data:`HOLD_LEVEL_SIGMAS` sqrt(D_2m) (``_hold_level``) for
        :data:`HOLD_FALL_PERIODS` periods in a row (a period without a whole window of lit
        samples neither counts nor breaks the run)."""
        levels = self._levels
        if len(levels) == HOLD_LEVEL_PERIODS:
            below = math.fsum(levels) / HOLD_LEVEL_PERIODS < self._hold_level
            self._fallen = self._fallen + 1 if below else 0
        return self._fallen >= HOLD_FALL_PERIODS

    def white_turn_snr(self) -> float:
        """The :meth:`turn_signal` over the fading's white part's mean square change over
        a turn, 2 w (:meth:`_fading_python`'s split of D_m and D_2m into a walk and a white
        part): what a turn can say of the bearing against the fading its trend cannot take
        out. A gain that walks (a moving transmitter's beam, a slow fading) raises D_m and
        :meth:`turn_snr`'s denominator, not this one's. inf where the white part is 0."""
        white = 2.0 * self.white
        return self.turn_signal() / white if white > 0.0 else math.inf

    def _margin_deg(self, table: ResponseTable) -> float:
        """The off-axis angle (deg) whose pointing loss spends the link's margin
        (``TrackerContext.link_margin_db``): the first angle of the response table where
        -10 log10 g exceeds it, inf where the margin is not known, never spent within the
        table's reach or not there at all (the budget does not close aligned: the data link
        is down wherever the circle points, and a circle held in only loses the bearing: the
        paper's bare photodiode at -0.01 dB, pulled in to 10 deg, walked 1.6 -> 11.7 deg off
        a still transmitter in calm water); at least the first-light turn's radius
        (:data:`FIT_RADIUS_FOVS`): a circle pulled in further leaves samples that say
        nothing of pointing, and the posterior reads the fading's level as pointing."""
        margin = self.link_margin_db
        if margin is None or not margin > 0.0:
            return math.inf
        spent = np.nonzero(table.values < 10.0 ** (-margin / 10.0))[0]
        angle = float(table.theta[spent[0]]) if spent.size else math.inf
        return max(angle, FIT_RADIUS_FOVS * self.hf)

    def move_decided(self, made: bool) -> None:
        """The supervisor made the controllers' move (``made``) or refused it (a gated
        hold: this tracker's gate, the light's or the fading's test): :attr:`move_refused`."""
        self.move_refused = not made

    def _take_margin(self, reading, lit: bool) -> None:
        """This period's sample into the margin's window (:meth:`present_margin_db`): log V
        less the log response at the scan's offset |psi| (the level the detector would read
        on the gimbal's axis, whatever the circle spends), :data:`MARGIN_LEVEL_PERIODS` lit
        samples in a row (a dark one empties it); at each whole window its mean against
        the first whole window's (:attr:`margin_level`, the level at the margin told)."""
        window = self._margin_window
        if not lit:
            window.clear()
            return
        psi = reading.psi_deg
        off = abs(float(psi[0])) if self.n_axes == 1 else math.hypot(float(psi[0]),
                                                                     float(psi[1]))
        i = min(int(off * self._per_theta + 0.5), RESPONSE_TABLE_POINTS - 1)
        window.append(math.log(float(reading.v_d)) - float(self._log_g[i]))
        if len(window) > MARGIN_LEVEL_PERIODS:
            del window[0]
        if len(window) == MARGIN_LEVEL_PERIODS:
            level = math.fsum(window) / MARGIN_LEVEL_PERIODS
            var = math.fsum([(x - level) ** 2 for x in window]) / (
                (MARGIN_LEVEL_PERIODS - 1) * MARGIN_LEVEL_PERIODS)
            if self.margin_level is None:
                self.margin_level = level
                self._margin_level_var = var
            else:
                self._present_err_db = MARGIN_ERROR_STDS * DB_PER_NEPER * math.sqrt(
                    var + self._margin_level_var)
            self._present_db = self.link_margin_db + DB_PER_NEPER * (level - self.margin_level)

    def margin_error_db(self) -> float:
        """The reading error of :meth:`present_margin_db` (dB): 0 while the margin told stands
        (until a second whole window), then :data:`MARGIN_ERROR_STDS` standard errors of the
        difference of the present window's mean log level and the first's (each the window's
        samples' std over sqrt(:data:`MARGIN_LEVEL_PERIODS`))."""
        return self._present_err_db

    def _small_margin_cap_deg(self) -> float:
        """The circle's largest radius for the data link's sake while the supervisor refuses
        the moves the circle informs (:attr:`move_refused`: the gimbal a still gimbal whatever
        the samples say, so the circle's pointing loss buys nothing): with the margin told and
        the present margin m read positive by more than its reading error e
        (:meth:`margin_error_db`; an aligned axis keeps the link, surely), the angle that keeps
        m - e; inf otherwise (moves made, no margin told, or m within e of zero or below,
        where the rule is as it was: a circle of 0 there, on a margin told at -0.01 dB and
        read up to +0.03 dB with e 0.05 dB, walked the paper's photodiode 6.6 deg off a still
        transmitter, docs/trackers.md). Fresh18's s11 (Kekatos's range, told 0.002 dB, e 0
        for the margin told): the 10 deg first-light turn spent 0.066 dB and kept the data
        link down 73 % of the time, a still gimbal's 0 %."""
        margin = self._present_db
        if margin is None or not self.move_refused or not margin > self._present_err_db:
            return math.inf
        return min(self._kept_at_deg(margin - self._present_err_db), self.in_view_deg)

    def _kept_at_deg(self, margin_db: float) -> float:
        """The last angle of the response table before :meth:`_spent_at_deg`'s (the largest
        whose pointing loss, and every nearer angle's, is within ``margin_db``; 0 where the
        table's first already exceeds it), the table's reach where none exceeds it."""
        i = int(np.searchsorted(self._falls, -(10.0 ** (-margin_db / 10.0)), side="right"))
        return float(self._theta[i - 1]) if i > 0 else 0.0

    def present_margin_db(self) -> float | None:
        """The data link's margin on the gimbal's axis now (dB, optical): the margin told at
        the start (``link_margin_db``) plus the change of the receiver's own level, its
        samples' log V less the log response at the scan's offset over the last
        :data:`MARGIN_LEVEL_PERIODS` lit samples in a row, since the first such window
        (:meth:`_take_margin`; V is proportional to the optical power on the detector): what
        a walk's distance, the water or the axis's own pointing took since, read from the
        light and not from the posterior (whose gain, where the samples say little of the
        bearing, carries the bearing's error: fresh12's s06, the gain read 11 dB up while
        the link fell 1 dB). The margin told until a window is whole, the last whole
        window's through a loss of light; None where the margin was not told."""
        return self._present_db

    def _spent_at_deg(self, margin_db: float) -> float:
        """The first angle of the response table whose pointing loss exceeds ``margin_db``
        (the response under 10^(-margin / 10)), inf where none does."""
        i = int(np.searchsorted(self._falls, -(10.0 ** (-margin_db / 10.0)), side="right"))
        return float(self._theta[i]) if i < self._theta.size else math.inf

    def _spend_deg(self, spread_deg: float) -> float:
        """How far the circle's far point may put the believed bearing for the data link's
        sake (:meth:`_pulled_in`'s M): the probe weighed against its cost on the data link,
        ``spread_deg`` the posterior stds of the bearing the far point keeps (k s). The
        circle's samples are worth their pointing loss only while they can change what the
        gimbal does. With the margin told, against the present margin m on the gimbal's axis
        (:meth:`present_margin_db`): where m is not positive the data link is down wherever
        the circle points (inf, as :meth:`_margin_deg`); where the angle that spends m is
        beyond the in-view radius R the circle costs the data link nothing the view does not
        bound already (inf); else, while the supervisor refuses the moves the circle informs
        (:attr:`move_refused`: the gimbal is a still gimbal whatever the samples say), the
        first-light turn's radius (:data:`FIT_RADIUS_FOVS` half fields of view, the least
        circle whose samples say something of pointing: fresh12's s06, the gate refusing
        98 % of the moves, lost exactly the periods a 20 deg circle's 0.27 dB spent of a
        0.11-0.13 dB margin, docs/trackers.md), and while moves are made the angle that
        spends m less k s (the far point spends m wherever the transmitter is within k s of
        the posterior's mean, as the view's bound R - k s keeps it in view), at least that
        radius; while refused, at most :meth:`_small_margin_cap_deg` (the angle that keeps
        the margin less its reading error: fresh18's s11). Without a margin told,
        :attr:`margin_deg` (the aligned margin's angle)."""
        margin = self._present_db
        if margin is None:
            return self.margin_deg
        if not margin > 0.0:
            return math.inf
        angle = self._spent_at_deg(margin)
        if angle >= self.in_view_deg:
            return math.inf
        floor = FIT_RADIUS_FOVS * self.hf
        if self.move_refused:
            return min(floor, self._small_margin_cap_deg())
        return max(angle - spread_deg, floor)

    def far_side_sigmas(self, turn_snr: float) -> float:
        """The posterior stds of the believed bearing the circle's far point keeps inside the
        stop (:meth:`_pulled_in`): :data:`FAR_SIDE_SIGMAS`, times :data:`FADING_STD_INFLATION`
        where ``turn_snr`` is under :data:`FADING_INFLATION_TURN_SNR`."""
        if turn_snr < FADING_INFLATION_TURN_SNR:
            return FAR_SIDE_SIGMAS * FADING_STD_INFLATION
        return FAR_SIDE_SIGMAS

    def first_light_scan_deg(self, k: int, in_view: bool) -> tuple[float, float]:
        """(psi_pan, psi_tilt) at tick k of a first-light fit's turn (``supervisor.py``'s
        FIT), ``in_view`` whether the transmitter is in view of the gimbal's axis (the fit's
        first sample lit, the gimbal where it was left): :meth:`scan_deg` where the response
        has an edge within the stage's reach; else the circle, of radius
        :data:`FIT_RADIUS_FOVS` half fields of view when ``in_view``, the whole radius when
        not (a transmitter beyond the axis's view is found by the circle's far side). Nothing
        is known of the bearing yet but that the transmitter is in view; a turn of radius a
        stays in view for a transmitter within R - a of the axis (R the in-view radius)."""
        if self.rides_edge or not self.amplitude_deg:
            return self.scan_deg(k)
        a = min(self.amplitude_deg, FIT_RADIUS_FOVS * self.hf) if in_view else self.amplitude_deg
        w = 2.0 * math.pi * k / POINTS_PER_CIRCLE
        return a * math.cos(w), (0.0 if self.n_axes == 1 else a * math.sin(w))

    def start_from(self, x1: float, phi_deg, phi_std_deg: float, rate_deg=None,
                   rate_std_deg: float = 0.0) -> None:
        """The grid around a first-light fit: b = G - phi, std at least
        :data:`START_STD_FOVS` half fields of view; the gain x1 (V) to 10 %; the bearing's
        rate ``rate_deg`` per axis (deg per period) where the fit took the transmitter as
        moving (``supervisor.fit_moving_light``, :attr:`fit_rate_span_fovs`), its std
        ``rate_std_deg``, at least the rate's prior and :data:`START_RATE_STD_SHARE` of the
        rate itself, else 0 at the prior's std."""
        n = self.n_axes
        std = max(float(phi_std_deg), START_STD_FOVS * self.hf)
        b = [self.G[a] - float(phi_deg[a]) for a in range(n)]
        self._gaussian(b, [std] * n, math.log(max(float(x1), 1e-12)))
        rate_var = max(float(rate_std_deg), self.rate_prior_deg) ** 2
        if rate_deg is not None:  # a turn's mean rate, of a sway's that turns: loosely held
            rate_var = max(rate_var, max((START_RATE_STD_SHARE * abs(float(r))) ** 2
                                         for r in rate_deg))
        self.rates = [RateFilter(b[a], self.var[a], rate_var if rate_deg is not None
                                 else self.rate_prior_deg ** 2, self.q_omega)
                      for a in range(n)]
        if rate_deg is not None:
            for a, f in enumerate(self.rates):
                f.omega = float(rate_deg[a])
        self.P_L = START_GAIN_VARIANCE
        self._gain_unknown = False
        self._dark_log_gain = None
        self._residuals = []
        self._forget_darks()
        self._rest_periods, self.held_still = 0, False
        self.settling = 0
        self._forget_hold()
        self._update_confidence()

    def _gaussian(self, mean, std, log_gain: float) -> None:
        """Weights of a Gaussian (deg) on a grid zoomed to it; L = ``log_gain`` everywhere."""
        lo, hi = MIN_SPAN_FOVS * self.hf, MAX_SPAN_FOVS * self.hf
        self._lay_grid(mean, [min(hi, max(lo, ZOOM_SIGMAS * s)) for s in std])
        w = None
        for a in range(self.n_axes):
            e = np.exp(-0.5 * ((self.nodes(a) - mean[a]) / std[a]) ** 2)
            w = e if w is None else np.multiply.outer(w, e)
        self.W = w / w.sum()
        self.L = np.full(self.W.shape, log_gain)
        self._moments()

    def reacquire(self, reading, phi_std_deg: float) -> np.ndarray:
        """The link is back after a search: the transmitter is about on the detector's axis,
        phi = -psi, std ``phi_std_deg``."""
        n = self.n_axes
        self._gaussian([self.G[a] + float(reading.psi_deg[a]) for a in range(n)],
                       [max(phi_std_deg, 1e-6)] * n, self.log_gain)
        self._dark_log_gain = None
        self._update_confidence()
        return self.x

    def coast(self, u_prev, gimbal_rate_deg=None) -> np.ndarray:
        """No usable sample: predict only (the dark samples waiting for a lit one,
        :meth:`_defer_dark`, are dropped: the supervisor coasts through a whole dark scan
        cycle, a blockage or a loss, where they were not among lit ones)."""
        g = self._g_next if gimbal_rate_deg is None else gimbal_rate_deg
        self._forget_darks()
        self._go_dark()
        self._advance(u_prev, g)
        if self.may_hold_still:
            self._travel(g)
        self._moments()
        self._residuals = []
        self._levels = []
        self.nis = math.nan
        self._finish()
        self._hold_still()
        return self.x

    def step(self, reading, u_prev) -> np.ndarray:
        """Predict over the period that ended, then take this period's sample (a dark one
        on a response with no edge within the stage's reach kept until the next lit one,
        :meth:`_defer_dark`)."""
        waiting = self._darks
        if not reading.dark and reading.v_d > 0.0 and math.isfinite(reading.v_d):
            self._dark_log_gain = None
        else:
            self._go_dark()
        if waiting:  # the rate's shift of the grid over the period, for the darks kept
            drift = self._dark_drift
            for a in range(self.n_axes):
                drift[a] += self.rates[a].omega
        self._advance(u_prev, reading.gimbal_rate_deg)
        if self.may_hold_still:
            self._travel(reading.gimbal_rate_deg)
        lit = not reading.dark and reading.v_d > 0.0 and math.isfinite(reading.v_d)
        if self.defers_darks and not self._gain_unknown and not lit and (
                reading.dark or reading.v_d <= 0.0):
            return self._defer_dark(reading)
        if waiting and lit:
            self._take_darks()
        elif waiting:
            self._forget_darks()
        # The level's surprise is the bearing's where the level is what the bearing is read
        # from; with a quadrant detector's differences it is not (its sum is flat), and the
        # predictive NIS of the sum alone, large while the gain is learnt, would widen the
        # walks until the gate holds (the shipped quadrant link: in view 0.72 against 1.0),
        # and so did the sum's moment-matched NIS where the level ramps (a random walk across
        # the beam's edge, zoo seed 2030's 71): there the differences' NIS drives the
        # learning (_difference_nis), the differences being what the bearing is read from.
        level_only = self._qpd is None
        prior_mean, prior_var = self.mean, self.var
        # Held as a still gimbal (decided after the last period): a lit sample, taken on the
        # axis under a fading that swamps a turn, carries no bearing (_held_prior); a dark
        # one does (the transmitter may have left the view).
        held = self._held_prior() if self.held_still and lit else None
        # The level's surprise drives the learnt process noise, which a held sample's does
        # not (_blind): not computed there (nis nan).
        surprise = level_only and held is None
        if self._native is not None:
            # The update sums the predictive NIS on the prior's L (_predictive_nis's bits),
            # and the rate filters take the moments.
            mean_log_g, motion_nis = self._update_native(reading, lit, surprise)
        else:
            motion_nis = (self._predictive_nis(reading) if surprise else None)
            mean_log_g = self._update_numpy(reading, lit)
        if motion_nis is None:
            motion_nis = self._nis
        if lit:
            self._learn_fading(reading, mean_log_g)
        else:
            self._residuals = []
        if self.may_hold_still:
            self._take_level(reading.v_d if lit else None)
        if self._margin_window is not None:
            self._take_margin(reading, lit)
        if self._native is None:  # (the compiled update takes the moments itself)
            mean, var = self.mean, self.var
            for a, f in enumerate(self.rates):
                f.take_moments(prior_mean[a], prior_var[a], mean[a], var[a])
        if held is not None:
            self._blind(held)
        else:
            self._learn_process(motion_nis)
        self.nis = motion_nis
        self._finish()
        self._hold_still()
        return self.x

    def _go_dark(self) -> None:
        """A period with no light (a coast, a dark sample): the exported level x1_hat (:attr:`x`)
        stays the posterior mean of L the last lit period left, until the next lit one. A
        dark period is not evidence of the gain, but the posterior mean of L moves in it: the
        weights diffuse (and a dark sample moves them) over nodes whose L the light read,
        and L is the gain given the transmitter at the node then, high off the beam's axis (a
        level seen there needs a larger gain). Exported as it moved, x1_hat rose x 2.5
        over a 6 s blockage with the true level flat (fresh20's f08; docs/history/
        trackers.md, "The belief's level held through a blockage"). Only the export holds:
        the grid's L and the likelihood are unchanged (carrying L with the diffused weights
        instead moved the zoo: the same section)."""
        if self._dark_log_gain is None:
            self._dark_log_gain = self.log_gain

    def _forget_darks(self) -> None:
        """No dark samples kept (:meth:`_defer_dark`)."""
        self._darks: list = []
        self._dark_drift = [0.0] * self.n_axes

    def _defer_dark(self, reading) -> np.ndarray:
        """A dark sample on a response with no edge within the stage's reach (a bare
        photodiode's cosine), kept for the next lit sample: the period is predicted only,
        as a coast, its sample's level, window and margin bookkeeping a dark sample's. A dark
        sample says where the transmitter is not only among lit ones of its scan cycle
        (the supervisor's rule: ``supervisor.py`` takes a dark sample while a cycle has
        not passed since the last lit one, and coasts through a whole dark cycle, a
        blockage or a loss, where the darkness is at every point of the circle and says
        nothing of the bearing). Whether it was among lit ones is known only when the
        next lit sample comes; taken at once, a blockage's run of darks carried the
        posterior to the grid's tail beyond the field stop, sharp (its std the prior's
        thin Gaussian tail there, not evidence) and confident, and the gimbal slewed off a
        transmitter that a box had hidden for 1.5 s (docs/zoo.md, "A blockage is not a
        bearing"). Kept: the detector's direction G + psi per axis and the grid's shift by
        the rate since (:attr:`_dark_drift`), so that :meth:`_take_darks` takes it on the
        grid as it is then, where the transmitter it saw has moved with the rate."""
        self._darks.append(([self.G[a] + float(reading.psi_deg[a])
                             for a in range(self.n_axes)], list(self._dark_drift), reading))
        self._moments()
        self._residuals = []
        if self.may_hold_still:
            self._take_level(None)
        if self._margin_window is not None:
            self._take_margin(reading, False)
        self.nis = math.nan
        self._finish()
        self._hold_still()
        return self.x

    def _take_darks(self) -> None:
        """The dark samples kept (:meth:`_defer_dark`), taken in their order before this
        period's lit sample: each on the detector's direction it had, G_k + psi_k, moved by
        the grid's shift with the rate since (a node's bearing now less that shift is the
        bearing it stood for then), its surprise into the learnt process noise as a dark
        sample's taken at once (the diffusion between them and now is taken before them:
        the out-of-sequence sample's usual approximation)."""
        darks, drift = self._darks, self._dark_drift
        self._forget_darks()
        level_only = self._qpd is None
        n = self.n_axes
        for direction, drift_k, reading in darks:
            psi = tuple(direction[a] + (drift[a] - drift_k[a]) - self.G[a] for a in range(n))
            reading = reading._replace(psi_deg=psi)
            prior_mean, prior_var = self.mean, self.var
            if self._native is not None:
                _, nis = self._update_native(reading, False, level_only)
            else:
                nis = self._predictive_nis(reading) if level_only else None
                self._update_numpy(reading, False)
                for a, f in enumerate(self.rates):
                    f.take_moments(prior_mean[a], prior_var[a], self.mean[a], self.var[a])
            self._learn_process(self._nis if nis is None else nis)

    # ---- the gating -------------------------------------------------------------------
    def supports_move(self, u_deg, rate_now_deg) -> bool:
        """Whether the posterior supports the controllers' ``u_deg`` (per axis, eq. 6: the
        rate after the coming period changes by u) against a hold (u = -``rate_now_deg``,
        the rate in force over the coming period). Two periods on, the gimbal has turned by
        2 r + u or by r; the transmitter by 2 omega (the rate filters'). U, the expected
        in-view fraction of the scan's circle over the posterior (:meth:`in_view_fractions`),
        decides: the move is made if U_move >= U_hold and it gains at least
        :data:`MOVE_MARGIN` or keeps U_move >= :data:`SURE_IN_VIEW`; else the gimbal
        holds. Where the posterior is sure the transmitter stays in view the controllers act
        as they would; where the view is at stake, only a move that the posterior says gains
        more view than it risks is made. :attr:`view_gain` keeps U_move - U_hold (0 where
        both are 1): the supervisor asks the samples' own evidence for a move that gains
        less than :attr:`view_margin` (``light_evidence.py``); :attr:`sure_in_view` whether
        U_hold >= :data:`SURE_IN_VIEW` (the transmitter off the view with less probability
        than the likelihood gives a sample no bearing explains, ``outlier``): the
        supervisor holds there through a loss of light that follows soon after. While the
        gimbal is held as a still gimbal (:attr:`held_still`), and for
        :data:`HOLD_SETTLE_PERIODS` after such a hold is let go (:attr:`settling`), every move
        is refused."""
        table, table_amplitude, flat_r2 = self._in_view_table(self.amplitude_deg)
        if self._native is not None:  # _gate_positions and _fractions, one compiled call
            reach = self.in_view_deg + table_amplitude
            hu = self._hu
            fractions = self._native[13](self.G, self.centre, self.rates, rate_now_deg, u_deg,
                                         self.half_span, flat_r2, self._w, hu[0], hu[-1],
                                         table, (IN_VIEW_TABLE_POINTS - 1) / (reach * reach))
        else:
            positions = self._gate_positions(u_deg, rate_now_deg, flat_r2)
            fractions = (None if positions is None
                         else self._fractions(*positions, table, table_amplitude))
        if fractions is None:
            self.view_gain = 0.0
            self.sure_in_view = True
            self.view_hold = 1.0
            return not (self.held_still or self.settling)
        u_move, u_hold = fractions
        self.view_gain = u_move - u_hold
        self.sure_in_view = u_hold >= SURE_IN_VIEW
        self.view_hold = u_hold
        return not (self.held_still or self.settling) and self._decide(u_move, u_hold)

    def _gate_positions(self, u_deg, rate_now_deg, flat_r2: float):
        """:meth:`supports_move`'s (move, hold): per axis the gimbal's axis relative to the
        grid's centre two periods on (deg); None when every node is inside the in-view
        table's flat part (``flat_r2``) for both."""
        move, hold = [], []
        far_move = far_hold = 0.0  # the farthest grid node from each axis, squared
        for a in range(self.n_axes):
            r = float(rate_now_deg[a])
            base = self.G[a] - self.centre[a] - 2.0 * self.rates[a].omega
            m, h = base + 2.0 * r + float(u_deg[a]), base + r
            move.append(m)
            hold.append(h)
            span = self.half_span[a]
            far_move += (abs(m) + span) ** 2
            far_hold += (abs(h) + span) ** 2
        # Every node inside the flat part of f (where it is 1 exactly) for both: U_move =
        # U_hold = the weights' sum, and the move is made (the rule's decision on the sums,
        # without the pass over the nodes).
        if max(far_move, far_hold) < flat_r2:
            return None
        return move, hold

    @staticmethod
    def _decide(u_move: float, u_hold: float) -> bool:
        """:meth:`supports_move`'s rule on the two expected in-view fractions."""
        if u_move < u_hold:
            return False
        return u_move - u_hold >= MOVE_MARGIN or u_move >= SURE_IN_VIEW

    def believes_in_view(self) -> bool:
        """Whether the posterior puts the transmitter within the in-view radius of the
        gimbal's axis more likely than not: the supervisor keeps holding through a loss of
        light while it does (a gain that fades at every bearing alike, a beam turned away, a
        blockage), and searches once the coasted posterior, spread by the bearing's walk
        and carried by its rate, says the transmitter has more likely left the view."""
        base = [self.G[a] - self.centre[a] for a in range(self.n_axes)]
        return self.in_view_fractions(base, base, amplitude_deg=0.0)[0] > 0.5

    #: :meth:`sure_periods`' last quantities (b^2, q, R^2) and its n for them.
    _sure_solved: tuple[tuple[float, float, float], float] | None = None

    def sure_periods(self) -> float:
        """How long (control periods) a bearing the posterior was sure of stays credible
        through a loss of light: the n at which the motion model's own walks, unscaled (the
        bearing's b^2 and its rate's q a period), spread it by the in-view radius R at one
        standard deviation, n b^2 + q n^3 / 3 = R^2 (eq. 6's walk, the rate's integrated).
        Light lost within n periods of a sample at which the posterior was sure of the
        transmitter in view (:attr:`sure_in_view`) went at every bearing, not with the
        bearing: the supervisor holds on that bearing rather than search
        (``supervisor.py``). The rate filters' estimate is left out: while the light falls
        it is what the falling samples make of it (0.4 deg a period at a sure sample on
        docs/trackers.md's swaying quadrant link, whose bearing moves under 0.04). Solved
        once for each (b^2, q, R) it is asked with (the supervisor asks every dark period)."""
        b2, q, r2 = self._walk_var, self._q_omega0, self.in_view_deg ** 2
        solved = self._sure_solved
        if solved is not None and solved[0] == (b2, q, r2):
            return solved[1]

        def spread2(n: float) -> float:
            return n * b2 + q * n ** 3 / 3.0

        if b2 <= 0.0 and q <= 0.0:
            hi = math.inf  # no walk: a sure bearing stays
        else:
            lo, hi = 0.0, 1.0
            while spread2(hi) < r2:
                hi *= 2.0
            for _ in range(60):  # the spread grows with n: bisect for where it meets R^2
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if spread2(mid) < r2 else (lo, mid)
        self._sure_solved = ((b2, q, r2), hi)
        return hi

    def take_rate(self, rate_deg, std_deg) -> None:
        """A measurement of the bearing's rate made apart from the samples (per axis, deg a
        period, and its std: the supervisor's fitted sway, ``sway.py``): each rate filter's
        Kalman update of (b, omega) by a measurement of omega alone (H = (0, 1)), its b left
        to the grid (whose samples say where b is), omega's variance and its covariance with
        b reduced as the update does. Compiled (``belief_module.c``'s ``take_rate``: the same
        operations in the same order, the same bits) with the kernel."""
        if self._native is not None:
            self._native[26](self.rates, rate_deg, std_deg)
            return
        for a, f in enumerate(self.rates):
            r = float(std_deg[a]) ** 2
            s = f.var_omega + r
            if not s > 0.0:
                continue
            f.omega += f.var_omega / s * (float(rate_deg[a]) - f.omega)
            f.cov, f.var_omega = f.cov * r / s, f.var_omega * r / s

    def coasted_bearing(self) -> tuple[list[float], list[float], list[float]]:
        """Where the coasted posterior puts the transmitter: per axis the offset of its mean
        from the gimbal's axis (deg, b - G: the turn that points at it), the rate filters'
        bearing rate and its std (deg a period): a search after a loss of a moving
        transmitter starts there (``supervisor.py``). Asked at every lit period: written out
        per axis (no comprehension's frame), the same floats; compiled with the kernel
        (``belief_module.c``'s ``coasted``, the same operations)."""
        if self._native is not None:
            return self._native[29](self.mean, self.G, self.rates)
        mean, g, rates = self.mean, self.G, self.rates
        if self.n_axes == 1:
            f = rates[0]
            return ([mean[0] - g[0]], [f.omega], [math.sqrt(max(f.var_omega, 0.0))])
        f, h = rates
        return ([mean[0] - g[0], mean[1] - g[1]], [f.omega, h.omega],
                [math.sqrt(max(f.var_omega, 0.0)), math.sqrt(max(h.var_omega, 0.0))])

    @property
    def follows_in_dark(self) -> bool:
        """Whether the supervisor follows :meth:`dark_follow` through a loss of light: with a
        quadrant detector only (its differences read the bearing to the view's edge, and
        light lost while tracking is the beam's cone passed, docs/zoo.md); a lens's circle
        loses the light at its own view's edge too, and following the prediction there
        lost seed 2026's defocused 92 (0.638 -> 0.230 in view, its lit periods 0.866 ->
        0.340) and 132 (0.662 -> 0.612)."""
        return self._qpd is not None

    def dark_follow(self, walks: WalkHistory | None = None) -> DarkFollow:
        """Light lost while tracking (the supervisor asks at the first dark period): the
        bearing the gimbal follows in the dark, from the posterior's mean and the rate
        filters' rate at the last lit sample (``dark_follow.py``: a random walk carries the
        transmitter on past the beam's cone at about that rate), learnt from ``walks``, the
        sure bearings the supervisor kept: the rate fused with the walk filter's over them
        (:func:`dark_follow.fused_rate`), its decay their fitted tau
        (:func:`dark_follow.learnt_tau_s`; the prior's where they do not bound it)."""
        rates = fused_rate([f.omega for f in self.rates], [f.var_omega for f in self.rates],
                           walks, self.period_s)
        return DarkFollow(list(self.mean), rates, self.period_s, lambda: self.G,
                          tau_s=learnt_tau_s(walks, self.period_s))

    def search_radius_deg(self) -> float:
        """How far from the gimbal's axis a search after a loss looks (deg): the in-view
        radius beyond the coasted posterior's mean offset plus :data:`SEARCH_SIGMAS` of its
        largest std. Past it the supervisor returns the gimbal to the last bearing and holds
        (``supervisor.py``): light lost there too was the beam's, not the bearing's."""
        off = math.sqrt(sum((self.G[a] - self.mean[a]) ** 2 for a in range(self.n_axes)))
        return self.in_view_deg + off + SEARCH_SIGMAS * math.sqrt(max(self.var))

    def widen(self) -> None:
        """The samples contradict the posterior (the supervisor's light evidence against a
        move the posterior says the view needs, ``light_evidence.py``): a posterior that
        confident is wrong, and is widened to at least what a first-light fit is worth,
        :data:`START_STD_FOVS` half fields of view, about its mean."""
        floor = START_STD_FOVS * self.hf
        if min(self.var) >= floor * floor:
            return
        std = [max(math.sqrt(v), floor) for v in self.var]
        self._gaussian(list(self.mean), std, self.log_gain)
        for a, f in enumerate(self.rates):
            f.set_b(self.mean[a], self.var[a])
        self._update_confidence()

    def level_variance(self, lag_periods: int) -> float:
        """The fading's mean square change of log V over ``lag_periods`` (what the
        supervisor's test of a move against the light the last turn measured takes as the
        fading's, ``light_evidence.py``): over one turn of the scan the fading estimate's
        D_m (the white part twice and a turn of the walk, :meth:`_turn_fading`), plus the
        walk of L for each period beyond a turn. Until a turn of differences has measured
        the fading, D_m is at least that of the strongest fading the kind was measured to
        hold (:attr:`tolerates_scintillation`, log-normal: var log I = ln(1 + sigma_I^2),
        decorrelated over a turn): the prior's weak fading would let the first turns' fading
        pass for a gradient."""
        extra = max(int(lag_periods) - FADING_LAG, 0)
        d1, measured = self._turn_fading()
        if not measured:
            strong = 2.0 * math.log1p(self.tolerates_scintillation)
            if self.turn_signal() < strong:
                d1 = max(d1, strong)
        return d1 + extra * self.walk_L

    def _turn_fading(self) -> tuple[float, bool]:
        """(D_m, whether a turn of differences has measured it): the larger of the running
        mean and, once measured, the running mean with its prior taken out (the samples'
        own, (D_m - w0 D_0) / (1 - w0), w0 the prior's weight left: a fading stronger than
        the prior counts from the first turn of samples that show it, not only once the
        window has forgotten the prior)."""
        d1 = self._d1
        w0 = self._d1_prior_weight
        if w0 > FADING_MEASURED_WEIGHT:
            return d1, False
        return max(d1, (d1 - w0 * self._d1_prior) / (1.0 - w0)), True

    def turn_snr(self) -> float:
        """What a turn of the scan can say of the bearing against the fading: the
        :meth:`turn_signal` over the fading's D_m as the posterior weighs its samples
        (:meth:`_turn_fading`; ``light_evidence.py`` counts |h|^2 beyond s^2 N D_m / 2 as
        the light's): the supervisor makes a move the posterior says the view needs only
        where a few turns of it stand above that bound (``supervisor.py``)."""
        signal = self.turn_signal()
        d1 = self._turn_fading()[0]
        return signal / d1 if d1 > 0.0 else math.inf

    def turn_signal(self) -> float:
        """The most a turn of the scan can say of the bearing without fading: the largest
        |h|^2 of ``light_evidence.py``'s first harmonic of log g over one turn of the circle
        (radius a, :attr:`amplitude_deg`; h per unit of a, so h = (2 / N) sum_j log
        g(theta_j) (cos w_j, sin w_j) over its N points, the trend left out), over the
        transmitter's offsets r = 0 .. R - a from the axis where the whole circle is in view
        (R :attr:`in_view_deg`, g >= :data:`IN_VIEW_RESPONSE` at every point; g depends on
        theta alone, so the offset is taken along the pan). inf without a scan or where no
        circle fits in view (no bound)."""
        a = self.amplitude_deg
        reach = self.in_view_deg - a
        if a <= 0.0 or reach <= 0.0:
            return math.inf
        cached = self._turn_signal
        if cached is not None and abs(a - cached[0]) <= 0.01 * a:
            return cached[1]
        cos_w, sin_w, offsets = _TURN_CIRCLE
        # np.linspace(0, reach, TURN_SIGNAL_OFFSETS)'s arithmetic (i step + 0, the last the
        # stop itself), on the kept indices.
        r = offsets * (reach / (TURN_SIGNAL_OFFSETS - 1))
        r += 0.0
        r[-1] = reach
        r = r[:, None]
        if self.n_axes == 1:
            theta = np.abs(r + a * cos_w)
        else:
            theta = np.hypot(r + a * cos_w, a * sin_w)
        index = np.minimum((theta * self._per_theta + 0.5).astype(np.intp),
                           RESPONSE_TABLE_POINTS - 1)
        log_g = self._log_g[index]
        # Only the offsets where every point of the circle is in view (the last ones may
        # reach past R by the table's rounding).
        log_g = log_g[(log_g >= math.log(IN_VIEW_RESPONSE)).all(axis=1)]
        if not log_g.size:
            return math.inf
        h_pan = log_g @ cos_w * (2.0 / POINTS_PER_CIRCLE)
        h2 = h_pan * h_pan
        if self.n_axes == 2:
            h_tilt = log_g @ sin_w * (2.0 / POINTS_PER_CIRCLE)
            h2 = h2 + h_tilt * h_tilt
        signal = float(h2.max())
        self._turn_signal = (a, signal)
        return signal

    def in_view_fractions(self, base_a, base_b, amplitude_deg: float | None = None
                          ) -> tuple[float, float]:
        """The posterior's expected in-view fraction of the scan's circle (radius
        ``amplitude_deg``, None: the current one) with the gimbal's axis at ``base_a`` and
        at ``base_b`` (per axis, deg, relative to the grid's centre: a node at hu is base -
        hu off the axis)."""
        table, table_amplitude, _ = self._in_view_table(
            self.amplitude_deg if amplitude_deg is None else float(amplitude_deg))
        return self._fractions(base_a, base_b, table, table_amplitude)

    def _fractions(self, base_a, base_b, table: np.ndarray, table_amplitude_deg: float
                   ) -> tuple[float, float]:
        """:meth:`in_view_fractions` with its table (built for ``table_amplitude_deg``)."""
        reach = self.in_view_deg + table_amplitude_deg
        per2 = (IN_VIEW_TABLE_POINTS - 1) / (reach * reach)
        if self._native is not None:
            hu = self._hu
            out = self._view_out
            self._native[3](self.n_axes, self.n_points, self.W, hu[0], hu[-1], base_a[0],
                            base_a[-1], base_b[0], base_b[-1], table, per2, out)
            return float(out[0]), float(out[1])
        return (self._in_view_numpy(base_a, table, per2),
                self._in_view_numpy(base_b, table, per2))

    def _in_view_numpy(self, base, table: np.ndarray, per2: float) -> float:
        """:meth:`in_view_fractions` for one axis position, in numpy (belief.c's
        reference): the table's nearest entry in r^2."""
        off = [base[a] - self._hu[a] for a in range(self.n_axes)]
        if self.n_axes == 1:
            r2 = off[0] * off[0]
        else:
            r2 = np.add.outer(off[0] * off[0], off[1] * off[1])
        index = (r2 * per2 + 0.5).astype(np.intp)
        f = table[np.minimum(index, IN_VIEW_TABLE_POINTS - 1)]
        return float(np.vdot(self.W, f))

    def _in_view_table(self, a: float) -> tuple[np.ndarray, float, float]:
        """(f, a_f, flat_r2). f(r): the fraction of the scan's circle (radius a_f) in view
        (within :attr:`in_view_deg`, R) with the gimbal's axis r off the transmitter, at r^2
        evenly spaced over 0 .. (R + a_f)^2 (0 beyond: looked up without a square root).
        One axis, psi = a cos w: cos w within (-(R + r) / a, (R - r) / a); two,
        |r + a e^(iw)| < R: cos w < (R^2 - r^2 - a^2) / (2 r a); w uniform; a = 0: 1 for r <
        R. Inside flat_r2 (r <= R - a_f, less half a step in r^2 for the nearest entry)
        every entry is 1 exactly. The scan's table is rebuilt when a has changed by 1 %
        from a_f; a = 0's is kept apart."""
        key = "axis" if a <= 0.0 else "scan"
        cached = self._view_tables.get(key)
        if cached is not None and abs(a - cached[1]) <= 0.01 * a:
            return cached
        big_r = self.in_view_deg
        n = IN_VIEW_TABLE_POINTS
        if a > 0.0 and self._native is not None:
            # The table in belief.c in one pass (the same bits as the numpy below).
            f = np.empty(n)
            self._native[23](self.n_axes, n, big_r, a, np.empty(n * (3 - self.n_axes)), f)
            return self._keep_view_table(key, f, a)
        r = np.sqrt(np.linspace(0.0, (big_r + a) ** 2, n))
        if a <= 0.0:
            a = 0.0
            f = (r < big_r).astype(float)
        elif self.n_axes == 1:
            lo = np.clip(-(big_r + r) / a, -1.0, 1.0)
            hi = np.clip((big_r - r) / a, -1.0, 1.0)
            f = (_libm_acos(lo) - _libm_acos(hi)) / math.pi
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                c = (big_r * big_r - r * r - a * a) / (2.0 * r * a)
            c[0] = 1.0 if a < big_r else -1.0
            f = 1.0 - _libm_acos(np.clip(c, -1.0, 1.0)) / math.pi
        return self._keep_view_table(key, f, a)

    def _keep_view_table(self, key: str, f: np.ndarray, a: float
                         ) -> tuple[np.ndarray, float, float]:
        """:meth:`_in_view_table`'s table f (its last entry set to 0), kept under ``key``
        with a_f = ``a`` and its flat_r2."""
        big_r = self.in_view_deg
        f[-1] = 0.0
        flat_r2 = max(big_r - a, 0.0) ** 2 - (big_r + a) ** 2 / (IN_VIEW_TABLE_POINTS - 1)
        self._view_tables[key] = (np.ascontiguousarray(f), a, flat_r2)
        return self._view_tables[key]

    # ---- the filter --------------------------------------------------------------------
    def _update_numpy(self, reading, lit: bool) -> float:
        """The sample's update of the grid (W, L, P_L, the moments), in numpy: the reference
        belief.c is held to. Returns the posterior's mean of log g."""
        index = self._table_index(reading.psi_deg)
        log_g = self._log_g[index]
        init = self._gain_unknown and lit
        if init:  # each point's own explanation of the first sample
            self.L = math.log(reading.v_d) - log_g
            self._gain_unknown = False
        widen = self._widen[index]
        lik, d, s = self._likelihood(reading, log_g, widen)
        self._nis = self._difference_nis(self.W, reading) \
            if d is not None and not init and self._qpd is not None else math.nan
        post = np.multiply(self.W, lik, out=lik)
        total = float(post.sum())
        if total > 0.0 and math.isfinite(total):
            post *= 1.0 / total
            self.W = post
        sums = self._moment_sums(log_g)
        self._moments(sums)
        if lit and self.learn:  # each point's L, given the transmitter there (Rao-Blackwell)
            # Each node's gain moves by its own likelihood's variance (its cell's widening
            # in it: a node on a cliff reads less of the residual as gain); the common P_L
            # by a flat response's, the sample's own.
            d *= self.P_L / (widen + s)
            self.L = self.L + d
            self.P_L *= 1.0 - self.P_L / s
        return sums[4]

    def _update_native(self, reading, lit: bool, predictive: bool = False
                       ) -> tuple[float, float | None]:
        """:meth:`_update_numpy` in one call of belief.c's ``uwoc_belief_update``: the
        response at each node, the quadrant terms, the likelihood, the posterior, the gain's
        update and the posterior's moments, and
        the rate filters' ``take_moments`` of the prior's and the posterior's; with
        ``predictive``, :meth:`_predictive_nis` on the prior too (scipy's ndtr and ndtri
        written out in belief.c, the same bits). Returns (the posterior's mean of log g, the
        predictive NIS: None without ``predictive``, nan where it is)."""
        n = self.n_axes
        v = float(reading.v_d)
        noise = self.r + float(reading.extra_variance)
        spread = self.P_L + self.white + self.scan_fading + MODEL_LOG_VARIANCE  # _spread
        psi, g, centre = reading.psi_deg, self.G, self.centre
        base0 = g[0] - centre[0] + float(psi[0])
        base1 = g[1] - centre[1] + float(psi[1]) if n == 2 else 0.0
        qpd, table = None, self._qpd
        asked, inv_sd0 = predictive, 0.0
        if reading.dark or v <= 0.0:
            dark, init, k, s = 1, 0, 0.0, spread
            sigma_n = math.sqrt(noise) if noise > 0.0 else DARK_FRACTION * self.gain_v
            log_v = math.log(max(v, 0.0) + 2.0 * sigma_n)
            var_q = 0.0
            nis = math.nan
        else:
            dark = 0
            log_v = math.log(v)
            s = spread + noise / (v * v)
            # _predictive_prior's s0 and condition (the gain known before this sample).
            nis = math.nan
            if predictive and not self._gain_unknown and math.isfinite(v):
                inv_sd0 = 1.0 / math.sqrt(s)
            else:
                predictive = False
            init = int(self._gain_unknown and lit)
            k = self.P_L / s if (lit and self.learn) else 0.0
            qpd = reading.qpd if table is not None else None
            var_q = self._qpd_variance(v, noise) if qpd is not None else 0.0
        w, pool = self._w, self._weights_pool
        post = pool[1] if w is pool[0] else pool[0]  # _spare's
        fixed = self._update_fixed
        if fixed is None:
            fixed = self._update_fixed = self._fixed_update_arguments()
        has_qpd = qpd is not None
        # The update, _moments of its sums (out[1:5]) and RateFilter.take_moments per axis
        # of the prior's moments and those, in one compiled call.
        self.mean, self.var = self._native[0](
            fixed, base0, base1, w, post, dark, init, log_v, s, has_qpd,
            float(qpd[0]) if has_qpd else 0.0, float(qpd[-1]) if has_qpd else 0.0, var_q,
            self.P_L if k else 0.0, predictive and not dark, inv_sd0, self.centre,
            self._cell_var, self._pending * self.q_bearing, self.rates, self.mean, self.var)
        total, _, _, _, _, mean_log_g, _, nis_c, log_gain = self._update_out.tolist()
        if predictive and not dark:
            nis = nis_c
        elif asked and dark and not self._gain_unknown:
            nis = self._dark_predictive_of(log_v, s, w, self._l, self._log_g_nodes)
        self._nis = (math.nan if (dark or init or table is None)
                     else self._difference_nis(w, reading))
        # The posterior mean of L over the weights kept and L as written in place (what
        # log_gain's vdot gives, summed in its order by the update).
        self._log_gain = log_gain
        if init:
            self._gain_unknown = False
        if total > 0.0 and math.isfinite(total):
            self._w = post
        if k:
            self.P_L *= 1.0 - k
        return mean_log_g, (nis if asked else None)

    def _fixed_update_arguments(self) -> tuple:
        """belief.c's update's arguments that stay while the grid and L's array do (the
        update's first, a tuple: ``_update_fixed``, made again after :meth:`_lay_grid` or
        a new L): n_axes, n, the response table, its per_theta, the grid's offsets, L,
        log g per node, the quadrant's tables and terms (the offsets where there is no
        quadrant detector: not read), the outlier floor, the predictive residuals, the sums'
        array, the widening's table and its per-node scratch."""
        hu, table = self._hu, self._qpd
        q = ((table.theta, table.values, self._lq) if table is not None
             else (hu[0], hu[0], hu[0]))
        return (self.n_axes, self.n_points, self._log_g, self._per_theta, hu[0], hu[-1],
                self._l, self._log_g_nodes, *q, self.outlier, self._z_nodes,
                self._update_out, self._widen, self._widen_nodes)

    def _difference_nis(self, w: np.ndarray, reading) -> float:
        """A quadrant detector's sample's normalised innovation squared under the prior, from
        its normalised differences alone (moment-matched, per axis, averaged over the axes):
        (q_a - m_a)^2 / (var_q + v_a), m_a and v_a the prior's mean and variance of the
        difference h(phi + psi) the nodes predict (weights ``w``, each axis's marginal),
        var_q the likelihood's (:meth:`_qpd_variance`). Its mean is 1 when the prior is as
        wide as its errors. It drives the learnt motion noise with a quadrant detector
        (:meth:`step`; the updates compute it, ``_nis``, there alone): the differences are
        what a quadrant detector reads the bearing from (normalised by the sum, they do not
        move with the gain); the sum's level is the gain's, and its surprise is not the
        bearing's. A random walk that carries the receiver across its transmitter's beam
        edge ramps the level by 15 % a period (zoo seed 2030's 71: x 2000 in 6 s as the light
        came back); the sum's moment-matched NIS, which drove the learning until 24 Dec 2026,
        read that as motion, the walks grew 17-fold, the posterior went flat, the gate held
        the gimbal and the tilt's rate ran the posterior's mean 72 deg off a transmitter
        still in view (docs/history/zoo.md, "Random walks at a small field of view"). nan without
        its reading."""
        qpd = reading.qpd
        if qpd is None:
            return math.nan
        v = float(reading.v_d)
        var_q = self._qpd_variance(v, self._noise_variance(reading))
        table, n = self._qpd, self.n_axes
        total = 0.0
        for a, off in enumerate(self._offsets(reading.psi_deg)):
            q = np.copysign(np.interp(np.abs(off), table.theta, table.values), off)
            marginal = w if n == 1 else w.sum(axis=1 - a)
            m = float(np.dot(marginal, q))
            var_e = max(float(np.dot(marginal, q * q)) - m * m, 0.0)
            total += (float(qpd[a]) - m) ** 2 / (var_q + var_e)
        return total / n

    def _predictive_nis(self, reading) -> float:
        """A lit sample's surprise under the prior, as a normalised innovation squared with
        mean 1 when the prior is right: z^2, z = Phi^-1(u), u = sum W Phi((log V - L - log g)
        / sqrt(s0)) the prior predictive's CDF at the sample, the mixture over the nodes of
        log V ~ N(L + log g, s0), s0 the likelihood's variance without the grid cells'
        widening (the nodes themselves spread log g). The level's moment-matched NIS,
        (log V - m)^2 / (s + v_e) with m, v_e the prior's mean and variance of L + log g, is
        not: with nodes past a focused lens's cliff predicting log g at the table's floor v_e is
        many times a lit sample's spread, so a lit sample on the flat top reads as far
        better explained than it is and the learnt noise is driven to its floor while the
        bearing drifts. A dark sample's is :meth:`_dark_predictive_of`'s; nan before the
        gain is known and for a sample that is not finite. (With the compiled kernel the
        update sums a lit sample's, ``_update_native``.)"""
        v = float(reading.v_d)
        if reading.dark or v <= 0.0:
            if self._gain_unknown:
                return math.nan
            noise = self._noise_variance(reading)
            sigma_n = math.sqrt(noise) if noise > 0.0 else DARK_FRACTION * self.gain_v
            return self._dark_predictive_of(math.log(max(v, 0.0) + 2.0 * sigma_n),
                                            self._spread(), self.W, self.L,
                                            self._log_response(reading.psi_deg))
        return self._predictive_of(self._predictive_prior(reading),
                                   self._log_response(reading.psi_deg))

    @staticmethod
    def _dark_predictive_of(log_level: float, s0: float, w: np.ndarray, l_nodes: np.ndarray,
                            log_g: np.ndarray) -> float:
        """A dark sample's surprise under the prior, as :meth:`_predictive_nis`'s z^2 with
        mean 1 when the prior is right. A dark sample says only that log V fell below the
        dark level (``log_level``), so its u, the prior predictive's CDF at the sample, is
        uniform over (0, p), p = sum W Phi((log_level - L - log g) / sqrt(s0)) the prior's
        probability of a dark sample (the likelihood's, without the cells' widening and the
        floor); its z^2 is taken in expectation given that, E[Z^2 | Z < c] = 1 - c phi(c) /
        p with c = Phi^-1(p) (1 where the prior expected the dark sample, c^2 and more
        where it did not). Averaged over dark and lit outcomes it keeps the mean of 1 (the
        lit sample's z^2 is the rest of the same PIT). On a focused lens's flat top the lit
        samples say next to nothing and the dark ones at the cliff are where a prior that
        lags the transmitter is caught: left out, they leave the learnt motion noise at its
        floor while the posterior trails a sway by several of its stds (docs/trackers.md)."""
        ndtr_into, ndtri = _normal()
        e = np.subtract(log_level, l_nodes)
        e -= log_g
        e *= 1.0 / math.sqrt(s0)
        p = float(np.dot(w.reshape(-1), ndtr_into(e).reshape(-1)))
        p = min(max(p, 1e-12), 1.0 - 1e-12)
        c = ndtri(p)
        return 1.0 - c * math.exp(-0.5 * c * c) / (math.sqrt(2.0 * math.pi) * p)

    def _predictive_prior(self, reading):
        """What :meth:`_predictive_nis` takes from the prior: (log V, s0, W, L), or None
        where it is nan."""
        v = float(reading.v_d)
        if self._gain_unknown or reading.dark or not (v > 0.0 and math.isfinite(v)):
            return None
        s0 = self._spread() + self._noise_variance(reading) / (v * v)
        return math.log(v), s0, self.W, self.L

    @staticmethod
    def _predictive_of(prior, log_g: np.ndarray) -> float:
        """:meth:`_predictive_nis` from :meth:`_predictive_prior`'s terms and log g at the
        nodes."""
        if prior is None:
            return math.nan
        ndtr_into, ndtri = _normal()
        log_v, s0, w, l_nodes = prior
        e = np.subtract(log_v, l_nodes)
        e -= log_g
        e *= 1.0 / math.sqrt(s0)
        u = float(np.vdot(w, ndtr_into(e)))
        return ndtri(min(max(u, 1e-12), 1.0 - 1e-12)) ** 2

    def _advance(self, u_prev, gimbal_rate_deg) -> None:
        """The period that ended: the gimbal's angle, the rate eq. 6 gives it next, the
        target's motion (the grid moves with the rate estimate and diffuses by the walk), the
        gain's walk. The prior's moments follow without a pass over the grid."""
        n = self.n_axes
        lim = self.rate_limit_deg
        try:  # per axis, in axis order (no comprehension's frame)
            u = [float(u_prev[0])] if n == 1 else [float(u_prev[0]), float(u_prev[1])]
        except (TypeError, IndexError):
            u = [float(u_prev)] * n
        if self._native is not None:  # the loop below, compiled (the same bits)
            self._native[10](u, gimbal_rate_deg, lim, self.q_bearing, self.G, self._g_next,
                             self.centre, self.mean, self.var, self.rates)
        else:
            gimbal, g_next = self.G, self._g_next
            centre, mean, var, q = self.centre, self.mean, self.var, self.q_bearing
            for a, f in enumerate(self.rates):
                g = float(gimbal_rate_deg[a])
                gimbal[a] += g
                g_next[a] = min(max(g + u[a], -lim), lim)
                # RateFilter.predict, inline.
                c, d = f.cov, f.var_omega
                omega = f.omega
                f.b += omega
                f.var_b, f.cov, f.var_omega = f.var_b + 2 * c + d, c + d, d + f.q_omega
                centre[a] += omega
                mean[a] += omega
                var[a] += q
        if self.learn:
            self.P_L += self.walk_L
        self._pending += 1
        if self._pending >= self._diffuse_every:
            w, pool = self._w, self._weights_pool
            # The kernels are column-stochastic: the weights keep their sum. np.dot calls the
            # same BLAS product as the @ operator (the same bits) with less overhead; the
            # result goes into the pool's array that is not W (_spare's), and W's setter
            # is written out.
            k, out = self._kernels, (pool[1] if w is pool[0] else pool[0])
            if n == 1:
                self._w = np.dot(k[0], w, out=out)
            elif self._native is not None and self.n_points <= DIFFUSE_NATIVE_POINTS:
                self._native[19](k[0], k[1], w, pool[2], out)  # the products below
                self._w = out
            else:
                self._w = np.dot(np.dot(k[0], w, out=pool[2]), k[1], out=out)
            self._log_gain = None
            self._pending = 0

    def _spare(self, w: np.ndarray) -> np.ndarray:
        """One of the weights' own arrays that is not ``w`` (the grid's shape; the tracker's
        W is the other, or an array made elsewhere): written in place of a new one."""
        pool = self._weights_pool
        return pool[1] if w is pool[0] else pool[0]

    def _offsets(self, psi_deg) -> list[np.ndarray]:
        """Per axis, the detector's angle off the transmitter at each grid node (deg)."""
        return [(self.G[a] - self.centre[a] + float(psi_deg[a])) - self._hu[a]
                for a in range(self.n_axes)]

    def _log_response(self, psi_deg) -> np.ndarray:
        """log g(theta) at each grid node (the table made once)."""
        return self._log_g[self._table_index(psi_deg)]

    def _table_index(self, psi_deg) -> np.ndarray:
        """Each grid node's nearest entry of the response table."""
        off = self._offsets(psi_deg)
        if self.n_axes == 1:
            theta = np.abs(off[0])
        else:
            theta = np.add.outer(off[0] * off[0], off[1] * off[1])
            np.sqrt(theta, out=theta)
        theta *= self._per_theta
        theta += 0.5
        index = theta.astype(np.intp)
        return np.minimum(index, RESPONSE_TABLE_POINTS - 1, out=index)

    def _noise_variance(self, reading) -> float:
        return self.r + float(reading.extra_variance)

    def _spread(self) -> float:
        """The variance of log V given the transmitter at a node, less the detector's noise:
        the gain's (P_L), the fading's white part, its variance over a scan's span
        (:attr:`scan_fading`) and the model's (the node's cell adds the response's change
        across it, :meth:`_widen_table`)."""
        return self.P_L + self.white + self.scan_fading + MODEL_LOG_VARIANCE

    def _qpd_variance(self, v: float, noise: float) -> float:
        """A quadrant difference's variance: the table's, the detector's noise on V and the
        difference's change across a grid cell."""
        return QPD_VARIANCE + noise / (v * v) + self._cell_qpd_var

    def _qpd_terms(self, reading, v: float, noise: float):
        """Per axis, the quadrant difference's log-likelihood at each node's offset (None
        without a quadrant detector or its reading)."""
        qpd = reading.qpd
        if qpd is None or self._qpd is None:
            return None
        var_q = self._qpd_variance(v, noise)
        lq = []
        for a, off in enumerate(self._offsets(reading.psi_deg)):
            q = np.copysign(np.interp(np.abs(off), self._qpd.theta, self._qpd.values), off)
            e = float(qpd[a]) - q
            lq.append((e * e) * (-0.5 / var_q))
        return lq

    def _likelihood(self, reading, log_g: np.ndarray, widen: np.ndarray):
        """(likelihood per grid node, log V - L - log g, its variance given the node) of this
        sample; each node's likelihood is its cell's, the variance widened by the node's
        ``widen`` (:meth:`_widen_table`) and normalised (a lit sample that a node on a flat
        response explains perfectly has likelihood 1 there)."""
        v = float(reading.v_d)
        noise = self._noise_variance(reading)
        spread = self._spread()
        if reading.dark or v <= 0.0:
            sigma_n = math.sqrt(noise) if noise > 0.0 else DARK_FRACTION * self.gain_v
            level = math.log(max(v, 0.0) + 2.0 * sigma_n)
            z = (level - self.L - log_g) / np.sqrt(spread + widen)
            return _normal()[0](z) + self.outlier, None, spread
        s = spread + noise / (v * v)
        d = (math.log(v) - self.L) - log_g
        s_node = widen + s
        ll = d * d
        ll *= -0.5
        ll /= s_node
        lq = self._qpd_terms(reading, v, noise)
        if lq is not None:
            ll = ll + (lq[0] if self.n_axes == 1 else np.add.outer(lq[0], lq[1]))
        lik = np.exp(ll, out=ll)
        lik *= np.sqrt(s / s_node)
        lik += self.outlier
        return lik, d, s

    def _learn_fading(self, reading, mean_log_g: float) -> None:
        """The fading's walk and white part from log V less the posterior's log g
        (``mean_log_g``), at lags of whole scan cycles."""
        if not self.learn:
            return
        residual = math.log(float(reading.v_d)) - mean_log_g
        if self._native is not None:  # _fading_python, compiled (the same bits)
            self._d1, self._dm, self.walk_L, self.white, self.scan_fading = self._native[14](
                self._residuals, self._squares, residual, self._fading_constants, self._d1,
                self._dm)
        else:
            self._fading_python(residual)
        if len(self._residuals) >= FADING_LAG + 1:  # D_1 moved: its prior's weight
            self._d1_prior_weight *= 1.0 - 1.0 / FADING_WINDOW

    def _fading_python(self, residual: float) -> None:
        """:meth:`_learn_fading`'s numbers from this period's residual, in Python (the
        reference of the compiled one; the prior's weight is kept by :meth:`_learn_fading`
        for both)."""
        res = self._residuals
        res.append(residual)
        if len(res) > 2 * FADING_LAG + 1:
            del res[0]
        alpha = 1.0 / FADING_WINDOW
        if len(res) >= FADING_LAG + 1:
            square = _clipped(*self._squares[:2], (res[-1] - res[-1 - FADING_LAG]) ** 2)
            self._d1 += alpha * (square - self._d1)
        if len(res) == 2 * FADING_LAG + 1:
            square = _clipped(*self._squares[2:], (res[-1] - res[0]) ** 2)
            self._dm += alpha * (square - self._dm)
        q = max((self._dm - self._d1) / FADING_LAG, 0.0)
        self.walk_L = max(q, self._gain_walk)
        self.white = max(0.5 * (self._d1 - FADING_LAG * q), 0.0)
        self.scan_fading = 0.5 * self._d1

    def _finish(self) -> None:
        """Zoom the grid to the next prior (re-centred when the mean has moved half the
        half-span, zoomed out when 5 std pass 1.5 half-spans, in when they fall below 0.4),
        the confidence and the scan's radius (:meth:`_finish_python`, compiled with the
        kernel: the same bits)."""
        if self._native is None:
            return self._finish_python()
        want, confidence, amplitude = self._native[12](
            self._finish_constants, self.q_bearing, self.half_span, self.mean, self.var,
            self.centre, self.amplitude_deg)
        if want is not None:  # a re-zoom: the confidence is the new grid's
            self._resample(list(self.mean), want)
            return self._finish_python(zoomed=True)
        self._x = None
        self.confidence = confidence
        self.amplitude_deg = amplitude

    def _finish_python(self, zoomed: bool = False) -> None:
        """:meth:`_finish` in Python (the reference of the compiled one; ``zoomed``: the
        grid is laid already, only the confidence and the scan's radius are left)."""
        hf = self.hf
        lo, hi = MIN_SPAN_FOVS * hf, MAX_SPAN_FOVS * hf
        want, redo = [], False
        sqrt, q = math.sqrt, self.q_bearing
        mean, var, centre = self.mean, self.var, self.centre
        for a, h in enumerate(() if zoomed else self.half_span):
            w = min(hi, max(lo, ZOOM_SIGMAS * sqrt(var[a] + q)))
            want.append(w)
            redo = redo or w > 1.5 * h or w < 0.4 * h or abs(mean[a] - centre[a]) > 0.5 * h
        if redo:
            self._resample(list(mean), want)
        s = self._update_confidence()
        if self.scan:
            target = min(self.a_max_deg, max(self.a_min_deg, 2.0 * s))
            self.amplitude_deg += 0.1 * (target - self.amplitude_deg)

    def _resample(self, centre, half_span) -> None:
        """The density (and W L) interpolated onto a grid laid at ``centre``,
        ``half_span``."""
        old = [self.nodes(a) for a in range(self.n_axes)]
        pending = self._pending
        self._lay_grid(centre, half_span)
        self._pending = min(pending, self._diffuse_every - 1)
        mats = [self._interpolation(self.nodes(a), old[a]) for a in range(self.n_axes)]
        if (self._native is not None and self.n_axes == 2
                and self.n_points <= DIFFUSE_NATIVE_POINTS):  # the numpy below, in belief.c
            w, l_new = np.empty(self.W.shape), np.empty(self.W.shape)
            total = self._native[21](mats[0], np.ascontiguousarray(mats[1].T), self.W,
                                     self.L, self.log_gain, np.empty(w.shape),
                                     np.empty(w.shape), w, l_new)
            if total > 0.0 and math.isfinite(total):
                self.L, self.W = l_new, w
                self._moments()
            else:
                self._gaussian(centre, [h / ZOOM_SIGMAS for h in half_span], self.log_gain)
            return
        wl = self.W * self.L
        if self.n_axes == 1:
            w, wl = mats[0] @ self.W, mats[0] @ wl
        else:
            w, wl = mats[0] @ self.W @ mats[1].T, mats[0] @ wl @ mats[1].T
        total = float(w.sum())
        if total > 0.0 and math.isfinite(total):
            mean_l = self.log_gain
            tiny = 1e-300
            self.L = np.where(w > tiny, wl / np.maximum(w, tiny), mean_l)
            self.W = w / total
            self._moments()
        else:
            self._gaussian(centre, [h / ZOOM_SIGMAS for h in half_span], self.log_gain)

    def _update_confidence(self) -> float:
        """The confidence from the widest axis's std s (deg): 1 below SHARP_FOVS half fields
        of view, 0 beyond FLAT_FOVS, linear between; returns s."""
        self._x = None
        s = math.sqrt(max(self.var))
        lo, hi = SHARP_FOVS * self.hf, FLAT_FOVS * self.hf
        self.confidence = min(1.0, max(0.0, (hi - s) / (hi - lo)))
        return s
