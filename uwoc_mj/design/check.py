"""``uwoc-mj check``: before a run, whether a link can work at all, and why not.

Three parts, each computed from the model objects a run uses (``sim/hardware.py``'s link and
channel, the receiver optics' response as ``sim/pointing.py`` hands it to the trackers, the
gimbal's servo config), never from a second copy of their formulas:

- **The link budget**, stage by stage in dB as a budget table: the average emitted power, OOK's
  on-state over average (3.01 dB), the transmit optics, the geometric and aperture share (the
  power the receiver's aperture A collects over the power launched: I(0) A pattern_a / d^2 /
  P, ``beams.py``'s exact disc integral over the collecting entrance), the transmitter's and
  the receiver's pointing losses, the water (e^{-c d}), the receive optics' filter, the
  concentrator's gain, the detector's aligned fill rho(0) (``link.py``: their product is the
  power on the detector, the channel's own equation), then the detector: M R, the four noise
  terms at the bit rate (``photodetector.noise_terms_a2``), the SNR at the bit rate
  (``Link.data_snr``) and the margin to the SNR the target BER needs, and the sensitivity
  (the on-state power where that SNR is met, by bisection on ``Link.data_snr``) with the
  optical margin. Aligned, and at the pointing error the servos
  allow (below). The range: the distance on axis at which the margin reaches 0 dB.
- **The pointing budget**: the beam's half-angle (1/e^2 for a Gaussian beam, half power for
  an LED) and the pointing error that spends the aligned margin; the receiver's half field of
  view and the error that spends it there; each gimbal's encoder count, velocity unit (and
  what it is over a control period) and backlash; the servo's pointing error bound, their
  sum (backlash + one count + one velocity unit over a period: the play, the reading and the
  command's resolution, all at once; a count and a unit where the servo takes the backlash
  up, :func:`servo_error_deg`); the bearing rates the scenario's motion produces at its
  geometry (a short motion-only simulation: the scenario's own world with the gimbals held
  still, ``STILL_GIMBAL``: the still kind, no control, scan or search; the 95th percentile
  of the rate of the line of sight in each gimbal's base frame); and what a tracker needs of
  them (below).
- **Verdicts**, each with its reason and the keys to change: ``infeasible`` (exit 1 from the
  command) or ``warning``.

The rules behind the verdicts (each a module constant):

- The budget must close on axis at the link's distance, and at the servos' pointing error.
- The bit rate must be within the fastest rate the link can run (``channel.max_bit_rate_bps``,
  else twice the receiver's bandwidth).
- The pointing sample, aligned at the start geometry (the beacon's when the ends point on
  beacons), must reach the in-view level: ``metrics.in_view_sigmas`` times its signal
  chain's noise floor (``sim/loop.py`` judges in view so); below it no tracker ever sees the
  transmitter.
- The pointing sample, with the detector aligned at the start geometry and the signal
  chain's gain settled (noise-free, through the run's own channel), must not clip its ADC:
  a clipped sample is never taken by a tracker and holds the data link down ("saturated"),
  so a fixed transimpedance that clips when aligned, or light beyond what the automatic
  gain's lowest transimpedance fits, leaves the link down whenever it is pointed.
- The line of sight at the start geometry must be clear of obstacles that stay all run,
  and of the obstacles as they come, go and move for more than :data:`BLOCKED_FRACTION` of
  the run (a warning when one that stays blocks it from some time to the end).
- Backlash of a gimbal that aims a beam: on every reversal the output shaft stays still
  while the motor takes up the play, and the beam is off by about the dead band. One way,
  with a tracker that reads the response's level, at most :data:`BACKLASH_MARGIN_FRACTION`
  of the pointing error that spends the beam's aligned margin (runs of a steered laser held
  up to 0.98 of it, docs/design.md); in duplex, where each aim follows the other's beacon,
  or with a tracker that reads a quadrant's differences (the shipped duplex pair's quadrant
  trackers put a 0.5 deg beam 2.85 deg off with 0.25 deg of backlash), at most
  :data:`BACKLASH_BEAM_FRACTION` of the beam's half-angle. A gimbal whose command path
  compensates it (``sim/gimbal.py``: the take-up on reversals, for a tracker kind that asks
  for it or ``compensation = "on"``) has no dead band left to limit-cycle on: the rule is
  not applied to it (docs/design.md measures the new user's link with it).
- A tracker that reads the response's level (every kind that does not read a quadrant
  detector's differences, ``reads_qpd``, or ``uses_qpd`` with a quadrant receiver: it scans
  and fits the response) needs a slope: the response may be
  flat (within :data:`FLAT_RESPONSE` of its peak) over at most :data:`FLAT_TOP_FRACTION` of
  the half field of view. A focused lens is flat inside its field of view and a cliff at its
  edge (docs/trackers.md). A warning instead when the motion (simulated with the gimbal
  held) keeps the line of sight within the flat top less the servo's pointing error bound,
  and the flat top is at most :data:`FLAT_TOP_HELD_FRACTION` of the half field of view: the
  light then stays on the flat top, though the tracker cannot centre it; flatter, runs lost
  it all the same (docs/design.md).
- The line of sight may move at most :data:`FOV_FRACTION_PER_PERIOD` of the half field of
  view in one control period (the 95th percentile of the motion's bearing rate): the trackers
  need several samples in view to see which way it went.
- A gimbal without a tilt axis never corrects the tilt: the motion may move the line of sight
  beyond the angle where the aligned sample falls under the in-view level (the response's
  edge) at most :data:`UNCONTROLLED_OUT_FRACTION` of the time (a warning below that: out of
  view at least that share).
- A warning when the line of sight moves further in one control period (95th percentile) than
  a quadrant detector's linear range (abs(qpd) under :data:`SATURATION_LEVEL`): its readings
  saturate between samples, and the quadrant and belief trackers were seen to lose the
  transmitter there (docs/design.md).
- A warning when the line of sight moves more than :data:`LAG_BEAM_FRACTION` of the half-angle
  of a beam a gimbal aims in one control period: the aim must then lead the motion, a
  period's lag costing the beam's loss at that angle.
- A beam fixed to a hull that the motion turns further off the receiver than the margin
  allows, most of the time (:data:`FIXED_BEAM_OFF_FRACTION`), cannot carry the link; less
  of the time, a warning that the data link is down at least that share of it.
- The same beam against the pointing sample's own level (:func:`_fixed_beam_view_verdict`):
  the light in view at the start falls below the in-view level at a far smaller angle than
  the margin's where the sample stands only a little over the level (fresh19's s14: 0.32 deg
  against 2.08); the share of the motion the aligned sample is under the level, infeasible
  beyond :data:`FIXED_BEAM_OFF_FRACTION`, else a warning.
- The budget at every period of the motion (its distance and a fixed beam's emission
  angle, the detector aligned) must close at least half the time; a warning when it fails
  :data:`MOTION_BUDGET_EXTRA` of the run more than the fixed beam's angle alone explains
  (a current or a random walk that carries the hull beyond the range).
- A warning for each setting changed from its default that the scenario's modes never read
  (a steered transmitter's gimbal on a fixed beam, the beacons of a link without them, the
  station keeping of a receiver that does not float on a weld, the automatic gain's time
  constant at a fixed gain, the fading's coherence time without turbulence, the sunlight's
  keys beside a given ambient or background, the search's delay of a tracker that does not
  search): the run goes on as if it were not there.
- A warning when a free hull spins in the motion (roll or pitch faster than the run's summary
  allows, ``outputs/metrics.py``'s ``HULL_SPIN_DEG_S``): the run's own warning, before it.
- The log-normal fading of turbulence (``optics/turbulence.py``: ln h normal of variance
  sigma^2 = ln(1 + sigma_I^2) and mean -sigma^2 / 2) takes the on-state power below the
  sensitivity whenever the fade h is under the aligned margin, 10^(-margin / 10): that share
  of the time, P(h < 10^(-margin / 10)) = Phi((-margin ln(10) / 10 + sigma^2 / 2) / sigma),
  the data link is down however well the ends point. A warning above
  :data:`FADING_OUTAGE_WARNING`, infeasible above :data:`FADING_OUTAGE_FRACTION`.
- An end whose gimbal starts with its partner outside its field of view (the receiver's, and
  a steered transmitter's from the motion's first period) sees it only once its search
  (``sim/pointing.py``'s spiral, or sweep on one axis, run from the start with no prior after
  the first-light fit) has come within a half field of view of that angle, and at the latest
  one turn of the pattern later: a warning with those times (the pattern as planned; the
  servo's lag at its reversals moves them by up to a quarter), infeasible when the first is
  past the run's end by more than :data:`SEARCH_PLAN_SLACK`, or when the tracker does not search
  (``estimator.search = false``) and the motion-only simulation never brings the line of
  sight within the light's reach off the detector's axis plus the tracker's widest scan
  offset (a warning when it does, or without the motion).
- A tracker whose scan is a fixed sequence of angles (``estimator.scan_deg``: the paper's,
  target_motion) must keep it within the angle where the detector still sees the aligned
  light (the response's in-view edge): a sample taken beyond it is dark wherever the gimbal
  points. Infeasible when more than :data:`SCAN_DARK_FRACTION` of the sequence is beyond it,
  else a warning; the advice names the tracker kinds without a fixed scan that the receiver
  serves.
- The tracker's own probing (its scan stage's angles over the first turn of its pattern, read
  from the kind's ``scan_deg``: the paper's and target_motion's sequence, circular_scan's
  circle, the belief's circle at its start radius) costs the data link the receiver's
  response at those angles, a loss the aligned budget does not show. A warning where the
  turn's worst sample loses more than :data:`SCAN_MARGIN_FRACTION` of the aligned margin
  (the servo, the motion and the noise spend the rest), infeasible where more than
  :data:`SCAN_DOWN_FRACTION` of its samples lose all of it; the advice names the power that
  keeps the scan within that fraction and, for a kind whose scan is a key
  (``estimator.scan_deg``), the amplitude that does. In duplex with a steered transmitter the
  transmitter's tracker's scan is budgeted the same way on the uplink's detector (the uplink's
  hardware is the downlink's: the same aligned margin). A kind that keeps its scan within
  the margin while its gimbal holds (``holds_scan_within_margin``: the belief), one way, on
  a motion that keeps the line of sight within the servo's error bound and without fading,
  is warned of its first-light turn instead of refused (:func:`_held_within_margin`).
- The tracker's probe against the light's in-view edge along the motion, on the paper's
  chain (:func:`_probe_view_verdict`): a warning where the probe's widest sample falls under
  the in-view level at :data:`PROBE_DARK_WARNING` of the periods the aligned light is in view.
- The data receiver's amplifier (``Link.saturation_power_w``): the light aligned at the start
  at or above the power that puts its output at ``receiver.detector.amplifier_swing_v`` is
  infeasible (the data link down, saturated, whatever its SNR); a warning when only the
  motion-only simulation's nearest approach does. The advice names the power, the load and
  the swing that fit there. A quadrant receiver under the rail centred but not off centre
  (its largest quadrant's amplifier, ``Link.quadrant_saturates``): a warning naming the
  pointing error from which it saturates.
- A Gaussian beam with pointing jitter (``transmitter.pointing_jitter_urad``): the run
  judges the data link by the BER averaged over the jitter (``optics/jitter.py``), which a
  budget at the mean power does not show; infeasible when that average, aligned at the
  start geometry, misses the target, naming the power that brings it there.
- A warning when a lens's (or quadrant's) detector disc, ``receiver.detector_diameter_m``, is
  larger than the photodetector part's active area (``optics/detectors.py``'s parts): the
  field of view and the light collected are then those of a detector the part does not have.
- A warning when a Gaussian beam spreads less than its waist lets any beam
  (``transmitter.divergence_deg`` below the diffraction limit lambda / (pi n w0) in the
  water, beam quality M^2 < 1, ``optics/gaussian.py``'s ``beam_quality_m2``): the run's light
  is then that of a beam that cannot exist, brighter than any real one of that waist.
- A warning when ``channel.scintillation_index`` exceeds the strongest the scenario's tracker
  kind was measured to hold the link at (its ``tolerates_scintillation``; a kind without a
  measured figure gets none), naming the kinds measured to hold it.
- A warning when ``controller.period_s`` is longer than the scenario's tracker kind was
  measured to hold its links at (its ``longest_period_s``; a kind without a measured figure
  gets none): the belief's constants are per control period, chosen at 0.1 s.
- A warning when a gimbal's velocity unit (``*.gimbal.velocity_unit_rad_s``, rad/s at the
  output) exceeds :data:`MAX_VELOCITY_UNIT_RAD_S` or :data:`MAX_VELOCITY_UNIT_FRACTION` of the
  gimbal's rate limit: most likely the data sheet's rpm figure written as rad/s (0.229 for
  the XM430-W350's 0.229 rpm = 0.0240 rad/s), a unit coarser than the motions tracked.
  Within that, the receiver's smallest rate command a control period (unit x period)
  against what its link lets the bearing cross a period: the cliff band of a focused lens
  read by its cliff (:data:`VELOCITY_STEP_BAND_FRACTION`), else
  :data:`FOV_FRACTION_PER_PERIOD` of the half field of view (:func:`_velocity_step_verdict`).
- The line of sight as the motion moves it (the gimbals held), cut where the run's channel
  finds it cut (``mj_ray`` and the bubbles): infeasible over :data:`BLOCKED_FRACTION` of the
  motion, a warning from :data:`BLOCKED_MOTION_WARN_FRACTION`, naming the obstacles then in
  the moved line (:func:`_motion_blocked_verdict`; when the start line's rule has not).
- A warning when waves (``transmitter.drift.kind = "waves"``) are higher than Miche's
  breaking limit on the water's depth (:func:`_breaking_verdict`), and when a Lambertian
  LED's half-power angle is under pi / 2 deg, likely radians (:func:`_half_angle_units_verdict`).
- Obstacles judged on the channel's seven aperture rays when ``channel.aperture_radius_m``
  > 0 (:func:`_later_blocked_verdict`): cut where all are blocked, a warning where some are.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from uwoc_mj.errors import KindFailed, PhysicsUnstable, UserInputError
from uwoc_mj.motion.vehicles import VEHICLES
from uwoc_mj.optics.chains import AGC_TARGET, CHAINS
from uwoc_mj.optics.detectors import DETECTORS, TYPICAL_AMPLIFIER_NOISE_NV_RTHZ, FilterConfig
from uwoc_mj.optics.gaussian import beam_quality_m2
from uwoc_mj.optics.link import ChannelConfig
from uwoc_mj.optics.receivers import half_difference, make_receiver
from uwoc_mj.optics.seawater import refractive_index
from uwoc_mj.outputs import verdicts as kept
from uwoc_mj.outputs.metrics import HULL_SPIN_DEG_S, max_hull_rate_deg_s
from uwoc_mj.outputs.verdicts import INFEASIBLE, WARNING
from uwoc_mj.scenario import (
    OOK_ON_OVER_AVERAGE,
    STILL_GIMBAL,
    Gimbal,
    LinkConfig,
    Receiver,
    Scenario,
    Water,
    from_dict,
    load,
    read_table,
)
from uwoc_mj.sim.gimbal import Servo, compensates, encoder_count_rad
from uwoc_mj.sim.hardware import build_channel, build_link
from uwoc_mj.sim.occluders import obstacle_track
from uwoc_mj.sim.pointing import PointingConfig, make_search, tracker_context
from uwoc_mj.sim.world import World
from uwoc_mj.tracking.quadrant_recovery import SATURATION_LEVEL
from uwoc_mj.tracking.readings import REFERENCE_X1_V
from uwoc_mj.tracking.registry import gimbals_held
from uwoc_mj.tracking.trackers import TRACKERS

#: Backlash may be at most this fraction of the half-angle of the beam its gimbal aims, in
#: duplex or with a tracker that reads a quadrant detector's differences.
BACKLASH_BEAM_FRACTION = 0.25
#: One way, with a tracker that reads the response's level, backlash may be at most this
#: fraction of the pointing error that spends the beam's aligned margin: a steered laser
#: swaying at 10 m held its link all the time up to 0.98 of it and lost 3.5 % at 1.10, 11 %
#: at 1.25 (docs/design.md).
BACKLASH_MARGIN_FRACTION = 1.0
#: A response within this of its peak counts as flat.
FLAT_RESPONSE = 0.99
#: The widths a fixed beam's advice tries (a geometric grid from its own to its key's
#: range's end) and the bisections between the last too narrow and the first wide enough.
BEAM_WIDTH_GRID, BEAM_WIDTH_BISECTIONS = 16, 14
#: A scanning tracker's response may be flat over at most this fraction of the half field
#: of view.
FLAT_TOP_FRACTION = 0.5
#: Beyond this fraction the motion held within the flat top is no warning but a refusal:
#: circular_scan at both ends of a steered laser lost all ten links flat over 0.835-0.91 of
#: the half field of view (up 9.5-90 %) and held six of the eight over 0.77-0.81, the two
#: others up 83 and 88.5 %, in view throughout (docs/design.md).
FLAT_TOP_HELD_FRACTION = 0.82
#: The line of sight may move at most this fraction of the half field of view a period.
FOV_FRACTION_PER_PERIOD = 0.25
#: A warning when the line of sight moves more than this fraction of the half-angle of a beam
#: a gimbal aims in one control period: a period's lag then costs a large share of the beam.
LAG_BEAM_FRACTION = 0.5
#: The grid (deg) on which the farthest angle the detector still sees the light is bracketed.
VIEW_EDGE_STEP_DEG = 0.1
#: An axis the gimbal does not control may leave the light out of view at most this fraction
#: of the time.
UNCONTROLLED_OUT_FRACTION = 0.5
#: A fixed beam may be further off than the margin allows at most this fraction of the time.
FIXED_BEAM_OFF_FRACTION = 0.5
#: The budget along the motion (each period's distance and, for a fixed beam, its emission
#: angle; the detector aligned) may fail this much more of the time than the fixed beam's
#: angle alone at the start distance before a verdict of its own names the distance
#: (judgement: two periods in a hundred).
MOTION_BUDGET_EXTRA = 0.02
#: A start where the budget does not close, or the aligned pointing sample is below the
#: in-view level, that the motion brings within (a docking approach): infeasible when it
#: stays outside more than this fraction of the motion, else a warning (judgement, as
#: :data:`FIXED_BEAM_OFF_FRACTION`).
APPROACH_OUT_FRACTION = 0.5
#: A kind that learns the aligned level at first light (``learns_level_once``: the paper and
#: target-motion trackers) may see the aligned level along the motion rise by at most this
#: factor (over the periods the light is in view, from the first; a falling level is
#: judged by :func:`level_fall_ratio`) before a warning. Measured (docs/design.md, "The
#: paper's filter on a docking approach": s02's APD at night closing from 20 m over 30 s,
#: seed 0, one axis): the paper tracker's RMS misalignment 1.76 deg at a level 1.96x (the
#: still gimbal 3.01), 3.19 at 3.79x, 11.5 at 4.77x, 21.5-21.9 at 18-100x; target_motion
#: 1.13, 6.79, 7.27, 14.4 at 1.96, 4.77, 18, 100x.
LEVEL_FOLLOW_RATIO = 3.0
#: The same for a falling level (a receding transmitter) on one and on two gimbal axes, for a
#: kind whose class says nothing (``level_fall_ratio``, the tracker contract's: the paper
#: tracker's (15, 3), measured there). Measured (docs/design.md, "A falling level, judged":
#: the same APD receding from 2.4-18 m to 20 m over 30 s, seeds 0 and 1; the still gimbal's
#: RMS 3.01 deg): at falls up to 2.87x every kind beat the still gimbal; target_motion was
#: worse from 3.29x (two axes: RMS 15.3 deg, in view 78 %, seed 0) and 3.79x (one axis), out
#: of view from 12.9x; the paper tracker on two axes worse from 3.79x (5.12 deg, seed 1) and
#: lost the light at 4.78x (in view 18 % and 21 %); on one axis it kept the light at every
#: fall to 1130x and was worse only from 18x (3.55, 9.50 at 1130x; 3.03 at 12.9x).
LEVEL_FALL_DEFAULT = 3.0
#: The search's planned time to a start outside the field of view may exceed the run by this
#: factor before the check refuses it: runs found the transmitter 0.78-1.1 times the planned
#: time (a 2.86 deg half field of view started 40 deg off, one axis and two).
SEARCH_PLAN_SLACK = 1.25
#: The fading may hold the aligned link below its target BER at most this fraction of the
#: time; a warning from :data:`FADING_OUTAGE_WARNING`.
FADING_OUTAGE_FRACTION = 0.5
FADING_OUTAGE_WARNING = 0.01
#: A fixed scan sequence (``estimator.scan_deg``) may turn the detector beyond the light's
#: in-view edge at at most this fraction of its angles; a warning at fewer. The paper tracker
#: on a defocused lens and a quadrant (20 s, seeds 0-1, the still gimbal in view 100 %) was in
#: view 50.5-73 % of the time with 0.1 of its angles beyond the edge, 34.5-54.5 % with 0.2,
#: 13-38.5 % with 0.3 and at most 21 % from 0.4 (docs/design.md).
SCAN_DARK_FRACTION = 0.15
#: The tracker's scan may spend at most this fraction of the aligned margin at its worst
#: sample (:func:`_probe_verdict`): fresh14's s03b (belief's 10 deg circle on a bare APD,
#: 0.066 dB of a 0.05 dB margin) was up 36 % of a 30 s run.
SCAN_MARGIN_FRACTION = 0.5
#: ... and is infeasible where more than this fraction of its samples lose all of it: s03b's
#: 6 of 8 ran up 36 % (30 s); tests/test_fresh_user3.py's target_motion on a defocused lens,
#: 4 of 20 samples, up 69 % (15 s, every step down at a loss beyond the margin): a warning.
SCAN_DOWN_FRACTION = 0.5
#: The motion-only simulation's length (s) when the check heads a run (``uwoc-mj run``): a
#: share of the run's own cost; the verdicts it judges name their window.
MOTION_SIMULATION_S = 20.0
#: The motion-only simulation's length (s) of ``uwoc-mj check``: the whole run, at most this.
#: A random walk or a current wanders further the longer it runs (its seeded stream is the
#: run's own, so the whole run's motion is the run's).
MOTION_CHECK_MAX_S = 300.0
#: A tracker that reads the whole calibrated response (``reads_cliff``) sees the bearing on a
#: flat top only where the response falls, in the band between the flat top and the half
#: field of view: the line of sight may move at most this fraction of that band a period.
#: Measured with the belief at main 7c7c1f9 (docs/design.md, check24: tests/test_check.py's
#: focused sway, 60 s, seeds 0-1): the 20 mm lens's 0.27 deg band, 0.31-1.20 of the band a
#: period held 97-100 % started inside, 94-96 % started 2.4 half fields of view outside,
#: 1.58 held 69-89 %; a 0.3 mm spot's 0.40 deg band, 0.41-1.06 held 95-100 %; the fast sway
#: (1.58) at the spot a bound names for it (seeds 0-2): at 1.2 of its band 89 % (seed 0), at
#: 1.0 89-94 %, at 0.9 92-96 %. The bound of 0.6 before check24 (chosen on the belief of
#: commits 6d6b4da, then d195171) refused the zoo's tune-half 138 (0.605, in view 99.2 %).
CLIFF_BAND_FRACTION_PER_PERIOD = 0.9
#: The same bound where the receiver starts outside its field of view: the belief then takes
#: the light by the search and its first-light fit, the gimbal held for the turn, before it
#: has a rate. Seed 2027's 90 (0.88 of its band, in view 89.2 %: check22 traced its loss to
#: the turn) and the held-out seed 2031's 194 (0.82, in view 86.7 %: out of view 4.4 s
#: searching and 2.6 s in first-light fits, `benchmarks/loss_causes.py`), both started
#: outside, were lost where the bound of 0.9 alone passes them (194 found so after the
#: bound was chosen: seed 2031 is no longer unseen for this rule).
CLIFF_BAND_FRACTION_OUTSIDE = 0.6
#: The fewest control periods the motion-only simulation needs: a 95th percentile of fewer
#: bearing rates is the largest of a handful, not a percentile. A shorter run (``uwoc-mj
#: run --duration-s 0.1``) skips the motion and its verdicts.
MOTION_MIN_PERIODS = 20
#: The most noise-free samples read for an automatic gain to settle on the aligned light
#: (one control period each; it settles within one at the default time constant).
SETTLE_READS = 50
#: Obstacles may stand in the start geometry's line of sight at most this fraction of the run.
BLOCKED_FRACTION = 0.5
#: The line of sight as the motion moves it blocked from this share of the motion: a warning
#: (as the fading outage's 1 %; more than :data:`BLOCKED_FRACTION`, infeasible).
BLOCKED_MOTION_WARN_FRACTION = 0.01
#: The most instants of the run at which the obstacles are placed for that share.
BLOCKED_SAMPLES = 10000
#: At most this many obstacles are named in a verdict.
NAMED_OBSTACLES = 5
#: The range search's bracket (m).
RANGE_BRACKET_M = (0.05, 1000.0)


@dataclass(frozen=True)
class Stage:
    """One row of a budget table: a gain in dB (``gain_db``) and the level after it (dBm),
    or an electrical row (``gain_db`` None) with its value."""

    name: str
    value: str
    gain_db: float | None = None
    level_dbm: float | None = None


@dataclass(frozen=True)
class Verdict:
    level: str  # "infeasible" or "warning"
    reason: str
    change: str  # what to change, naming the keys

    def line(self) -> str:
        return kept.verdict_line(self.level, self.reason, self.change)


@dataclass(frozen=True)
class Budget:
    """A budget table at one distance and pointing error (SI inside, dB in the rows)."""

    distance_m: float
    beam_error_deg: float
    detector_error_deg: float
    stages: tuple[Stage, ...]
    received_power_w: float  # on the detector, on-state
    snr_db: float
    required_snr_db: float
    sensitivity_w: float  # on-state power on the detector where the target BER is met
    margin_db: float  # optical: received over sensitivity


@dataclass(frozen=True)
class Check:
    """What :func:`check` finds (``to_dict`` for JSON)."""

    name: str
    distance_m: float
    aligned: Budget
    at_servo_error: Budget
    range_m: float  # aligned, on axis: where the margin reaches 0 dB (inf: beyond the bracket)
    range_at_servo_error_m: float
    pointing: dict = field(default_factory=dict)
    verdicts: tuple[Verdict, ...] = ()
    motion_s: float | None = None  # the motion simulated (s); None: none


    @property
    def feasible(self) -> bool:
        return not any(v.level == INFEASIBLE for v in self.verdicts)

    def to_dict(self) -> dict:
        """As plain data for JSON: an infinite range (beyond the search's bracket) as None."""
        value = _finite(dataclasses.asdict(self))
        value["feasible"] = self.feasible
        return value

    def verdict_lines(self) -> list[str]:
        return [v.line() for v in self.verdicts]

    def run_record(self) -> dict:
        """The verdicts as a run keeps them (metrics.json's ``"check"``,
        ``outputs/verdicts.py``)."""
        return kept.record(self.feasible, [dataclasses.asdict(v) for v in self.verdicts],
                           self.motion_s)

    def report(self) -> str:
        """The budget table, the pointing budget and the verdicts, as ``uwoc-mj check``
        prints them."""
        lines = [f"{self.name}: link budget at {self.distance_m:.2f} m (the start geometry)"]
        for budget, title in ((self.aligned, "aligned"),
                              (self.at_servo_error, "at the servos' pointing error")):
            lines.append(f"\n  {title} (beam {budget.beam_error_deg:.3f} deg off, detector "
                         f"{budget.detector_error_deg:.3f} deg off)")
            lines.append(f"  {'stage':<34} {'value':<30} {'dB':>8} {'level':>10}")
            for st in budget.stages:
                gain = "" if st.gain_db is None else f"{st.gain_db:+8.2f}"
                level = "" if st.level_dbm is None else f"{st.level_dbm:7.2f} dBm"
                lines.append(f"  {st.name:<34} {st.value:<30} {gain:>8} {level:>10}")
        lines.append(f"\n  range (margin 0 dB, on axis): aligned {_range_text(self.range_m)}, "
                     f"at the servos' error {_range_text(self.range_at_servo_error_m)}")
        lines.append("\n  pointing budget")
        for name, value in self.pointing.items():
            lines.append(f"  {name:<58} {_pointing_text(value)}")
        lines.append("")
        if self.verdicts:
            lines += [f"  {line}" for line in self.verdict_lines()]
        lines.append(f"  verdict: {'feasible' if self.feasible else 'INFEASIBLE'}")
        return "\n".join(lines)


def _finite(value):
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _range_text(range_m: float) -> str:
    if math.isinf(range_m):
        return f"beyond {RANGE_BRACKET_M[1]:g} m"
    return "none (never closes)" if range_m <= 0 else f"{range_m:.2f} m"


def _pointing_text(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _up(value: float, digits: int = 3) -> float:
    """``value`` rounded up to ``digits`` significant digits (a bound that is safe to quote)."""
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(value)))
    return math.ceil(value * scale - 1e-9) / scale


def _up_or_inf(value: float) -> float:
    """:func:`_up`, infinity kept (a power no range holds)."""
    return value if math.isinf(value) else _up(value)


def _down(value: float, digits: int = 3) -> float:
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(value)))
    return math.floor(value * scale + 1e-9) / scale


def _short_text(db: float) -> str:
    """A shortfall in dB as a verdict says it: one decimal, or two significant digits under
    0.05 dB, so a shortfall never reads 0.0."""
    return f"{db:.1f}" if db >= 0.05 else f"{db:.2g}"


def _db(ratio: float) -> float:
    return 10.0 * math.log10(ratio) if ratio > 0.0 else -math.inf


def _dbm(power_w: float) -> float:
    return _db(power_w / 1e-3)


# --------------------------------------------------------------------------- the budget


class LinkModel:
    """The scenario's link as the run builds it (``build_link``), with the water's c."""

    def __init__(self, s: Scenario) -> None:
        self.scenario = s
        self.link = build_link(s)
        self.attenuation_per_m = s.water.attenuation_at(s.transmitter.wavelength_nm)
        self.rho_aligned = self.link.optics.aligned_fraction()

    def beam_factor(self, distance_m: float, error_rad: float) -> float:
        """The beam's pattern over an aperture at ``error_rad`` off its axis, over on axis."""
        beam, a = self.link.beam, self.link.collecting_radius_m
        on_axis = beam.effective_pattern(1.0, distance_m, a)
        return beam.effective_pattern(math.cos(error_rad), distance_m, a) / on_axis

    def detector_factor(self, error_rad: float) -> float:
        """rho(psi) / rho(0) of the receiver optics at ``error_rad`` off its axis."""
        fraction = self.link.optics.respond(0.0, math.sin(error_rad), math.cos(error_rad))
        return fraction.fraction / self.rho_aligned if self.rho_aligned > 0 else 0.0

    def factors(self, distance_m: float, beam_error_rad: float = 0.0,
                detector_error_rad: float = 0.0) -> list[tuple[str, str, float]]:
        """The optical stages: (name, value, power ratio); their product times the average
        emitted power is the on-state power on the detector (``channel.py``'s equation).
        The water's ratio e^(-c d) underflows to 0 beyond c d of about 745: :meth:`gain_db`
        gives each stage's gain from its logarithm instead."""
        s, link, d = self.scenario, self.link, distance_m
        beam, optics, pd = link.beam, link.optics, link.data_detector
        tx = s.transmitter
        share = (beam.on_axis_intensity_w_sr * optics.aperture_area_m2
                 * beam.effective_pattern(1.0, d, link.collecting_radius_m)
                 / (d * d * beam.power_w))
        c = self.attenuation_per_m
        return [
            ("OOK on-state over average", f"x{OOK_ON_OVER_AVERAGE:g}", OOK_ON_OVER_AVERAGE),
            ("transmit optics", f"{tx.optics_transmittance:g}", beam.power_w / tx.optical_power_w),
            ("geometric and aperture share",
             f"A {optics.aperture_area_m2 * 1e4:.3g} cm^2 at {d:.2f} m", share),
            ("transmitter pointing", f"{math.degrees(beam_error_rad):.3f} deg off the beam",
             self.beam_factor(d, beam_error_rad)),
            ("water", f"c {c:.3g} /m over {d:.2f} m", math.exp(-c * d)),
            ("receive optics (filter)", f"{pd.filter_transmission:g}", pd.filter_transmission),
            ("concentrator", f"gain {pd.concentrator_gain:.3g}", pd.concentrator_gain),
            ("detector fill rho(0)", f"{self.rho_aligned:.3g}", self.rho_aligned),
            ("receiver pointing", f"{math.degrees(detector_error_rad):.3f} deg off axis",
             self.detector_factor(detector_error_rad)),
        ]

    def gain_db(self, name: str, ratio: float, distance_m: float) -> float:
        """A stage's gain (dB): the water's as -10 c d / ln 10 (exact where e^(-c d) has
        underflowed), the others as 10 log10 of their ratio."""
        if name == "water":
            return -10.0 * self.attenuation_per_m * distance_m / math.log(10.0)
        return _db(ratio)

    def received_w(self, distance_m: float, beam_error_rad: float = 0.0,
                   detector_error_rad: float = 0.0) -> float:
        power = self.scenario.transmitter.optical_power_w / OOK_ON_OVER_AVERAGE
        for _, _, ratio in self.factors(distance_m, beam_error_rad, detector_error_rad):
            power *= ratio
        return power

    def sensitivity_w(self) -> float:
        """The on-state power on the detector at which ``Link.data_snr`` meets the SNR the
        target BER needs (bisection in log power: the SNR rises with the power)."""
        link = self.link
        goal = math.log(link.required_snr)
        return math.exp(_bisect(lambda log_p: math.log(link.data_snr(math.exp(log_p))) - goal,
                                math.log(1e-30), math.log(1e3)))

    def budget(self, distance_m: float, beam_error_rad: float = 0.0,
               detector_error_rad: float = 0.0) -> Budget:
        link, pd = self.link, self.link.data_detector
        average = self.scenario.transmitter.optical_power_w / OOK_ON_OVER_AVERAGE
        level = _dbm(average)
        stages = [Stage("average emitted power", f"{average * 1e3:.4g} mW", None, level)]
        for name, value, ratio in self.factors(distance_m, beam_error_rad, detector_error_rad):
            gain = self.gain_db(name, ratio, distance_m)
            level += gain
            stages.append(Stage(name, value, gain, level))
        power = self.received_w(distance_m, beam_error_rad, detector_error_rad)
        # Below the float's range the product is 0 (or loses digits): the level summed in dB
        # is the power then.
        underflows = power < sys.float_info.min
        stages.append(Stage("received power (on-state)", f"{power * 1e6:.4g} uW", None,
                            level if underflows else _dbm(power)))
        stages.append(Stage("responsivity x gain M R", f"{pd.responsivity_a_w:.3g} A/W x "
                            f"{pd.apd_gain:g} at {link.wavelength_nm:g} nm"))
        stages.append(Stage("signal current", f"{pd.amps_per_watt * power:.4g} A"))
        names = ("signal shot", "background shot", "dark shot", "thermal")
        terms = pd.noise_terms_a2(power)
        if pd.amplifier_noise_v_rthz > 0.0:  # the amplifier's e_n named (docs/photodetector.md)
            names += ("amplifier e_n (white)", "amplifier e_n C")
            terms += pd.amplifier_terms_a2()
        if pd.amplifier_current_noise_a_rthz > 0.0:  # and its i_n
            names += ("amplifier i_n",)
            terms += (pd.amplifier_current_a2(),)
        if pd.amplifiers != 1:  # a quadrant receiver: its four amplifiers' noise summed
            n = pd.amplifiers
            terms = terms[:3] + tuple(n * v for v in terms[3:])
            names = names[:3] + tuple(f"{name} ({n} amplifiers)" for name in names[3:])
        total = sum(terms)
        for name, var in zip(names, terms, strict=True):
            stages.append(Stage(f"noise: {name}", f"{var:.3g} A^2 ({100 * var / total:.1f} %)"))
        snr = link.data_snr(power)
        # Where (M R P)^2 is below the float's range the signal is far under the noise
        # floor: SNR = (M R P)^2 / var(0), summed in dB from the received level.
        received_dbm = level if underflows else _dbm(power)
        snr_db = (_db(snr) if snr > 0.0 else 20 * math.log10(pd.amps_per_watt)
                  + 2 * (received_dbm - 30.0) - 10 * math.log10(total))
        required_db = _db(link.required_snr)
        stages.append(Stage("SNR at the bit rate",
                            f"{snr_db:.2f} dB at {link.bit_rate_bps:.4g} b/s"))
        stages.append(Stage("SNR the target BER needs",
                            f"{required_db:.2f} dB (BER {link.target_ber:g}, OOK)"))
        stages.append(Stage("SNR margin (electrical)", f"{snr_db - required_db:+.2f} dB"))
        sensitivity = self.sensitivity_w()
        margin = level - _dbm(sensitivity) if underflows else _db(power / sensitivity)
        stages.append(Stage("sensitivity (on-state)", f"{_dbm(sensitivity):.2f} dBm (average "
                            f"{_dbm(sensitivity / OOK_ON_OVER_AVERAGE):.2f} dBm)"))
        stages.append(Stage("margin to the target BER (optical)", f"{margin:+.2f} dB"))
        return Budget(distance_m, math.degrees(beam_error_rad),
                      math.degrees(detector_error_rad), tuple(stages), power, snr_db,
                      required_db, sensitivity, margin)

    def range_m(self, beam_error_rad: float = 0.0, detector_error_rad: float = 0.0) -> float:
        """The farthest distance (m) where the margin is >= 0 at these pointing errors: 0 if
        it never closes, inf if it closes out to :data:`RANGE_BRACKET_M`'s end."""
        floor = math.log(self.sensitivity_w())

        def excess(d: float) -> float:
            p = self.received_w(d, beam_error_rad, detector_error_rad)
            return math.log(p) - floor if p > 0 else -1e3

        grid = np.geomspace(*RANGE_BRACKET_M, 240)
        values = np.array([excess(float(d)) for d in grid])
        closing = np.flatnonzero(values >= 0)
        if closing.size == 0:
            return 0.0
        last = closing[-1]
        if last == grid.size - 1:
            return math.inf
        return _bisect(lambda d: -excess(d), float(grid[last]), float(grid[last + 1]))


def _bisect(f, lo: float, hi: float, iterations: int = 200) -> float:
    """The root of ``f`` between ``lo`` (f < 0) and ``hi`` (f >= 0) by bisection, to the
    float's resolution (no scipy: the check heads every run, and a plain run imports none of
    scipy.optimize, tests/test_startup.py)."""
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


# --------------------------------------------------------------------------- pointing


def servo_error_deg(gimbal, period_s: float, estimator=None) -> float:
    """The pointing error the servo alone allows (deg): its backlash, one encoder count and
    one velocity unit over a control period. Where the command path compensates
    (``sim/gimbal.py``'s ``compensates`` for the tracker kind of ``estimator``) the backlash
    is taken up on reversals on a model of the gap kept from the commands sent (the play
    operator's own update, so the model is the gap): a count and a unit. Measured by driving
    the servo (``tests/test_check_calibrated22.py``): the output's travel over a period
    within 0.136 deg of the travel wanted with the take-up, at 0.25 and 1 deg of backlash
    (one unit, 0.137 deg); up to 0.746 deg without (check22, 25 Dec 2026)."""
    count = math.degrees(encoder_count_rad(gimbal))
    unit = math.degrees(gimbal.velocity_unit_rad_s) * period_s
    if estimator is not None and compensates(gimbal, estimator):
        return count + unit
    return gimbal.backlash_deg + count + unit


def error_for_loss(factor, margin_db: float, top_rad: float) -> float:
    """The smallest error (rad) in [0, top] where the loss ``factor(error)`` spends
    ``margin_db`` (bisection; ``top`` if it never does, 0 without a margin)."""
    if margin_db <= 0:
        return 0.0
    floor = 10.0 ** (-margin_db / 10.0)
    if factor(top_rad) >= floor:
        return top_rad
    lo, hi = 0.0, top_rad
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if factor(mid) >= floor else (lo, mid)
    return hi


def qpd_linear_deg(qpd_response, half_fov_deg: float) -> float:
    """A quadrant detector's linear range (deg): where abs(qpd) against the pointing error
    (``qpd_response``, of radians) first reaches :data:`SATURATION_LEVEL`, as the supervisor
    reads it; the half field of view if it never does."""
    def excess(theta_deg: float) -> float:
        return abs(qpd_response(math.radians(theta_deg))) - SATURATION_LEVEL

    if excess(half_fov_deg) < 0:
        return half_fov_deg
    return _bisect(excess, 0.0, half_fov_deg)


def view_edge_deg(response, level: float, step_deg: float = VIEW_EDGE_STEP_DEG) -> float:
    """The farthest off-axis angle (deg, out to 90) at which the response (rho / rho(0)) is
    still at least ``level``: the last point of a grid of ``step_deg`` where it is, then
    bisection to the next; 0 if nowhere."""
    grid = np.arange(0.0, 90.0 + step_deg, step_deg)
    seen = [theta for theta in grid if response(float(theta)) >= level]
    if not seen:
        return 0.0
    last = float(max(seen))
    if last >= 90.0:
        return 90.0
    return _bisect(lambda theta: level - response(theta), last, last + step_deg)


def flat_top_deg(response, half_fov_deg: float) -> float:
    """How far off axis (deg) the response stays within :data:`FLAT_RESPONSE` of its peak."""
    if response(half_fov_deg) >= FLAT_RESPONSE:
        return half_fov_deg
    lo, hi = 0.0, half_fov_deg
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if response(mid) >= FLAT_RESPONSE else (lo, mid)
    return lo


def _lens_flat_fraction(optics_config, spot_diameter_m: float) -> float:
    optics = make_receiver(dataclasses.replace(optics_config, spot_diameter_m=spot_diameter_m))
    aligned = optics.aligned_fraction()
    half_deg = math.degrees(optics.half_fov_rad)

    def response(theta_deg: float) -> float:
        t = math.radians(theta_deg)
        return optics.respond(0.0, math.sin(t), math.cos(t)).fraction / aligned

    return flat_top_deg(response, half_deg) / half_deg


def spot_for_slope_m(optics_config, flat_fraction: float = FLAT_TOP_FRACTION
                     ) -> float | None:
    """The smallest blur spot (m) whose response is flat over at most ``flat_fraction`` of
    the half field of view (bisection over the optics' own response); None if no spot up to
    the detector's size does."""
    hi = optics_config.detector_diameter_m
    if flat_fraction <= 0.0 or _lens_flat_fraction(optics_config, hi) > flat_fraction:
        return None
    lo = 1e-7
    for _ in range(40):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if _lens_flat_fraction(optics_config, mid) > flat_fraction \
            else (lo, mid)
    return hi


@dataclass(frozen=True)
class Motion:
    """The bearing rates of a motion-only simulation (deg/s, 95th percentile of the line of
    sight's rate in each gimbal's base frame) and the fixed beam's emission angles."""

    seconds: float
    receiver_rate_deg_s: float
    transmitter_rate_deg_s: float | None  # the transmitter's gimbal, when it has one
    theta_deg: np.ndarray  # the downlink's emission angle, every period
    tilt_deg: np.ndarray  # the receiver's tilt misalignment (its gimbal held), every period
    hull_rate_deg_s: float | None = None  # the fastest roll or pitch of a free hull
    pan_deg: np.ndarray | None = None  # the receiver's pan misalignment (held), every period
    tx_start_off_deg: float | None = None  # a steered transmitter's misalignment at the start
    distance_m: np.ndarray | None = None  # the optical sites' distance (trace d_m), every period
    x1_v: np.ndarray | None = None  # the aligned, unfaded pointing signal (trace x1), every period
    los: np.ndarray | None = None  # the line of sight clear (trace los), every period
    tx_path_m: np.ndarray | None = None  # the transmitter hull's position (N x 3), every period
    rx_path_m: np.ndarray | None = None  # the receiver gimbal's base position (N x 3), every period
    t_s: np.ndarray | None = None  # each period's time (trace t_s)


def _rate_p95(trace, pan: str, tilt: str, period_s: float) -> float:
    p = np.unwrap(trace.column(pan))
    t = trace.column(tilt)
    t = np.zeros_like(p) if np.all(np.isnan(t)) else np.nan_to_num(t)
    rate = np.hypot(np.diff(p), np.diff(t)) / period_s
    return float(np.degrees(np.percentile(rate, 95))) if rate.size else 0.0


def simulate_motion(s: Scenario, world: World | None = None,
                    seconds: float | None = None) -> Motion:
    """The scenario's motion with the gimbals held still (``STILL_GIMBAL``: the still kind,
    no control, scan or search, whatever the run's tracker) for ``seconds`` (None: at most
    :data:`MOTION_CHECK_MAX_S`; at most the run's duration): the rates at which the line of
    sight turns in each gimbal's base frame. The run's own first ``seconds``: built for the
    run's whole duration (the drift, turbulence and bubbles draw their sequences for it) and
    stopped early."""
    from uwoc_mj.runner import Run

    seconds = min(s.duration_s, MOTION_CHECK_MAX_S if seconds is None else seconds)
    period = s.controller.period_s
    ticks = int(math.floor(seconds / period + 1e-9))
    still = s.with_(STILL_GIMBAL)  # no control, no scan, no search, no supervisor's slew
    building = "in building the check's motion simulation (the gimbals held still)"
    try:
        try:
            run = Run(still, world=world, trace_ticks=ticks)
        except ValueError:  # another world (world_key): build its own
            run = Run(still, trace_ticks=ticks)
    except Exception as error:
        failed = kind_failed(error, s, building)
        if failed is None:
            raise
        raise failed from error
    try:
        trace = run.simulate(max_ticks=ticks)
    except Exception as error:
        # run.kind_failure: found before simulate added its note (not shown twice)
        failed = kind_failed(error, s, f"at t = {run.loop.failed_at_s():.3f} s of the check's "
                             "motion simulation (the gimbals held still)", run.kind_failure)
        if failed is None:
            raise
        raise failed from error
    tx_rate = (_rate_p95(trace, "uplink_phi_rad", "uplink_tilt_rad", period)
               if s.topology.tx_steered else None)
    tx_off = None
    if s.topology.tx_steered:
        tilt = trace.column("uplink_tilt_rad")[0] if "tilt" in s.receiver.axes else 0.0
        tx_off = math.degrees(math.hypot(trace.column("uplink_phi_rad")[0],
                                         0.0 if math.isnan(tilt) else tilt))
    return Motion(seconds, _rate_p95(trace, "phi_rad", "tilt_rad", period), tx_rate,
                  np.degrees(trace.column("theta_rad")), np.degrees(trace.column("tilt_rad")),
                  max_hull_rate_deg_s(trace), np.degrees(trace.column("phi_rad")), tx_off,
                  np.asarray(trace.column("d_m"), dtype=float),
                  np.asarray(trace.column("x1"), dtype=float),
                  np.asarray(trace.column("los"), dtype=float) > 0.0,
                  _path(trace, "tx"), _path(trace, "rx"),
                  np.asarray(trace.column("t_s"), dtype=float))


def _path(trace, end: str) -> np.ndarray:
    """(N, 3) the trace's ``tx_*_m`` or ``rx_*_m`` positions, every period."""
    return np.column_stack([np.asarray(trace.column(f"{end}_{axis}_m"), dtype=float)
                            for axis in "xyz"])


# --------------------------------------------------------------------------- the check


def _beam_key(s: Scenario) -> str:
    """The beam's width key (its kind's first ``_deg`` field)."""
    names = [f.name for f in dataclasses.fields(s.transmitter.beam) if f.name.endswith("_deg")]
    return f"transmitter.{names[0]}" if names else "transmitter.beam"


def _fov_keys(s: Scenario) -> str:
    optics = s.receiver.optics
    fields = {f.name for f in dataclasses.fields(optics)}
    keys = [f"receiver.{k}" for k in ("fov_deg", "detector_diameter_m",
                                                    "focal_length_m") if k in fields]
    return " or ".join(keys) or "receiver.optics"


def _start_measurement(world: World):
    """The downlink's noise-free measurement now (``Channel.measure``'s Measurement)."""
    mujoco.mj_forward(world.model, world.data)
    return build_channel(world, beacon=False).measure(0.0, 1.0, np.zeros(4))


def _start_geometry(world: World) -> tuple[float, float, float]:
    """(distance, emission angle, off-axis angle at the detector) of the downlink now."""
    meas = _start_measurement(world)
    return meas.distance_m, meas.theta_rad, meas.off_axis_rad


def _start_pointing_error_deg(s: Scenario, meas) -> float:
    """The receiver's gimbal's pointing axis (the scan stage's offset excluded) off the line
    of sight in the start measurement ``meas`` (:func:`_start_measurement`): pan and tilt
    together on two axes, pan alone on one (the search turns only the axes it controls; the
    tilt a pan-only gimbal leaves has its own verdict)."""
    tilt = meas.phi_tilt_rad if "tilt" in s.receiver.axes else 0.0
    return math.degrees(math.hypot(meas.phi_pan_rad, tilt))


def _sample_change(s: Scenario, beacon: bool) -> str:
    power = "link.beacon_power_w" if beacon else _power_key(s.transmitter)[0]
    offset = s.transmitter.aim_offset_deg
    # A beam yawed away at the start (not a beacon, which leaves its gimbal's axis) is dim
    # for that reason too: say so beside the power.
    aim = ("" if beacon or offset == 0.0 else
           f"; or aim the beam at the receiver (transmitter.aim_offset_deg = {offset:g} turns "
           "it away at the start)")
    if hasattr(s.channel.model, "gain_v_m2"):  # a lumped gain: the light's power is not in it
        return ("set channel.model = \"physical\" (the detector's own signal and noise, with "
                "automatic gain) or raise channel.gain_v_m2 (the lumped gain does not follow "
                f"the light's power, so {power} does not help)" + aim)
    return f"raise {power}, or bring the ends closer" + aim


def _pointing_sample_v(world: World) -> tuple[float, float, float]:
    """(the pointing sample's noise-free signal with the detector aligned at the start
    geometry, the in-view level) in volts, from the run's own pointing channel, and the
    receiver's aligned response rho(0) that turns its x1 into that sample."""
    channel = build_channel(world)
    meas = channel.measure(0.0, 1.0, np.zeros(4))
    return (meas.x1 * channel.rho_aligned,
            world.scenario.metrics.in_view_sigmas * channel.chain.noise_floor_v(),
            channel.rho_aligned)


@dataclass(frozen=True)
class _Link:
    """What the verdicts share: the scenario, its link model and geometry."""

    s: Scenario
    model: LinkModel
    distance_m: float
    period_s: float
    half_angle_deg: float  # the beam's
    half_fov_deg: float
    steered: bool
    duplex: bool
    aligned: Budget
    beam_error_for_margin_deg: float
    held: bool = False  # nothing turns the gimbals (:func:`_gimbals_held`)


def check(scenario, *, motion: bool = True, world: World | None = None,
          motion_s: float | None = None) -> Check:
    """The link-design check of ``scenario`` (a :class:`Scenario`, a shipped scenario's name,
    a .toml path, or a dict in the TOML's shape as ``uwoc_mj.simulate`` takes it): the
    budget, the pointing budget and the verdicts (module docstring).
    ``motion=False`` skips the motion-only simulation and its verdicts, as does a scenario
    shorter than :data:`MOTION_MIN_PERIODS` control periods. ``world``: the compiled world of
    the run the check heads (``World(scenario)``), used instead of a second one and left at
    its start state. ``motion_s``: the motion simulated (None: the run's first
    :data:`MOTION_CHECK_MAX_S`; :data:`MOTION_SIMULATION_S` at the head of a run), at most
    the run."""
    s = _as_scenario(scenario)
    if motion_s is not None and not (math.isfinite(motion_s) and motion_s > 0):
        raise UserInputError(f"--motion-s: expected a number of seconds > 0, got {motion_s!r}")
    try:
        if world is None:
            return _check(s, World(s), motion, motion_s)
        world.rebind(s)
        try:
            return _check(s, world, motion, motion_s)
        finally:
            world.rebind(s).reset()
    except KindFailed:
        raise
    except Exception as error:
        failed = kind_failed(error, s, "while the link-design check built it to probe its scan")
        if failed is None:
            raise
        raise failed from error


def kind_failed(error: BaseException, s: Scenario, when: str,
                failure=None) -> KindFailed | None:
    """A user's kind (a plugin's) whose code raised ``error`` inside the check, ``when``
    ("at t = 0.500 s of ..."), as :class:`KindFailed`: the kind, its plugin, the method, when
    and the line of its code it came out of, the exception, then its traceback from the
    kind's first frame (exit status 3, as a run's); None when it was not a user's kind."""
    from uwoc_mj.runner import kind_failure

    failure = kind_failure(error, s) if failure is None else failure
    if failure is None:
        return None
    said = f"{failure.said(when)}, out of {failure.where}: {type(error).__name__}: {error}"
    return KindFailed(f"{said}; the link-design check could not be made.\n{failure.frames}",
                      summary=said)


def run_record(scenario, world: World | None = None,
               motion_s: float | None = MOTION_SIMULATION_S) -> dict:
    """The check at the head of a run, as the run keeps it (metrics.json's ``"check"``,
    ``outputs/verdicts.py``): :func:`check` on the run's own compiled ``world`` (left at its
    start state), its first ``motion_s`` of motion. A head that finds the link INFEASIBLE on
    a window shorter than ``uwoc-mj check``'s (the whole run, at most
    :data:`MOTION_CHECK_MAX_S`) judges it again on that whole window before it says so: a
    motion may bring the link within after the window (fresh19's s03, a docking approach
    closing at 21.9 s of 70 s: the first 20 s said INFEASIBLE, the whole motion feasible), so
    a refusal is only made on the motion ``uwoc-mj check`` judges, and the two agree on it.
    A check that fails (a user's kind, say) never stops the run: its record says it was
    skipped, and why."""
    try:
        s = _as_scenario(scenario)
        result = check(s, world=world, motion_s=motion_s)
        if (not result.feasible and result.motion_s is not None
                and result.motion_s < min(s.duration_s, MOTION_CHECK_MAX_S)):
            result = check(s, world=world)  # the standalone check's window
        return result.run_record()
    except KindFailed as error:  # a user's kind: what raised, where and when (its summary)
        return kept.skipped(error.summary)
    except Exception as error:  # noqa: BLE001 - the run goes on; the record names it
        return kept.skipped(f"{type(error).__name__}: {error}")


def _check(s: Scenario, world: World, motion: bool, motion_s: float | None = None) -> Check:
    model = LinkModel(s)
    start = _start_measurement(world)  # one measurement: the distance and the pointing
    distance, start_off_deg = start.distance_m, _start_pointing_error_deg(s, start)
    period = s.controller.period_s
    is_steered = s.topology.tx_steered
    # Which servo aims the beam and which the detector, each way.
    rx_servo = math.radians(servo_error_deg(s.receiver.gimbal, period, s.estimator))
    tx_servo = (math.radians(servo_error_deg(s.transmitter.gimbal, period, s.estimator))
                if is_steered else 0.0)
    ways = [(tx_servo, rx_servo)]
    if s.topology.duplex:  # the uplink mirrors: the receiver's gimbal aims its beam
        ways.append((rx_servo, tx_servo))
    aligned = model.budget(distance)
    worst = min((model.budget(distance, b, d) for b, d in ways), key=lambda b: b.margin_db)
    range_aligned = model.range_m()
    range_servo = model.range_m(math.radians(worst.beam_error_deg),
                                math.radians(worst.detector_error_deg))
    link = model.link
    ctx = _Link(s, model, distance, period, math.degrees(link.beam.drawn_half_angle_rad),
                math.degrees(link.optics.half_fov_rad), is_steered, s.topology.duplex,
                aligned, math.degrees(error_for_loss(
                    lambda e: model.beam_factor(distance, e), aligned.margin_db,
                    math.radians(89.0))), _gimbals_held(s))
    pointing = _pointing_table(ctx, world)
    verdicts: list[Verdict] = []
    short = _budget_verdicts(verdicts, s, distance, aligned, worst, range_aligned, range_servo,
                             link)
    _rate_verdict(verdicts, s, link)
    if short is None:
        _amplifier_noise_verdict(verdicts, s, distance, aligned)
    edge_deg, response, unseen = _sample_verdict(verdicts, ctx, world, pointing)
    _saturation_verdict(verdicts, ctx, world)
    blocked_judged = _blocked_verdict(verdicts, ctx, world)
    sight = _start_sight(world)  # before the motion simulation moves the world
    _backlash_verdicts(verdicts, ctx, _LINEAR_KEY in pointing)
    spot_at = len(verdicts)  # its place among them; judged once the motion is known
    _scan_verdict(verdicts, ctx, pointing, edge_deg, response)
    probe_at = len(verdicts)  # judged once the motion is known (a scan held within the margin)
    _fading_verdict(verdicts, s, aligned)
    _jitter_verdict(verdicts, s, aligned, link)
    _detector_size_verdict(verdicts, s)
    _velocity_unit_verdicts(verdicts, ctx, world, pointing)
    _diffraction_verdict(verdicts, s)
    _half_angle_units_verdict(verdicts, s)
    _breaking_verdict(verdicts, s)
    if not ctx.held:  # a tracker's limits: a still gimbal tracks nothing
        _turbulence_verdict(verdicts, s)
        _period_verdict(verdicts, s)
    _unread_verdicts(verdicts, s)
    seconds = min(s.duration_s, MOTION_CHECK_MAX_S if motion_s is None else motion_s)
    if motion and seconds < MOTION_MIN_PERIODS * period:
        pointing[_MOTION_KEY] = (f"not simulated (the run is {s.duration_s:g} s, under "
                                 f"{MOTION_MIN_PERIODS} control periods)")
        motion = False
    m = None
    if motion:
        try:
            m = simulate_motion(s, world, seconds)
        except PhysicsUnstable as error:
            verdicts.append(Verdict(WARNING, f"the motion-only simulation became unstable "
                                    f"({error})", "the run will too: see the message"))
        if m is not None:
            _motion_verdicts(verdicts, ctx, m, pointing, start_off_deg)
            _motion_blocked_verdict(verdicts, ctx, m, pointing, sight, blocked_judged)
            _approach_verdicts(verdicts, ctx, m, pointing, short, range_aligned, unseen)
            _level_follow_verdict(verdicts, ctx, m, pointing)
            _probe_view_verdict(verdicts, ctx, world, m, pointing)
            _fixed_beam_view_verdict(verdicts, ctx, world, m, pointing)
            if unseen is not None:  # the approach may bring it in view: judged there
                edge_deg, response, sample_v = _approach_edge(ctx, world, m, unseen, pointing)
                if edge_deg is not None:
                    _scan_verdict(verdicts, ctx, pointing, edge_deg, response, sample_v)
            if ctx.held and edge_deg is not None:
                _held_view_verdict(verdicts, ctx, m, edge_deg, pointing)
    probe: list[Verdict] = []
    _probe_verdict(probe, ctx, world, m)
    verdicts[probe_at:probe_at] = probe
    spot: list[Verdict] = []
    _spot_verdict(spot, ctx, pointing[_FLAT_KEY], _LINEAR_KEY in pointing, m,
                  servo_error_deg(s.receiver.gimbal, period, s.estimator))
    verdicts[spot_at:spot_at] = spot
    _start_outside_verdicts(verdicts, ctx, world, pointing, m, start_off_deg, edge_deg)
    _fit_after_search_verdict(verdicts, ctx, m, start_off_deg)
    _data_rail_verdict(verdicts, ctx, m)
    return Check(s.name, distance, aligned, worst, range_aligned, range_servo, pointing,
                 tuple(verdicts), None if m is None else m.seconds)


_FLAT_KEY = f"response flat (within {FLAT_RESPONSE:g} of its peak) out to (deg)"
_MOTION_KEY = "bearing rates of the motion"
_EDGE_KEY = "the light in view out to, aligned sample over the in-view level (deg)"
_LINEAR_KEY = f"quadrant detector's linear range (deg; abs(qpd) < {SATURATION_LEVEL:g})"
_SAMPLE_KEY = "pointing sample aligned at the start (V)"
_FASTEST_KEY = (f"the trackers need the bearing rate below (deg/s; "
                f"{FOV_FRACTION_PER_PERIOD:g} half field of view a period)")


def _level_key(s: Scenario) -> str:
    return f"in-view level ({s.metrics.in_view_sigmas:g} noise floors, V)"


def _pointing_table(ctx: _Link, world: World) -> dict:
    """The pointing budget's rows (module docstring), the motion's added later."""
    s, model, period = ctx.s, ctx.model, ctx.period_s
    channel = build_channel(world, beacon=False)
    context = tracker_context(PointingConfig.of(s, s.receiver.gimbal), channel, 1.0)
    response = context.response
    pointing = {
        "beam half-angle (deg)": ctx.half_angle_deg,
        "beam error that spends the aligned margin (deg)": ctx.beam_error_for_margin_deg,
        "receiver half field of view (deg)": ctx.half_fov_deg,
        "detector error that spends the aligned margin (deg)": math.degrees(error_for_loss(
            model.detector_factor, ctx.aligned.margin_db, model.link.optics.half_fov_rad)),
        _FLAT_KEY: flat_top_deg(response, ctx.half_fov_deg),
    }
    if context.qpd_response is not None:
        pointing[_LINEAR_KEY] = qpd_linear_deg(context.qpd_response, ctx.half_fov_deg)
    gimbals = [("receiver", s.receiver.gimbal)] + (
        [("transmitter", s.transmitter.gimbal)] if ctx.steered else [])
    for end, g in gimbals:
        unit_deg_s = math.degrees(g.velocity_unit_rad_s)
        pointing |= {
            f"{end}.gimbal: encoder count (deg)": math.degrees(encoder_count_rad(g)),
            f"{end}.gimbal: velocity unit (deg/s; deg a period)":
                f"{unit_deg_s:.4g}; {unit_deg_s * period:.4g}",
            f"{end}.gimbal: backlash (deg)": (
                f"{g.backlash_deg:g}; compensated (taken up on reversals)"
                if g.backlash_deg and compensates(g, s.estimator) else g.backlash_deg),
            f"{end}.gimbal: servo pointing error bound (deg)": servo_error_deg(g, period,
                                                                              s.estimator),
        }
    pointing[_FASTEST_KEY] = FOV_FRACTION_PER_PERIOD * ctx.half_fov_deg / period
    return pointing


def _receiver_response(s: Scenario, world: World):
    """The receiver's response rho(theta_deg) / rho(0) to the light its tracker reads
    (``tracker_context``'s)."""
    return tracker_context(PointingConfig.of(s, s.receiver.gimbal), build_channel(world),
                           1.0).response


@dataclass(frozen=True)
class _Unseen:
    """A start whose aligned pointing sample is below the in-view level: its verdict, judged
    again along the motion (:func:`_approach_verdicts`)."""

    verdict: Verdict
    rho_aligned: float  # the receiver's aligned response: the sample is x1 times it
    in_view_v: float
    head: str  # the verdict's reason before its conclusion (_NEVER_SEEN)


#: The conclusion of the start's verdict where the light is below the in-view level.
_NEVER_SEEN = "no tracker ever sees the transmitter"


def _sample_verdict(verdicts: list, ctx: _Link, world: World, pointing: dict) -> tuple:
    """The pointing sample aligned at the start against the in-view level; returns how far
    off the detector's axis (deg) the light stays in view (``view_edge_deg`` at the level
    over the sample) and the receiver's response it was found on
    (:func:`_receiver_response`), both None where it is not in view aligned at the start,
    and then an :class:`_Unseen` (else None): this verdict, which the motion may change."""
    s = ctx.s
    sample_v, in_view_v, rho = _pointing_sample_v(world)
    edge_deg = response = None
    if sample_v and sample_v >= in_view_v:
        response = _receiver_response(s, world)
        edge_deg = view_edge_deg(response, in_view_v / sample_v)
        if "tilt" not in s.receiver.axes:  # the tilt a pan-only gimbal leaves is judged on it
            pointing[_EDGE_KEY] = edge_deg
    pointing[_SAMPLE_KEY] = sample_v
    pointing[_level_key(s)] = in_view_v
    unseen = None
    if sample_v < in_view_v:
        light = "beacon's " if s.topology.uses_beacons else ""
        head = (f"the pointing sample aligned at {ctx.distance_m:.2f} m is {sample_v:.3g} V "
                f"of the {light}light, below the in-view level {in_view_v:.3g} V "
                f"({s.metrics.in_view_sigmas:g} noise floors of the {s.channel.model.kind} "
                "chain)")
        verdict = Verdict(INFEASIBLE, f"{head}: {_NEVER_SEEN}", _sample_change(s, bool(light)))
        verdicts.append(verdict)
        unseen = _Unseen(verdict, rho, in_view_v, head)
    return edge_deg, response, unseen


_BRIGHTEST_KEY = "pointing sample aligned, brightest along the motion (V)"
_EDGE_BRIGHTEST_KEY = ("the light in view out to at its brightest along the motion, aligned "
                       "sample over the in-view level (deg)")


def _approach_edge(ctx: _Link, world: World, m: Motion, unseen: _Unseen,
                   pointing: dict) -> tuple:
    """A start out of view (``unseen``) that the motion brings into view: how far off the
    detector's axis the light is in view where it is brightest along the motion (the aligned
    sample x1 rho(0) at its largest with the line of sight clear), the receiver's response
    it was found on and that sample (V); (None, None, None) where it is never in view. The
    verdicts judged on the start's edge (the scan's angles, a held gimbal's view, the
    search's reach) are judged on this one: the light's widest reach, so a verdict on it
    is a lower bound on what the run loses."""
    if m.x1_v is None or m.los is None or m.x1_v.size != m.los.size:
        return None, None, None
    seen = np.nan_to_num(m.x1_v) * unseen.rho_aligned * m.los
    brightest = float(np.max(seen, initial=0.0))
    if brightest < unseen.in_view_v:
        return None, None, None
    response = _receiver_response(ctx.s, world)
    edge_deg = view_edge_deg(response, unseen.in_view_v / brightest)
    pointing[_BRIGHTEST_KEY] = brightest
    pointing[_EDGE_BRIGHTEST_KEY] = edge_deg
    return edge_deg, response, brightest


def _first_s(inside: np.ndarray, m: Motion, period_s: float) -> tuple[float, float]:
    """(the time (s) of the motion's first period where ``inside`` holds, the distance (m)
    there); the motion's trace has one row a control period from t = 0."""
    k = int(np.argmax(inside))
    return k * period_s, float(m.distance_m[k])


def _approach_verdicts(verdicts: list, ctx: _Link, m: Motion, pointing: dict,
                       short: Verdict | None, range_m: float, unseen: _Unseen | None) -> None:
    """A start out of budget (``short``, :func:`_budget_verdicts`) or out of view
    (``unseen``, :func:`_sample_verdict`) judged again along the motion, as the budget is
    judged along it (:func:`_budget_short`): where and when the motion first brings the link
    within, and the share of the motion's periods it is there. The light is in view where
    the line of sight is clear and the aligned sample, x1 rho(0), reaches the in-view level
    (as the run's ``in_view``, the detector aligned); the budget closes where the received
    power, aligned, reaches the sensitivity. Infeasible when outside more than
    :data:`APPROACH_OUT_FRACTION` of the motion, else a warning."""
    s, period = ctx.s, ctx.period_s
    if m.distance_m is None or m.distance_m.size == 0:
        return
    window = _simulated(m, s)
    if short is not None:
        closes = ~_budget_short(ctx, m)
        up = float(np.mean(closes))
        pointing["budget along the motion: time it does not close"] = f"{1.0 - up:.0%}"
        if up > 0.0:
            t_s, d_m = _first_s(closes, m, period)
            reason = (f"{short.reason}; the motion brings it within at {t_s:.1f} s "
                      f"({d_m:.2f} m): the data link up at most {up:.0%} of {window}")
            level = INFEASIBLE if 1.0 - up > APPROACH_OUT_FRACTION else WARNING
            verdicts[verdicts.index(short)] = Verdict(level, reason, short.change)
        else:
            far = float(np.nanmax(m.distance_m))
            near = float(np.nanmin(m.distance_m))
            verdicts[verdicts.index(short)] = Verdict(
                short.level, f"{short.reason}; the motion ({near:.2f}-{far:.2f} m) never "
                f"brings it within {_range_text(range_m)} in {window}", short.change)
    if unseen is not None and m.x1_v is not None and m.x1_v.size == m.distance_m.size:
        seen = m.los & (np.nan_to_num(m.x1_v) * unseen.rho_aligned >= unseen.in_view_v)
        frac = float(np.mean(seen))
        pointing["aligned light in view along the motion: time"] = f"{frac:.0%}"
        old, head = unseen.verdict, unseen.head
        if frac > 0.0:
            t_s, d_m = _first_s(seen, m, period)
            level = INFEASIBLE if 1.0 - frac > APPROACH_OUT_FRACTION else WARNING
            reason = (f"{head}; the motion brings it above at {t_s:.1f} s ({d_m:.2f} m): "
                      f"the trackers see the transmitter at most {frac:.0%} of {window}")
        else:
            level = old.level
            reason = f"{head}, and stays below in {window}: {_NEVER_SEEN}"
        verdicts[verdicts.index(old)] = Verdict(level, reason, old.change)


def _aligned_sample(world: World, beacon: bool):
    """(the channel, its noise-free measurement with the detector aligned at the start
    geometry and a clear line of sight, read until the chain's gain stops changing)."""
    channel = build_channel(world, beacon=beacon)
    aligned = channel.geometry()._replace(cos_off=1.0, clear_fraction=1.0,
                                          response=channel.optics.respond(0.0, 0.0, 1.0))
    zeros = np.zeros(4)
    meas = channel.measure(0.0, 1.0, zeros, geometry=aligned)
    for _ in range(SETTLE_READS):
        gain = meas.gain_v_a
        meas = channel.measure(0.0, 1.0, zeros, geometry=aligned)
        if math.isnan(gain) or meas.gain_v_a == gain:
            break
    return channel, meas


@dataclass(frozen=True)
class _StartOutside:
    """One end's start with its partner outside its field of view."""

    end: str  # "receiver" or "transmitter": whose gimbal
    off_deg: float  # the detector's axis to the line of sight at the start
    search_s: float | None  # when the search first sees that far (None: no search)
    late_s: float | None = None  # a turn of the pattern later: where along it the partner is
    reach_deg: float = 0.0  # the light seen this far off the gimbal's axis (with the scan)


def _start_outside(ctx: _Link, world: World, end: str, off_deg: float, gimbal: Gimbal,
                   seen_deg: float) -> _StartOutside | None:
    """Beyond the half field of view, when the search the run builds for that end
    (``sim/pointing.py``, the gimbal's real rate limit; the ends' optics and trackers are
    alike) first sees as far as ``off_deg``: the light is seen ``seen_deg`` off the
    detector's axis (the response's tail past the half field of view, where the aligned
    sample is that far above the in-view level)."""
    s, period = ctx.s, ctx.period_s
    if off_deg <= ctx.half_fov_deg:
        return None
    if not getattr(s.estimator, "search", False):
        # Held, the gimbal's scan stage still turns the detector off its axis.
        scan = max(probe_deg(s, _tracker_context(s, world, gimbal, period)), default=0.0)
        return _StartOutside(end, off_deg, None, reach_deg=seen_deg + scan)
    context = _tracker_context(s, world, gimbal, period)
    search = make_search(context)
    kind = TRACKERS.of(s.estimator)
    top = getattr(kind, "searches_at_top_speed", False)
    search.start_at([0.0] * context.n_axes, [0.0] * context.n_axes, revisit=False,
                    speed_deg=search.top_speed if top else None)
    fit = (kind.first_light_periods(s.estimator, context.n_axes)
           if getattr(s.estimator, "x0", None) is None else 0)
    # The light is seen once the pattern is seen_deg short of the line of sight: the
    # earliest the search can see the partner.
    periods = fit + search.periods_to_cover(max(0.0, off_deg - seen_deg))
    # Where along that turn (two axes) or that side's next leg (one) the partner lies is not
    # known: it is seen within one more of them.
    turn = (2.0 * math.pi if context.n_axes == 2 else 4.0) * off_deg / search.path_speed
    return _StartOutside(end, off_deg, periods * period, (periods + turn) * period)


def _tracker_context(s: Scenario, world: World, gimbal: Gimbal, period_s: float):
    """The context the run builds the tracker of ``gimbal``'s end from (``sim/pointing.py``),
    at the gimbal's real rate limit (its servo's, where quantised)."""
    limit_rad_s = float(world.model.actuator_ctrlrange[world.ids.act_pan, 1])
    servo = Servo(gimbal, period_s, limit_rad_s)
    if servo.quantised:
        limit_rad_s = servo.rate_limit_rad_s
    return tracker_context(PointingConfig.of(s, gimbal), build_channel(world),
                           math.degrees(limit_rad_s * period_s))


def probe_deg(s: Scenario, context) -> list[float]:
    """The receiver's tracker's scan angles off the gimbal's axis (deg) over the first turn
    of its pattern: the kind's own ``scan_deg`` on a tracker built as the run builds it (its
    first-light cycle's ticks, a fixed sequence's length at least)."""
    kind = TRACKERS.of(s.estimator)
    tracker = kind.from_config(s.estimator, context)
    ticks = max(kind.first_light_periods(s.estimator, context.n_axes),
                len(getattr(s.estimator, "scan_deg", None) or ()), 1)
    return [math.hypot(*tracker.scan_deg(k)) for k in range(ticks)]


def _probe_verdict(verdicts: list, ctx: _Link, world: World, m: Motion | None) -> None:
    """Module docstring: the tracker's scan against the aligned margin, at each end whose
    tracker scans the detector of a data link: the receiver's, and in duplex with a steered
    transmitter the transmitter's too (its scan turns the uplink's detector; the uplink's
    hardware is the downlink's, so its aligned margin is the same). ``m``: the motion, for
    a kind that holds its scan within the margin while its gimbal holds
    (:func:`_held_within_margin`)."""
    s = ctx.s
    if ctx.held or ctx.aligned.margin_db <= 0:  # a still gimbal scans nothing; a budget
        return  # short says so
    _end_probe_verdict(verdicts, ctx, world, "receiver", s.receiver.gimbal, m)
    if ctx.duplex and ctx.steered:
        _end_probe_verdict(verdicts, ctx, world, "transmitter", s.transmitter.gimbal, m)


def _held_within_margin(ctx: _Link, m: Motion | None) -> tuple[float, float] | None:
    """(the motion's largest angle off the held axis, the servo's error bound; deg) where the
    tracker kind keeps its scan within the margin while its gimbal holds
    (``holds_scan_within_margin``: the belief's ``_small_margin_cap_deg``) and the gimbal
    has nothing to follow: the motion (gimbals held) keeps the line of sight within the
    servo's error bound (:func:`servo_error_deg`), no fading (the belief reads the margin
    from its own level, whose reading error the fading widens: the cap then lapses), one way
    (the motion's angles are the receiver's). Where the line of sight moves more the belief
    follows it and its circle is the first-light turn's again: fresh14's s03b (+0.05 dB) swayed
    0.03-0.2 m across its 20 m, up 88-49 % of 30 s, calm 89.3 % (check22). None otherwise, a
    motion not simulated among them."""
    s = ctx.s
    if (m is None or ctx.duplex or s.channel.scintillation_index > 0.0
            or not getattr(TRACKERS.of(s.estimator), "holds_scan_within_margin", False)):
        return None
    swing = held_swing_deg(m)
    bound = servo_error_deg(s.receiver.gimbal, ctx.period_s, s.estimator)
    return (swing, bound) if swing <= bound else None


def _end_probe_verdict(verdicts: list, ctx: _Link, world: World, end: str, gimbal,
                       m: Motion | None = None) -> None:
    """:func:`_probe_verdict` for the tracker on ``end``'s ``gimbal``."""
    s, model, margin = ctx.s, ctx.model, ctx.aligned.margin_db
    angles = probe_deg(s, _tracker_context(s, world, gimbal, ctx.period_s))
    factors = [model.detector_factor(math.radians(a)) for a in angles]
    if not all(f > 0.0 for f in factors):  # dark samples: the fixed scan's verdict judges them
        return
    losses = [-_db(f) for f in factors]
    worst = max(losses, default=0.0)
    if worst <= SCAN_MARGIN_FRACTION * margin:
        return
    widest, over = max(angles), sum(loss > margin for loss in losses)
    keep_db = SCAN_MARGIN_FRACTION * margin
    whose = ("the tracker's scan" if end == "receiver" else
             "the transmitter's tracker's scan on the uplink's detector")
    what = (f"{whose} ({s.estimator.kind}: {len(angles)} samples a turn, up to "
            f"{widest:.3g} deg off the axis) loses up to {worst:.3g} dB on this receiver's "
            f"response, of the {margin:.3g} dB aligned margin"
            + (f": {over} of its {len(angles)} samples lose all of it" if over else
               f": more than {SCAN_MARGIN_FRACTION:g} of it, leaving the servo, the motion and "
               "the noise the rest"))
    tx = s.transmitter
    key = _power_key(tx)[0]
    now_w = tx.average_power_w if tx.average_power_w is not None else tx.optical_power_w
    gain_db = worst / SCAN_MARGIN_FRACTION - margin
    needed_w = _up(now_w * 10.0 ** (gain_db / 10.0)) if gain_db < 100.0 else math.inf
    power = (f"raise {key}" if needed_w > _field_hi(type(tx), key.split(".")[1]) else
             f"raise {key} from {now_w:.3g} W to >= {needed_w:.3g} W (the scan then spends "
             f"{SCAN_MARGIN_FRACTION:g} of the margin)")
    if getattr(s.estimator, "scan_deg", None):
        reach = math.degrees(error_for_loss(model.detector_factor, keep_db,
                                            model.link.optics.half_fov_rad))
        change = (f"keep estimator.scan_deg within {_down(reach):.3g} deg (the sequence scaled "
                  f"by {_down(reach / widest):.3g}), or {power}")
    else:
        change = (f"{power}; the {s.estimator.kind} tracker's scan follows the receiver's "
                  "response (no key sets its amplitude)")
    level = INFEASIBLE if over > SCAN_DOWN_FRACTION * len(angles) else WARNING
    held = _held_within_margin(ctx, m)
    if held is not None:  # the first-light turn spends it; then the circle keeps the margin
        fit_s = TRACKERS.of(s.estimator).first_light_periods(
            s.estimator, len(s.receiver.axes)) * ctx.period_s
        level, what = WARNING, (
            f"{what}; at first light: the motion keeps the line of sight within "
            f"{held[0]:.3g} deg of the held axis (the servo's error bound {held[1]:.3g} deg), "
            f"so the gimbal holds and the {s.estimator.kind} tracker then keeps its circle "
            "within the margin less its reading error: expect the data link down during the "
            f"first-light turn ({fit_s:.3g} s) and wherever that error exceeds the margin "
            "(fresh14's s03b at +0.05 dB: up 89.3 % of 30 s)")
    verdicts.append(Verdict(level, what, change))


#: The share of the motion's in-view periods (the aligned light in view) where the tracker's
#: probe turns the detector beyond the light's in-view edge, from which it is warned of.
PROBE_DARK_WARNING = 0.01


def _probe_view_verdict(verdicts: list, ctx: _Link, world: World, m: Motion,
                        pointing: dict) -> None:
    """The tracker's own probe (:func:`probe_deg`: a circle's radius, the first-light fit's
    turn; a fixed ``scan_deg`` has its own verdict) against the light's in-view edge along
    the motion, on the paper's chain (its lumped gain does not follow the light's power, so a
    strong light's sample can sit a few dB over the in-view level where the data detector
    has tens of dB): over the periods the aligned light is in view (the line of sight clear,
    x1 rho(0) at the level), the share where the probe's widest sample is not (the aligned
    sample under the level over the response there). A warning from
    :data:`PROBE_DARK_WARNING`: those samples are dark, the tracker loses the light where a
    gimbal held on the bearing keeps it. fresh17's s04 (a 1 deg laser 15-17 m away on a
    random walk into a 1.9 deg lens, 40 s): the still gimbal in view 94.0 %, the belief 93.5,
    circular_scan 91.0 (docs/history/trackers.md); check22."""
    s = ctx.s
    if (ctx.held or not _lumped_gain(s) or getattr(s.estimator, "scan_deg", None)
            or m.x1_v is None or m.los is None or m.x1_v.size != m.los.size):
        return
    sample_v, in_view_v, rho = _pointing_sample_v(world)
    if not sample_v or sample_v < in_view_v:  # never in view at the start: its own verdict
        return
    angles = probe_deg(s, _tracker_context(s, world, s.receiver.gimbal, ctx.period_s))
    widest = max(angles, default=0.0)
    response = _receiver_response(s, world)
    reach = response(widest)
    if not widest or reach <= 0.0:
        return
    seen = np.nan_to_num(m.x1_v) * rho * m.los
    lit = seen >= in_view_v
    if not lit.any():
        return
    dark = lit & (seen * reach < in_view_v)
    share = float(dark.sum() / lit.sum())
    if share < PROBE_DARK_WARNING:
        return
    first = float(np.argmax(dark)) * ctx.period_s
    dimmest = float(np.min(seen[lit]))
    needed = in_view_v / reach
    reason = (f"the tracker's probe ({s.estimator.kind}: up to {widest:.3g} deg off the axis, "
              f"where the response is {reach:.3g} of its peak) turns the detector beyond the "
              f"light's in-view edge at {share:.0%} of the periods the aligned light is in "
              f"view in {_simulated(m, s)}, from {first:.1f} s: the aligned pointing "
              f"sample falls to {dimmest:.3g} V against the {in_view_v:.3g} V level (the "
              f"probe needs {needed:.3g} V); the paper's chain's lumped gain does not follow "
              "the light's power: expect the tracker to lose the light there where a gimbal "
              "held on the bearing keeps it")
    change = ('set channel.model = "physical" (the detector\'s own signal and noise, with '
              f"automatic gain) or raise channel.gain_v_m2 by {needed / dimmest:.3g}x")
    verdicts.append(Verdict(WARNING, reason, change))


def _fixed_beam_view_verdict(verdicts: list, ctx: _Link, world: World, m: Motion,
                             pointing: dict) -> None:
    """A beam fixed to the hull, in view at the start, that the motion turns so far off the
    receiver that the aligned pointing sample (x1 rho(0), the emission angle and distance of
    each period: the trace's x1 with the detector aligned) falls under the in-view level: no
    tracker sees the transmitter then, however well it points, while the data margin (its
    own verdict) may still have decibels to spare; judged where the sample leaves the level
    nearer the beam's axis than the margin is spent (beyond, the margin's verdict binds: the
    data link is down there anyway). Infeasible when out of view more than
    :data:`FIXED_BEAM_OFF_FRACTION` of the motion, else a warning. The angle named is where
    the sample reaches the level at the start distance; the width advised holds the sample
    at the level out to the motion's widest angle on the paper's chain (its lumped gain keeps
    the sample in proportion to the received power). fresh19's s14 (finding F4): a 1 deg
    laser 40 m away on a hull moving sideways, the sample 0.193 V against 0.158 V: in view
    out to 0.32 deg, 11 % of the motion (the still gimbal's run in view 11.3 %); check23.
    On the paper's chain only: its lumped gain is fixed, so its in-view level is one number.
    The physical chain's automatic gain moves its noise floor, and so the level, with the
    light (``benchmarks/zoo.py``'s ``aligned_light`` follows it period by period); judged at
    the start's level it refused a zoo link lit all run and held in view 0.997
    (tests/test_check_head_window.py), so that chain is left to the margin's verdict."""
    s = ctx.s
    if (not _lumped_gain(s) or ctx.steered or m.x1_v is None or m.los is None
            or m.x1_v.size != m.los.size or m.x1_v.size == 0 or m.theta_deg is None):
        return
    sample_v, in_view_v, rho = _pointing_sample_v(world)
    if not sample_v or sample_v < in_view_v:  # out of view at the start: its own verdict
        return
    # Dim where the line of sight is clear (an obstacle's shadow is its own verdict's).
    out = float(np.mean(m.los & (np.nan_to_num(m.x1_v) * rho < in_view_v)))
    over_db = 10.0 * math.log10(sample_v / in_view_v)
    edge = math.degrees(error_for_loss(lambda e: ctx.model.beam_factor(ctx.distance_m, e),
                                       over_db, math.radians(89.0)))
    pointing[_FIXED_VIEW_KEY] = edge
    pointing["fixed beam: time the aligned sample is under the in-view level, the line of "
             "sight clear"] = f"{out:.0%}"
    if out <= 0.0 or edge >= ctx.beam_error_for_margin_deg:  # the margin's verdict binds
        return
    change = f"steer it (transmitter.steering = \"gimbal\") or widen {_beam_key(s)}"
    widest = float(np.nanmax(m.theta_deg))
    wide = (_beam_width_for(ctx, widest, _view_spent(ctx, sample_v, in_view_v))
            if _lumped_gain(s) else None)
    if wide is not None:
        change += (f" from {getattr(s.transmitter.beam, _beam_key(s).split('.')[-1]):g} to "
                   f">= {wide:.3g} deg (its sample then at the in-view level no nearer than "
                   "the motion's widest angle)")
    elif _lumped_gain(s):
        change += (f" (no width within its range holds the sample at the level out to the "
                   f"motion's widest {widest:.2f} deg)")
    seen_v = np.nan_to_num(m.x1_v) * rho * m.los
    half_v = float(np.quantile(seen_v, FIXED_BEAM_OFF_FRACTION))
    if _lumped_gain(s):
        by = (f" by >= {in_view_v / half_v:.3g}x (the aligned sample at the level "
              f"{1.0 - FIXED_BEAM_OFF_FRACTION:.0%} of the motion; "
              if 0.0 < half_v < in_view_v else " (")
        change += (f", or raise channel.gain_v_m2{by}the lumped gain does not follow the "
                   "light's power)")
    reason = (f"the beam is fixed to the hull and its pointing sample, aligned "
              f"{sample_v:.3g} V at the start, only {over_db:.2f} dB over the in-view level "
              f"{in_view_v:.3g} V, falls under it beyond {edge:.2f} deg off the beam (the "
              f"margin lasts to {ctx.beam_error_for_margin_deg:.2f} deg): the motion "
              f"(up to {widest:.2f} deg) turns it beyond, the line of sight clear, "
              f"{out:.0%} of {_simulated(m, s)}: no tracker sees the transmitter then and "
              "the data link is down, however well the receiver points")
    level = INFEASIBLE if out > FIXED_BEAM_OFF_FRACTION else WARNING
    verdicts.append(Verdict(level, reason, change))


def _lumped_gain(s: Scenario) -> bool:
    """Whether the scenario's signal chain is eq. 4's lumped gain (the paper's, or a kind
    built on it: ``point_receiver`` in its registry's class): one fixed gain per unit of the
    beam's pattern, so its pointing sample keeps in proportion to the received power and its
    in-view level is one number, where an automatic gain moves both with the light."""
    return bool(CHAINS.of(s.channel.model).point_receiver)


def _view_spent(ctx: _Link, sample_v: float, in_view_v: float):
    """For :func:`_beam_width_for`: the angle (deg) where a beam of the width a model has
    brings the aligned pointing sample, in proportion to the received power (the paper's
    lumped gain), down to the in-view level at the link's distance."""
    d = ctx.distance_m
    base_w = ctx.model.received_w(d)

    def spent(model: LinkModel) -> float:
        over_db = 10.0 * math.log10(sample_v * model.received_w(d) / base_w / in_view_v)
        return math.degrees(error_for_loss(lambda e: model.beam_factor(d, e), over_db,
                                           math.radians(89.0)))

    return spent


_FIXED_VIEW_KEY = "fixed beam: the aligned sample over the in-view level out to (deg)"


#: The share of the half field of view the line of sight may move (95th percentile rate)
#: over the first-light turn after a search before it is warned of.
FIT_SWEEP_FRACTION = 1.0


def _fit_after_search_verdict(verdicts: list, ctx: _Link, m: Motion | None,
                              off_deg: float) -> None:
    """A receiver started outside its field of view (``off_deg`` beyond the half field of
    view) on a motion whose line of sight moves (95th percentile) more than
    :data:`FIT_SWEEP_FRACTION` of the half field of view over the first-light turn that
    follows the search (the kind's ``first_light_periods``): a warning, the turn may lose the
    light the search found. The zoo's sways with the belief (check22; tune half and seed 2027,
    123 cases, the rate from a 20 s motion): all 111 under the fraction held; at or over it,
    started inside 4 of 4 held, started outside 5 of 7 (in view 0.917-0.958), 2 not (seed
    2027's 90 at 0.892, 174 at 0.777: found at 4.7 s, lost at 5.3 s with the gimbal still
    while the line of sight moved 1.5 deg). The advice names the control period that brings
    the turn within the fraction."""
    s = ctx.s
    if ctx.held or m is None or off_deg <= ctx.half_fov_deg:
        return
    periods = TRACKERS.of(s.estimator).first_light_periods(s.estimator, len(s.receiver.axes))
    turn_s = periods * ctx.period_s
    swept = m.receiver_rate_deg_s * turn_s
    if not periods or swept < FIT_SWEEP_FRACTION * ctx.half_fov_deg:
        return
    dt = s.physics.timestep_s  # whole physics timesteps, as the other period advice
    period = math.floor(FIT_SWEEP_FRACTION * ctx.half_fov_deg
                        / (m.receiver_rate_deg_s * periods) / dt + 1e-9) * dt
    verdicts.append(Verdict(
        WARNING, f"the receiver's gimbal starts outside its {ctx.half_fov_deg:.3g} deg half "
        f"field of view and the line of sight moves {m.receiver_rate_deg_s:.3g} deg/s (95th "
        f"percentile, {_simulated(m, s)}): {swept:.3g} deg over the {s.estimator.kind} "
        f"tracker's first-light turn ({periods} periods, {turn_s:.3g} s) after the search "
        "finds it: the turn may lose the light it found (zoo sways so: 2 of 7 lost)",
        f"shorten controller.period_s to <= {_down(period):.3g} s (the turn then within "
        f"the half field of view), or widen the field of view ({_fov_keys(s)})"))


def _start_outside_verdicts(verdicts: list, ctx: _Link, world: World, pointing: dict,
                            m: Motion | None, off_deg: float, edge_deg: float | None) -> None:
    """Module docstring: a start outside the field of view, and how long the search takes;
    the receiver's ``off_deg`` from the start geometry, a steered transmitter's from the
    motion's first period. The light is seen out to ``edge_deg`` off the receiver's
    detector's axis (``_sample_verdict``'s), at least the half field of view."""
    pointing["the gimbal's pointing axis off the line of sight at the start (deg)"] = off_deg
    seen_deg = ctx.half_fov_deg if edge_deg is None else max(ctx.half_fov_deg, edge_deg)
    pointing["the light in view out to, off the detector's axis (deg)"] = seen_deg
    starts = [_start_outside(ctx, world, "receiver", off_deg, ctx.s.receiver.gimbal,
                             seen_deg)]
    if m is not None and m.tx_start_off_deg is not None:
        pointing["the transmitter's gimbal off the line of sight at the start (deg)"] = \
            m.tx_start_off_deg
        # The beacon's tail at the transmitter is not reckoned: its half field of view.
        starts.append(_start_outside(ctx, world, "transmitter", m.tx_start_off_deg,
                                     ctx.s.transmitter.gimbal, ctx.half_fov_deg))
    for start in starts:
        if start is not None:
            if start.search_s is not None:
                pointing[f"the {start.end}'s search first sees that far, at the earliest, "
                         "after (s)"] = start.search_s
            _start_outside_verdict(verdicts, ctx, start, m)


def _start_outside_verdict(verdicts: list, ctx: _Link, start: _StartOutside,
                           m: Motion | None) -> None:
    s, end = ctx.s, start.end
    partner = "receiver" if end == "transmitter" else "transmitter"
    what = (f"the {end}'s gimbal starts {start.off_deg:.1f} deg off the line of sight, "
            f"outside its {ctx.half_fov_deg:.2f} deg half field of view")
    aim = (f"start the gimbal nearer ({end}.initial_pan_deg, initial_tilt_deg) or widen the "
           f"field of view ({_fov_keys(s)})")
    if start.search_s is None:
        change = f"set estimator.search = true, or {aim}"
        unsearched = f"{what}, and the tracker does not search (estimator.search = false)"
        # The light is seen out to reach_deg off the held gimbal's axis (the response's
        # tail past the half field of view, and the scan's widest offset): the gimbal held
        # sees its partner once the motion brings it that near.
        held = m is not None and end == "receiver" and not np.any(
            np.hypot(m.pan_deg, np.nan_to_num(m.tilt_deg)) <= start.reach_deg)
        if held:
            verdicts.append(Verdict(
                INFEASIBLE, f"{unsearched}: the motion (the gimbal held) never brings the "
                f"{partner} into view in {_simulated(m, s)}", change))
            return
        verdicts.append(Verdict(
            WARNING, f"{unsearched}: it sees the {partner} only when the motion brings it "
            "into view", change))
        return
    planned = (f"{what}: its search's pattern first sees that far {start.search_s:.1f}-"
               f"{start.late_s:.1f} s after the start (within a turn of it)")
    if start.search_s > SEARCH_PLAN_SLACK * s.duration_s:
        verdicts.append(Verdict(
            INFEASIBLE, f"{planned}, past the run's {s.duration_s:g} s: the {partner} is not "
            "found in this run", f"lengthen duration_s beyond {start.search_s:.0f} s, or {aim}"))
        return
    verdicts.append(Verdict(
        WARNING, f"{planned}, {start.search_s / s.duration_s:.0%}-"
        f"{min(1.0, start.late_s / s.duration_s):.0%} of the run: out of view about that long",
        aim))


def _saturation_verdict(verdicts: list, ctx: _Link, world: World) -> None:
    """The pointing sample (and, beside a beacon, the data detector's) aligned: clipped by
    its ADC, no tracker takes it and the data link is down as saturated."""
    s = ctx.s
    chain = s.channel.model
    lights = [("beacon's ", True), ("", False)] if s.topology.uses_beacons else [("", False)]
    for light, beacon in lights:
        channel, meas = _aligned_sample(world, beacon)
        if not meas.saturated:
            continue
        shares = channel.optics.respond(0.0, 0.0, 1.0).quadrants
        largest = meas.x1 * max(shares) if channel.quadrant else meas.signal_v
        adc_v = largest * meas.gain_v_a / chain.transimpedance_v_a  # at the ADC, unclipped
        fixed = chain.fixed_gain
        if fixed:
            why = f"at the fixed transimpedance {meas.gain_v_a:g} V/A"
            change = (f"set channel.gain_control = \"auto\", lower "
                      f"channel.transimpedance_v_a to about "
                      f"{meas.gain_v_a * AGC_TARGET * chain.adc_full_scale_v / adc_v:.3g} V/A "
                      f"(the level at {AGC_TARGET:.0%} of full scale, where the automatic gain "
                      "puts it), or raise channel.adc_full_scale_v")
        else:
            why = (f"even at the automatic gain's lowest transimpedance "
                   f"{meas.gain_v_a:g} V/A")
            power = "link.beacon_power_w" if beacon else _power_key_text(s.transmitter)
            change = (f"lower {power}, lengthen the link, or raise "
                      "channel.adc_full_scale_v")
        verdicts.append(Verdict(
            INFEASIBLE, f"the {light}light aligned at {ctx.distance_m:.2f} m clips the ADC: "
            f"{adc_v:.3g} V {why} against its +-{chain.adc_full_scale_v:g} V full scale; a "
            "clipped sample is never taken by a tracker and the data link is down "
            "(saturated) whenever the receiver points at the transmitter", change))


def _data_rail_verdict(verdicts: list, ctx: _Link, m: Motion | None) -> None:
    """The data receiver's amplifier (``Link.saturation_power_w``, ``optics/link.py``) against
    the light aligned at the link's closest range: the start's distance, or the nearest over
    the motion-only simulation. Infeasible when the aligned light at the start puts the
    amplifier's output at its swing (the data link down, saturated, whenever the ends are
    aligned); a warning when only the motion's nearest approach does (the share of its
    periods that close given). The advice: the transmitter's power, the load, or the
    swing that fits at that range."""
    s, model, link = ctx.s, ctx.model, ctx.model.link
    rail_w = link.saturation_power_w
    if math.isinf(rail_w):
        return
    distances = None if m is None or m.distance_m is None else m.distance_m[
        np.isfinite(m.distance_m)]
    nearest = ctx.distance_m if distances is None or distances.size == 0 else min(
        ctx.distance_m, float(np.min(distances)))
    power = model.received_w(nearest)
    if power < rail_w:
        _quadrant_rail_verdict(verdicts, ctx, nearest, power)
        return
    pd, det = link.data_detector, s.receiver.detector
    load, swing = det.load_ohm, link.amplifier_swing_v
    standing = link.rail_spread * (pd.amps_per_watt * pd.background_power_w
                                   + pd.apd_gain * pd.dark_current_a)
    current = pd.amps_per_watt * power * link.rail_share + standing  # the largest amplifier's
    at_start = model.received_w(ctx.distance_m) >= rail_w
    where = (f"aligned at {ctx.distance_m:.2f} m" if at_start else
             f"aligned at {nearest:.2f} m, the nearest the motion brings the ends (aligned, "
             f"the light reaches the rail in {_share_within(distances, model, rail_w)} of "
             "its periods)")
    what = (f"the data receiver's amplifier saturates {where}: {power * 1e3:.3g} mW on the "
            f"detector gives {current * 1e3:.3g} mA"
            + (" on its largest quadrant" if link.rail_share < 1.0 else "")
            + f", {current * load:.3g} V across "
            f"receiver.detector.load_ohm = {load:g} Ohm against its {swing:g} V output swing "
            f"(receiver.detector.amplifier_swing_v; "
            + (f"it saturates from {rail_w * 1e3:.3g} mW): " if rail_w > 0.0 else
               "it saturates with no signal at all): ")
            + "the data link is down (saturated) whatever its SNR")
    key = _power_key(s.transmitter)[0]
    tx = s.transmitter
    now_w = tx.average_power_w if tx.average_power_w is not None else tx.optical_power_w
    if standing * load >= swing or not rail_w > 0.0:  # the background's (or dark) DC alone:
        # no power fits (the rail at 0 W: no power that fits to round to three digits)
        change = (f"lower receiver.detector.load_ohm to < {_down(swing / current):.3g} Ohm or "
                  f"raise receiver.detector.amplifier_swing_v above {_up(current * load):.3g} V "
                  "(the background's DC alone reaches the swing: "
                  f"{standing * load:.3g} V; or let in less of it)")
    else:
        change = (f"lower {key} from {now_w:.3g} W to < {_down(now_w * rail_w / power):.3g} W, "
                  f"or receiver.detector.load_ohm to < {_down(swing / current):.3g} Ohm (more "
                  "thermal noise, a wider bandwidth), or raise "
                  f"receiver.detector.amplifier_swing_v above {_up(current * load):.3g} V")
    verdicts.append(Verdict(INFEASIBLE if at_start else WARNING, what, change))


def _quadrant_rail_verdict(verdicts: list, ctx: _Link, nearest_m: float, power_w: float
                           ) -> None:
    """A quadrant receiver whose centred spot keeps its largest quadrant's data amplifier
    under the rail at the link's closest range (``power_w`` aligned there) but whose spot
    off centre does not (``Link.quadrant_saturates``): a warning naming the pointing error
    from which it saturates, the spot's largest share (1 + D(t)) / 4 on one axis (to a half),
    ((1 + D(t)) / 2)^2 on both at once (to the whole spot), D the half difference of a spot t
    of its radius off a split line (``receivers.half_difference``)."""
    link = ctx.model.link
    if link.rail_share >= 1.0 or not power_w > 0.0:
        return
    needed = link.rail_share * link.saturation_power_w / power_w  # the share at the rail
    if needed > 1.0:  # even the whole spot on one quadrant stays under it
        return
    one_axis = needed <= 0.5
    target = 4.0 * needed - 1.0 if one_axis else 2.0 * math.sqrt(needed) - 1.0
    lo, hi = 0.0, 1.0  # D rises from 0 to 1 over t in [0, 1]: bisection
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if half_difference(mid, 1.0) < target:
            lo = mid
        else:
            hi = mid
    optics = link.optics
    error_deg = math.degrees(math.atan(hi * optics.spot_radius_m / optics.focal_m))
    where = ("on one axis" if one_axis else "on both axes at once (the spot towards one "
             "quadrant)")
    verdicts.append(Verdict(
        WARNING, f"the data receiver's largest quadrant saturates off centre: at "
        f"{nearest_m:.2f} m the centred spot puts {link.rail_share:.0%} of the "
        f"{power_w * 1e3:.3g} mW on each quadrant, under the rail's "
        f"{link.saturation_power_w * 1e3:.3g} mW, but a pointing error of {error_deg:.2f} deg "
        f"{where} puts {needed:.0%} of it on one quadrant, whose amplifier is then at its "
        "output swing (receiver.detector.amplifier_swing_v): the data link is down "
        "(saturated) while the pointing is that far off",
        f"lower {_power_key(ctx.s.transmitter)[0]} below {needed:.2f} of its value for no "
        "pointing error to reach it, or receiver.detector.load_ohm likewise"))


def _share_within(distances: np.ndarray, model: LinkModel, rail_w: float) -> str:
    """The share of the motion's periods whose aligned light reaches ``rail_w``."""
    close = [model.received_w(float(d)) >= rail_w for d in distances]
    return f"{np.mean(close):.0%}"


def _stays(obstacle, duration_s: float) -> bool:
    """True if ``obstacle`` is where it starts for the whole run: present from the start,
    never gone, not moving, and massless (a box that collides can be pushed)."""
    gone_s = obstacle.disappear_s
    return (obstacle.appear_s <= 0.0 and (gone_s is None or gone_s >= duration_s)
            and not any(obstacle.velocity_m_s) and not obstacle.collides)


def _blocked_verdict(verdicts: list, ctx: _Link, world: World) -> bool:
    """The downlink's line of sight at the start geometry, ray-cast in the run's own world:
    blocked there by obstacles that stay for the whole run, no light ever reaches the
    detector (infeasible); blocked by something that moves or goes, a warning. True when a
    verdict of its blockage was given (the motion's own is then not:
    :func:`_motion_blocked_verdict`)."""
    s = ctx.s
    if build_channel(world, beacon=False).measure(0.0, 1.0, np.zeros(4)).los:
        return _later_blocked_verdict(verdicts, s, world, ctx.model.link.beam.source_radius_m)
    present = [i for i, o in enumerate(s.obstacles) if o.appear_s <= 0.0]
    names = _obstacle_names(present) or "the robots or the seabed"
    if present and all(_stays(s.obstacles[i], s.duration_s) for i in present):
        verdicts.append(Verdict(
            INFEASIBLE, f"the line of sight is blocked at the start by {names}, present and "
            f"still for the whole {s.duration_s:g} s: no light reaches the detector",
            "move or shrink it (position_m, half_size_m), or set its disappear_s"))
    else:
        verdicts.append(Verdict(
            WARNING, f"the line of sight is blocked at the start (by {names}): nothing is "
            "in view until it clears", "the budget and the pointing sample above assume it "
            "clear"))
    return True


def _segment_hits_boxes(a: np.ndarray, b: np.ndarray, centres: np.ndarray,
                        half: np.ndarray) -> np.ndarray:
    """Whether the segment from ``a`` to ``b`` meets each axis-aligned box (slab test):
    every argument (..., 3), broadcast together (one segment against many boxes, or one
    segment a row against its box), the result their leading shape."""
    a, b, centres, half = np.broadcast_arrays(*(np.asarray(x, dtype=float)
                                               for x in (a, b, centres, half)))
    lo, hi = np.zeros(a.shape[:-1]), np.ones(a.shape[:-1])
    inside = np.ones(a.shape[:-1], dtype=bool)
    for i in range(3):
        step = b[..., i] - a[..., i]
        low, high = centres[..., i] - half[..., i], centres[..., i] + half[..., i]
        flat = step == 0.0  # parallel to the slab: inside it or never
        inside &= ~flat | ((low <= a[..., i]) & (a[..., i] <= high))
        safe = np.where(flat, 1.0, step)
        t0, t1 = (low - a[..., i]) / safe, (high - a[..., i]) / safe
        lo = np.where(flat, lo, np.maximum(lo, np.minimum(t0, t1)))
        hi = np.where(flat, hi, np.minimum(hi, np.maximum(t0, t1)))
    return inside & (lo <= hi)


def _blocking(s: Scenario, a: np.ndarray, b: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(obstacles, times) whether each obstacle, where ``sim/occluders.py`` puts it at each
    time (absent before appear_s and from disappear_s, moving at velocity_m_s from its
    position_m), stands in the segment from ``a`` to ``b``."""
    hit = np.zeros((len(s.obstacles), times.size), dtype=bool)
    for k, o in enumerate(s.obstacles):
        present, centres = obstacle_track(o, times)
        if not present.any():
            continue
        half = np.asarray(o.half_size_m)
        if not any(o.velocity_m_s):  # still: one test for all its times
            if _segment_hits_boxes(a, b, centres[:1], half[None])[0]:
                hit[k] = present
            continue
        hit[k] = present & _segment_hits_boxes(a, b, centres, half[None, :])
    return hit


def _obstacle_names(indices: list[int]) -> str:
    names = ", ".join(f"obstacles[{i}]" for i in indices[:NAMED_OBSTACLES])
    more = len(indices) - NAMED_OBSTACLES
    return names + (f" and {more} more" if more > 0 else "")


def _aperture_segments(s: Scenario, world: World, source_radius_m: float
                       ) -> list[tuple[np.ndarray, np.ndarray]]:
    """The channel's rays at the start geometry as segments (``optics/channel.py``): the
    line from the photodiode to the LED, and with ``channel.aperture_radius_m`` > 0 the
    six of the ring at 3/4 of the aperture's radius, each ending on the source's aperture
    (the LED plus k times its start's offset, k = source radius / aperture radius)."""
    ids, data = world.ids, world.data
    a = data.site_xpos[ids.rx_photodiode_site].copy()
    b = data.site_xpos[ids.tx_led_site].copy()
    radius = s.channel.aperture_radius_m
    segments = [(a, b)]
    if radius > 0.0:
        pm = data.site_xmat[ids.rx_photodiode_site]
        k = source_radius_m / radius
        for angle in np.arange(6) * (math.pi / 3):
            offset = 0.75 * radius * (math.cos(angle) * pm[0::3] + math.sin(angle) * pm[1::3])
            segments.append((a + offset, b + k * offset))
    return segments


def _later_blocked_verdict(verdicts: list, s: Scenario, world: World,
                           source_radius_m: float = 0.0) -> bool:
    """The obstacles where the scenario puts them over the run (``sim/occluders.py``; at
    most :data:`BLOCKED_SAMPLES` instants, one a control period), against the start
    geometry's line of sight, clear at the start: blocked more than
    :data:`BLOCKED_FRACTION` of the run, infeasible; blocked from some time to the end, a
    warning. With an aperture (``channel.aperture_radius_m`` > 0) the line of sight is the
    channel's seven rays and blocked where all seven are; obstacles that cover only some of
    them more than :data:`BLOCKED_FRACTION` of the run dim the light (a warning). True when
    the line was found blocked (the dimmed light is not)."""
    if not s.obstacles:
        return False
    period = s.controller.period_s
    count = min(BLOCKED_SAMPLES, max(1, int(s.duration_s / period)))
    times = np.arange(count) * (s.duration_s / count)
    # (rays, obstacles, times): each ray against each obstacle
    rays = np.stack([_blocking(s, a, b, times)
                     for a, b in _aperture_segments(s, world, source_radius_m)])
    ray_blocked = rays.any(axis=1)  # (rays, times)
    blocked = ray_blocked.all(axis=0)
    hit = rays.any(axis=0) & blocked[None, :]  # the obstacles where the light is cut
    share = float(blocked.mean())
    named = [int(i) for i in np.flatnonzero(hit.any(axis=1))]
    if share <= BLOCKED_FRACTION and not blocked[-1]:
        _dimmed_verdict(verdicts, rays, ray_blocked)
        return False
    names = _obstacle_names(named) + (" stands" if len(named) == 1 else " stand")
    them, their = ("it", "its") if len(named) == 1 else ("them", "their")
    if share > BLOCKED_FRACTION:
        verdicts.append(Verdict(
            INFEASIBLE, f"{names} in the line of sight (at the start geometry) "
            f"{share:.0%} of the {s.duration_s:g} s: no light reaches the detector then",
            f"move or shrink {them} (position_m, half_size_m, velocity_m_s), or set {their} "
            "appear_s and disappear_s"))
    elif blocked[-1]:  # named: what stands there from then on; the share: of that stretch
        clear = np.flatnonzero(~blocked)
        first = int(clear[-1]) + 1 if clear.size else 0
        tail = [int(i) for i in np.flatnonzero(hit[:, first:].any(axis=1))]
        names = _obstacle_names(tail) + (" stands" if len(tail) == 1 else " stand")
        them, their = ("it", "its") if len(tail) == 1 else ("them", "their")
        tail_share = (count - first) / count
        besides = (f"; blocked {share:.0%} of the run in all" if share > tail_share + 1e-12
                   else "")
        verdicts.append(Verdict(
            WARNING, f"{names} in the line of sight (at the start geometry) from "
            f"{times[first]:g} s to the end of the run ({tail_share:.0%} of it{besides}): "
            "nothing is in view after", f"move or shrink {them}, or set {their} disappear_s"))
    return True


def _dimmed_verdict(verdicts: list, rays: np.ndarray, ray_blocked: np.ndarray) -> None:
    """Obstacles that cover some of the aperture's seven rays (never all) more than
    :data:`BLOCKED_FRACTION` of the run: the signal is scaled by the clear fraction
    (``optics/channel.py``), a warning with the mean clear fraction while they do."""
    partly = ray_blocked.any(axis=0)
    share = float(partly.mean())
    if share <= BLOCKED_FRACTION:
        return
    clear = 1.0 - ray_blocked[:, partly].mean(axis=0)
    named = [int(i) for i in np.flatnonzero(rays[:, :, partly].any(axis=(0, 2)))]
    names = _obstacle_names(named) + (" covers" if len(named) == 1 else " cover")
    verdicts.append(Verdict(
        WARNING, f"{names} part of the aperture's rays (channel.aperture_radius_m; at the "
        f"start geometry) {share:.0%} of the run: the light is dimmed to {clear.mean():.2f} "
        f"of its clear level then (at least {clear.min():.2f}), which the budget above does "
        "not count", "keep that much margin, or move or shrink them"))


def _start_sight(world: World) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(the photodiode, the LED, the transmitter's hull, the receiver gimbal's base) at the
    start geometry, as the trace records the hulls (``sim/loop.py``: ``tx_body``,
    ``rx_gimbal_body``): :func:`_motion_segments` moves the line of sight with them."""
    ids, data = world.ids, world.data
    return (data.site_xpos[ids.rx_photodiode_site].copy(),
            data.site_xpos[ids.tx_led_site].copy(), data.xpos[ids.tx_body].copy(),
            data.xpos[ids.rx_gimbal_body].copy())


def _motion_segments(m: Motion, sight) -> tuple[np.ndarray, np.ndarray] | None:
    """(N, 3) each period's line of sight, the start's carried by each hull's displacement
    (a translation: a sway's or a walk's; the hulls' turning is left out, so it names what
    stands in the line, the run's own ``los`` says when it is cut); None without the paths."""
    if m.tx_path_m is None or m.rx_path_m is None:
        return None
    photodiode, led, tx0, rx0 = sight
    return photodiode + (m.rx_path_m - rx0), led + (m.tx_path_m - tx0)


def _motion_blocked_verdict(verdicts: list, ctx: _Link, m: Motion, pointing: dict,
                            sight, judged: bool) -> None:
    """The line of sight as the motion moves it (the gimbals held), cut where the run's own
    channel finds it cut (the trace's ``los``: ``mj_ray`` against every geom, and the
    bubbles): blocked more than :data:`BLOCKED_FRACTION` of the motion, infeasible (the
    light, and so the link, is there at most the rest); from
    :data:`BLOCKED_MOTION_WARN_FRACTION`, a warning. The start geometry's line
    (:func:`_blocked_verdict`) is judged first: where it gave a verdict of blockage
    (``judged``) this one is not given. Names the obstacles in the moved line then
    (:func:`_motion_segments`); fresh20's pier pile, swept by a sway 30 % of the run, passed
    silent before (25 Dec 2026)."""
    if m.los is None or m.los.size == 0:
        return
    s = ctx.s
    cut = ~m.los
    share = float(cut.mean())
    pointing["line of sight blocked along the motion (gimbals held)"] = f"{share:.1%}"
    if judged or share < BLOCKED_MOTION_WARN_FRACTION:
        return
    named: list[tuple[int, float]] = []  # (index, its share of the motion)
    segments = _motion_segments(m, sight)
    if segments is not None and m.t_s is not None and m.t_s.size == cut.size:
        a, b = segments[0][cut], segments[1][cut]
        for k, o in enumerate(s.obstacles):
            present, centres = obstacle_track(o, m.t_s[cut])
            hits = present & _segment_hits_boxes(a, b, centres, np.asarray(o.half_size_m))
            if hits.any():
                named.append((k, float(hits.sum()) / cut.size))
    if named:
        named.sort(key=lambda pair: -pair[1])
        by = ", ".join(f"obstacles[{k}] in it {part:.1%}" for k, part in named[:NAMED_OBSTACLES])
        keys = ", ".join(f"obstacles[{k}]" for k, _ in named[:NAMED_OBSTACLES])
        what = f"{by} of it"
        change = (f"move or shrink {keys} (position_m, half_size_m), or hold the "
                  "transmitter nearer its station (transmitter.drift's keys)")
    else:
        what = "by the robots, the seabed or bubbles (no obstacle stands in the line then)"
        change = ("move the ends apart from what crosses the line (the positions, "
                  "transmitter.drift's keys, bubbles' keys)")
    first = float(m.t_s[int(np.argmax(cut))]) if m.t_s is not None else float("nan")
    text = (f"the line of sight, as the motion moves it (the gimbals held), is blocked "
            f"{share:.1%} of {_simulated(m, s)} ({what}; first at {first:.3g} s): no light "
            "reaches the detector then")
    if share > BLOCKED_FRACTION:
        verdicts.append(Verdict(INFEASIBLE, text, change))
    else:
        verdicts.append(Verdict(WARNING, text + f": the light is there at most "
                                f"{1.0 - share:.1%} of the time", change))


def _gimbals_held(s: Scenario) -> bool:
    """Nothing turns the gimbals (``tracking/registry.py``'s :func:`gimbals_held`, the
    supervisor's own predicate, on the scenario's tracker kind and controller): no control
    and no search (``uwoc-mj run --still``, ``STILL_GIMBAL``), or the still kind. They never
    reverse, so their backlash never opens. A user's controller object is not known here:
    taken to turn them."""
    from uwoc_mj.tracking.control import CONTROLLERS, PAPER_PLANT

    if s.user_objects.controller is not None:
        return False
    kind, search = TRACKERS.of(s.estimator), bool(getattr(s.estimator, "search", False))
    if getattr(kind, "holds_still", False) or search:  # known without the controller
        return gimbals_held(kind, [], search)
    built = CONTROLLERS.of(s.controller).from_config(s.controller, PAPER_PLANT)
    return gimbals_held(kind, [built], search)


def _reads_differences(s: Scenario, has_qpd: bool) -> bool:
    """The tracker kind reads a quadrant detector's normalised differences (``reads_qpd``, or
    ``uses_qpd`` on a receiver that has them), not the response's level."""
    kind = TRACKERS.of(s.estimator)
    return bool(kind.reads_qpd or (has_qpd and getattr(kind, "uses_qpd", False)))


def _backlash_verdicts(verdicts: list, ctx: _Link, has_qpd: bool) -> None:
    """Backlash of a gimbal that aims a beam, not compensated: one way with a tracker that
    reads the level, against the pointing error that spends the beam's aligned margin (the
    dead band turns the beam off by about its own width on reversals); in duplex, or read by
    a quadrant's differences, against the beam's half-angle (excursions of many backlashes
    were measured there, module docstring)."""
    s, half_angle = ctx.s, ctx.half_angle_deg
    if ctx.held:
        return
    beam_gimbals = ([("transmitter", s.transmitter.gimbal)] if ctx.steered else []) + (
        [("receiver", s.receiver.gimbal)] if ctx.duplex else [])
    by_margin = not ctx.duplex and not _reads_differences(s, has_qpd)
    spend_deg = ctx.beam_error_for_margin_deg
    limit = (BACKLASH_MARGIN_FRACTION * spend_deg if by_margin
             else BACKLASH_BEAM_FRACTION * half_angle)
    for end, g in beam_gimbals:
        if g.backlash_deg <= limit or compensates(g, s.estimator):
            continue
        if by_margin:
            what = (f"backlash {g.backlash_deg:g} deg is {g.backlash_deg / spend_deg:.2f} of "
                    f"the {spend_deg:.3g} deg pointing error that spends the beam's aligned "
                    f"margin ({end}'s gimbal aims it): expect the beam off the receiver on "
                    "reversals")
        else:
            ratio = g.backlash_deg / half_angle
            share = "half" if abs(ratio - 0.5) < 0.01 else f"{ratio:.2f} of"
            what = (f"backlash {g.backlash_deg:g} deg is {share} the beam's {half_angle:g} "
                    f"deg ({end}'s gimbal aims it): expect the beam off the receiver on every "
                    "reversal")
        verdicts.append(Verdict(INFEASIBLE, what, f"set {end}.gimbal.backlash_deg <= "
                                f"{_down(limit):.3g} or widen {_beam_key(s)}"))


def _held_view_verdict(verdicts: list, ctx: _Link, m: Motion, edge_deg: float,
                       pointing: dict) -> None:
    """Gimbals held still (``ctx.held``): the share of the motion in which the line of sight
    is more than ``edge_deg`` off the receiver's held axis, where the aligned light is out of
    view (the trackers' verdicts do not apply: nothing tracks)."""
    pan = np.zeros_like(m.tilt_deg) if m.pan_deg is None else m.pan_deg
    off_deg = np.hypot(np.nan_to_num(pan), np.nan_to_num(m.tilt_deg))
    out = float(np.mean(off_deg > edge_deg)) if off_deg.size else 0.0
    pointing["held gimbal: time beyond where the light is in view"] = f"{out:.0%}"
    if out == 0.0:
        return
    what = (f"the gimbals are held still (no control, no search) and the motion moves the "
            f"line of sight beyond {edge_deg:.2f} deg of the receiver's axis, where the "
            f"detector sees the light no more, {out:.0%} of {_simulated(m, ctx.s)}")
    keys = ("estimator.kind" if getattr(TRACKERS.of(ctx.s.estimator), "holds_still", False)
            else "controller.kind, estimator.search")
    change = (f"widen the field of view ({_fov_keys(ctx.s)}), or let a tracker turn the "
              f"gimbal ({keys})")
    if out > UNCONTROLLED_OUT_FRACTION:
        verdicts.append(Verdict(INFEASIBLE, what, change))
    else:
        verdicts.append(Verdict(WARNING, what + ": out of view at least that share of the "
                                "time", change))


def held_swing_deg(m: Motion) -> float:
    """The largest angle (deg) between the held gimbal's axis and the line of sight over
    the motion: hypot of the pan and tilt misalignments, every period (a NaN tilt, no tilt
    column, counts as 0)."""
    pan = np.zeros_like(m.tilt_deg) if m.pan_deg is None else m.pan_deg
    return float(np.max(np.hypot(np.nan_to_num(pan), np.nan_to_num(m.tilt_deg)),
                        initial=0.0))


def _spot_verdict(verdicts: list, ctx: _Link, flat_deg: float, has_qpd: bool,
                  m: Motion | None = None, servo_deg: float = 0.0) -> None:
    """A tracker that reads the response's level needs a slope; one that reads a quadrant
    detector's differences (``reads_qpd``, or ``uses_qpd`` with a quadrant receiver) not.
    With the motion ``m``: a warning, not a refusal, when its held swing plus the servo's
    error bound ``servo_deg`` stays within the flat top ``flat_deg`` and that is flat over at
    most :data:`FLAT_TOP_HELD_FRACTION` of the half field of view."""
    s, half_fov = ctx.s, ctx.half_fov_deg
    kind = TRACKERS.of(s.estimator)
    if ctx.held or _reads_differences(s, has_qpd):
        return
    if flat_deg <= FLAT_TOP_FRACTION * half_fov:
        return
    if getattr(kind, "reads_cliff", False):
        if ctx.duplex:  # one way, the kind is judged on the motion (_cliff_verdict)
            verdicts.append(Verdict(
                INFEASIBLE, f"{_flat_text(ctx, flat_deg)}: {s.estimator.kind} reads the "
                "bearing only where the response falls, and in duplex the gimbal that points "
                "the detector aims the uplink's beam too: an error the flat top does not show "
                "takes the beam off the other end", _slope_change(ctx)))
        return
    what = f"{_flat_text(ctx, flat_deg)}: the scan sees no direction there"
    swing = None if m is None else held_swing_deg(m)
    if (swing is not None and swing + servo_deg <= flat_deg
            and flat_deg <= FLAT_TOP_HELD_FRACTION * half_fov):
        verdicts.append(Verdict(
            WARNING, f"{what}; the motion keeps the line of sight within {swing:.2f} deg of "
            f"the held gimbal's axis ({_simulated(m, ctx.s)}), {swing + servo_deg:.2f} deg "
            "with the servo's error bound: the light stays on the flat top, but the tracker "
            "cannot centre it, and a wider motion loses it; on such a flat top a scanning "
            "tracker wandered off where a still gimbal held (fresh18's 0.5 deg laser into a "
            "lens flat over 0.81 of its view: circular_scan in view 88 % at 20 m, 100 % at 10 "
            "and 30 m, the still gimbal 100 %)", _slope_change(ctx)))
        return
    if swing is not None and swing + servo_deg <= flat_deg:
        what += (f"; the motion keeps the line of sight within {swing + servo_deg:.2f} deg with "
                 f"the servo's error bound, but on a response flat over more than "
                 f"{FLAT_TOP_HELD_FRACTION:g} of the half field of view a scanning tracker was "
                 "seen to lose the light all the same")
    verdicts.append(Verdict(INFEASIBLE, what, _slope_change(ctx)))


def _flat_text(ctx: _Link, flat_deg: float) -> str:
    what = ("focused spot: the lens's" if hasattr(ctx.s.receiver.optics, "spot_diameter_m")
            else "the receiver's")
    return (f"{what} response is flat out to {flat_deg:.2f} deg of the "
            f"{ctx.half_fov_deg:.2f} deg half field of view")


def _slope_change(ctx: _Link, flat_fraction: float = FLAT_TOP_FRACTION) -> str:
    """What to change for a response flat over at most ``flat_fraction`` of the half field
    of view."""
    s = ctx.s
    needed = (spot_for_slope_m(s.receiver.optics, flat_fraction)
              if hasattr(s.receiver.optics, "spot_diameter_m") else None)
    if needed is None:
        return (f"{s.estimator.kind} needs a response with a slope: a defocused lens or a "
                "quadrant detector and tracker")
    return (f"{s.estimator.kind} needs receiver.spot_diameter_m >= {_up(needed):.3g} (a "
            f"response flat over at most {flat_fraction:.2f} of the half field of view), or a "
            "quadrant detector and tracker")


def _cliff_band_deg(ctx: _Link, pointing: dict) -> float | None:
    """The band (deg) between the flat top and the half field of view in which a kind that
    reads the whole response (``reads_cliff``) sees the bearing, one way on a flat top; None
    where the response has a slope there (or a quadrant's, or in duplex: :func:`_spot_verdict`
    judges those)."""
    s, half_fov = ctx.s, ctx.half_fov_deg
    flat_deg = pointing.get(_FLAT_KEY)
    if (flat_deg is None or not getattr(TRACKERS.of(s.estimator), "reads_cliff", False)
            or _LINEAR_KEY in pointing
            or flat_deg <= FLAT_TOP_FRACTION * half_fov or ctx.duplex):
        return None
    return half_fov - flat_deg


def _cliff_verdict(verdicts: list, ctx: _Link, m: Motion, pointing: dict,
                   start_off_deg: float = 0.0) -> None:
    """A kind that reads the whole response (``reads_cliff``) on a flat top sees the bearing
    only in the band between the flat top and the half field of view: the line of sight may
    cross at most :data:`CLIFF_BAND_FRACTION_PER_PERIOD` of it a period (95th percentile),
    :data:`CLIFF_BAND_FRACTION_OUTSIDE` where the receiver starts outside its field of view
    (``start_off_deg`` beyond the half field of view: the search, then the first-light fit)."""
    s, half_fov = ctx.s, ctx.half_fov_deg
    band = _cliff_band_deg(ctx, pointing)
    if band is None:
        return  # a slope, or refused already (_spot_verdict)
    flat_deg = half_fov - band
    step = m.receiver_rate_deg_s * ctx.period_s
    pointing["band where the response falls, flat top to half field of view (deg)"] = band
    pointing["line of sight a period over that band (95th percentile)"] = step / band
    outside = start_off_deg > half_fov
    most = CLIFF_BAND_FRACTION_OUTSIDE if outside else CLIFF_BAND_FRACTION_PER_PERIOD
    if step > most * band:
        after = (f" for a start outside the field of view, {start_off_deg:.2f} deg off: it "
                 "takes the light by the search and a first-light fit, the gimbal held, "
                 "before it has a rate" if outside else "")
        verdicts.append(Verdict(
            INFEASIBLE, f"{_flat_text(ctx, flat_deg)}, and {s.estimator.kind} reads the "
            f"bearing only in the {band:.2f} deg band where it falls: the line of sight moves "
            f"{step:.3f} deg a control period ({m.receiver_rate_deg_s:.2f} deg/s, 95th "
            f"percentile of {_simulated(m, s)}), {step / band:.2f} of the band (at most "
            f"{most:g}{after}): it crosses the band between samples",
            _slope_change(ctx, 1.0 - step / (most * half_fov))
            + ", or shorten controller.period_s"))


#: The shipped kind that follows the level's change (docs/design.md: measured on the
#: approaches the threshold was calibrated on).
_RELEARNS_KIND = "circular_scan"


def level_fall_ratio(kind: str | type, axes: int) -> float:
    """The fall of the aligned level a kind (its registered name or its class) that learns it
    once may see on ``axes`` gimbal axes before a warning: its class's ``level_fall_ratio``
    (one axis, two), inherited by a kind built on it, else :data:`LEVEL_FALL_DEFAULT`."""
    cls = TRACKERS[kind] if isinstance(kind, str) else kind
    ratios = getattr(cls, "level_fall_ratio", None) or (LEVEL_FALL_DEFAULT,) * 2
    return float(ratios[min(axes, 2) - 1])


def _level_follow_verdict(verdicts: list, ctx: _Link, m: Motion, pointing: dict) -> None:
    """A kind that learns the aligned level once (``learns_level_once``) judged on the
    motion's aligned level x1 (trace ``x1``; the gimbals still) over the periods the light is
    in view aligned (the line of sight clear, the aligned sample at the in-view level), from
    the first of them: its rise against :data:`LEVEL_FOLLOW_RATIO`, its fall against the
    kind's :func:`level_fall_ratio`; a warning for each naming the ratio, the filter's x1
    process noise and the keys."""
    s = ctx.s
    kind = TRACKERS.of(s.estimator)
    if ctx.held or not getattr(kind, "learns_level_once", False) or m.x1_v is None \
            or m.los is None or m.x1_v.size != m.los.size or m.x1_v.size == 0:
        return
    x1 = np.nan_to_num(m.x1_v)
    sample_v, in_view_v = pointing.get(_SAMPLE_KEY), pointing.get(_level_key(s))
    if not sample_v or not in_view_v or x1[0] <= 0.0:
        return
    rho = sample_v / x1[0]  # the aligned response: the sample is x1 times it
    lit = m.los & (x1 * rho >= in_view_v)
    if not lit.any():
        return
    first = int(np.argmax(lit))
    seen = x1[first:][lit[first:]]
    rise, fall = float(seen.max() / seen[0]), float(seen[0] / seen.min())
    pointing["aligned level along the motion, largest rise from first light (x)"] = rise
    pointing["aligned level along the motion, largest fall from first light (x)"] = fall
    two = 1 if len(s.receiver.axes) > 1 else 0
    fall_at = level_fall_ratio(kind, two + 1)
    q1 = s.estimator.q_diag[0]
    x0 = getattr(s.estimator, "x0", None)
    ref = REFERENCE_X1_V if x0 is None else x0[0]
    periods = int(lit[first:].sum())
    walk = math.sqrt(q1 * periods) / ref  # x1's random walk over the lit periods, relative
    relearns = (f'set estimator.kind = "{_RELEARNS_KIND}" (its x1 walks relative to x1_hat: '
                "on the same ")
    for ratio, most, extreme, word, advice in (
            (rise, LEVEL_FOLLOW_RATIO, seen.max(), "rises", relearns + (
                "approaches RMS 0.6-1.0 deg, the still gimbal 3.0; docs/design.md); raising "
                "estimator.q_diag[0] helped the paper tracker only partly (18x: RMS 21.5 deg "
                "at the default 1e-4 V^2, 7.1 at 0.01, 8.8 at 1)")),
            (fall, fall_at, seen.min(), "falls", relearns + (
                "receding runs RMS 0.6-1.3 deg, the still gimbal 3.0; docs/design.md, \"A "
                "falling level, judged\")"))):
        if ratio <= most:
            continue
        k = first + int(np.argmax(lit[first:] & (x1[first:] == extreme)))
        verdicts.append(Verdict(
            WARNING, f"the aligned level {word} {ratio:.3g}x along the motion (x1 "
            f"{seen[0]:.3g} V at first light, {first * ctx.period_s:.1f} s, to {x1[k]:.3g} V "
            f"at {k * ctx.period_s:.1f} s, {_simulated(m, s)}; at most {most:g}x), and "
            f"{s.estimator.kind} learns x1 at first light and follows it only by its x1 "
            f"process noise (estimator.q_diag[0] = {q1:g} V^2 at {ref:g} V: +-{walk:.1%} of "
            f"x1 over the {periods} periods in view, one sigma): its estimate stays on the "
            "first light's level and reads the change as misalignment", advice))


def fading_outage(scintillation_index: float, margin_db: float) -> float:
    """The share of time log-normal fading of scintillation index sigma_I^2 (unit mean,
    ``optics/turbulence.py``) holds a link of optical ``margin_db`` below its sensitivity:
    P(h < 10^(-margin / 10)) with ln h ~ N(-sigma^2 / 2, sigma^2), sigma^2 = ln(1 + sigma_I^2)."""
    if scintillation_index <= 0.0:
        return 0.0 if margin_db >= 0.0 else 1.0
    var = math.log1p(scintillation_index)
    z = (-margin_db * math.log(10.0) / 10.0 + var / 2.0) / math.sqrt(var)
    return 0.5 * math.erfc(-z / math.sqrt(2.0))


def _fading_verdict(verdicts: list, s: Scenario, aligned: Budget) -> None:
    """The data link's outage to the turbulence's fades alone, aligned at the start geometry
    (module docstring); nothing when the budget does not close (its own verdict says so)."""
    index = s.channel.scintillation_index
    if index <= 0.0 or aligned.margin_db < 0.0:
        return
    share = fading_outage(index, aligned.margin_db)
    if share <= FADING_OUTAGE_WARNING:
        return
    reason = (f"the turbulence's fading (channel.scintillation_index = {index:g}, log-normal) "
              f"fades the received power by more than the aligned margin, "
              f"{aligned.margin_db:.2f} dB, {share:.1%} of the time")
    key, other = _power_key(s.transmitter)
    change = (f"raise the margin ({key} or {other}, a lower channel.bit_rate_bps, a relaxed "
              "channel.target_ber) or shorten the link")
    if share > FADING_OUTAGE_FRACTION:
        verdicts.append(Verdict(INFEASIBLE, reason, change))
    else:
        verdicts.append(Verdict(WARNING, reason + ": the data link is down at least that share "
                                "of the time, however well the ends point", change))


def _jitter_verdict(verdicts: list, s: Scenario, aligned: Budget, link) -> None:
    """The data link over the transmitter's pointing jitter, aligned at the start geometry
    (module docstring): the run judges each step by the BER averaged over the jitter
    (``optics/jitter.py``, ``Link.judge``), so a budget that closes at the mean power can
    still be down at every aligned step. Nothing without jitter, or when the budget does
    not close (its own verdict says so)."""
    if link.jitter_rad <= 0.0 or aligned.margin_db < 0.0:
        return
    d = aligned.distance_m
    judged = link.judge(aligned.received_power_w, d, 0.0)
    if judged.ber <= link.target_ber:
        return
    # The average BER falls as the power rises (every jitter state's SNR rises): bisect the
    # factor on the transmitter's power that brings it to the target (the received power is
    # proportional to it), in dB, within the power key's range.
    lo, hi = 0.0, 0.1
    while hi < 120.0 and link.judge(aligned.received_power_w * 10.0 ** (hi / 10.0), d,
                                    0.0).ber > link.target_ber:
        lo, hi = hi, 2.0 * hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if link.judge(aligned.received_power_w * 10.0 ** (mid / 10.0), d, 0.0).ber > \
                link.target_ber:
            lo = mid
        else:
            hi = mid
    jitter_urad = link.jitter_rad * 1e6
    verdicts.append(Verdict(
        INFEASIBLE,
        f"the transmitter's pointing jitter (transmitter.pointing_jitter_urad = "
        f"{jitter_urad:g}) leaves the aligned link's BER averaged over it at {judged.ber:.3g}, "
        f"above the target {link.target_ber:g}, though the budget at the mean power closes "
        f"with {aligned.margin_db:+.2f} dB (the BER meets the target "
        f"{judged.met_fraction:.1%} of the time within each step): the run judges the data "
        f"link by the average BER, so it is down at every aligned step; "
        f"{hi:.2f} dB more power brings the average to the target",
        f"lower transmitter.pointing_jitter_urad, widen transmitter.divergence_deg, or "
        f"{_power_keys(s, hi, link)}"))


def _scan_verdict(verdicts: list, ctx: _Link, pointing: dict, edge: float | None,
                  response, sample_v: float | None = None) -> None:
    """Module docstring: a fixed scan sequence against the response's in-view edge
    (``_sample_verdict``'s ``edge``, deg, and the ``response`` it was found on, at the
    aligned sample ``sample_v``: the start's when None, else :func:`_approach_edge`'s)."""
    s = ctx.s
    scan = getattr(s.estimator, "scan_deg", None)
    if not scan or edge is None:  # None: never in view aligned, its own verdict says so
        return
    level = pointing[_level_key(s)] / (pointing[_SAMPLE_KEY] if sample_v is None else sample_v)
    if all(response(abs(float(angle))) >= level for angle in set(scan)):
        return  # every angle in view (the common case: no edge to find)
    dark = sum(abs(angle) > edge for angle in scan)
    if not dark:
        return
    widest = max(abs(angle) for angle in scan)
    reason = (f"the scan (estimator.scan_deg, up to {widest:g} deg) turns the detector beyond "
              f"{edge:.2f} deg, where it no longer sees the aligned light, at {dark} of its "
              f"{len(scan)} angles: those samples are dark wherever the gimbal points")
    fits = _scanless_kinds(s)
    named = [f'"{name}"' for name in fits]
    kinds = ("estimator.kind = " + " or ".join(named)
             + " (a tracker without a fixed scan that this receiver serves)"
             if fits else "a tracker kind whose scan follows the field of view (one without "
             "scan_deg)")
    change = (f"keep estimator.scan_deg within {edge:.2f} deg (the sequence scaled by "
              f"{edge / widest:.2g}), widen the field of view ({_fov_keys(s)}), or use "
              f"{kinds}")
    verdicts.append(Verdict(INFEASIBLE if dark > SCAN_DARK_FRACTION * len(scan) else WARNING,
                            reason, change))


def _scanless_kinds(s: Scenario) -> list[str]:
    """The registered tracker kinds without a fixed scan (no ``scan_deg``) that turn the
    gimbals and that ``s``'s receiver serves (the schema refuses the others: a quadrant
    detector's kind on a lens). Their own verdicts are the check's once chosen."""
    fits = []
    for name in TRACKERS.names():
        try:
            other = s.with_({"estimator.kind": name})
        except UserInputError:
            continue
        if not hasattr(other.estimator, "scan_deg") and not _gimbals_held(other):
            fits.append(name)
    return fits


#: The coarsest velocity unit (rad/s, at the output) the check takes without a word: 0.05
#: rad/s is 2.9 deg/s a unit, twice the XM430-W350's 0.024 rad/s; the data sheet's "0.229"
#: (rpm) written as rad/s is 13 deg/s a unit.
MAX_VELOCITY_UNIT_RAD_S = 0.05
#: ... nor one coarser than this fraction of the gimbal's rate limit (fewer than ten units
#: from still to the fastest command).
MAX_VELOCITY_UNIT_FRACTION = 0.1
#: The receiver's smallest rate command a control period (velocity unit x period) at most
#: this share of a focused lens's cliff band, for a kind that reads the cliff (check25: the
#: belief on tests/test_check.py's focused sway, 30 s, seed 0, in view 0.993 at 0.51 of the
#: band a period, 0.990 at 0.96 and 1.49 (0.1 s periods); at 0.2 s 0.933 at 0.51, 0.900 at
#: 1.02, 0.800 at 1.49, 0.887 at 1.92; 0.963 at 2.13 and 0.857 at 4.87 at 0.1 s).
VELOCITY_STEP_BAND_FRACTION = 1.0
#: rad/s in one rpm.
RPM_RAD_S = 2.0 * math.pi / 60.0


def _velocity_unit_verdicts(verdicts: list, ctx: _Link, world: World,
                            pointing: dict | None = None) -> None:
    """Module docstring: each commanded gimbal's velocity unit against
    :data:`MAX_VELOCITY_UNIT_RAD_S` and :data:`MAX_VELOCITY_UNIT_FRACTION` of its rate limit
    (the MJCF actuator's, as the run's servo reads it); within those, the receiver's against
    what its link lets a control period turn (:func:`_velocity_step_verdict`)."""
    s = ctx.s
    if ctx.held:  # no command is sent: its unit does not matter
        return
    gimbals = [("receiver", s.receiver.gimbal, world.ids.act_pan)] + (
        [("transmitter", s.transmitter.gimbal, world.tx_gimbal.act_pan)]
        if ctx.steered and world.tx_gimbal is not None else [])
    for end, g, actuator in gimbals:
        limit_rad_s = float(world.model.actuator_ctrlrange[actuator, 1])
        unit = g.velocity_unit_rad_s
        if unit <= MAX_VELOCITY_UNIT_RAD_S and unit <= MAX_VELOCITY_UNIT_FRACTION * limit_rad_s:
            if end == "receiver" and pointing is not None:
                _velocity_step_verdict(verdicts, ctx, pointing, unit)
            continue
        verdicts.append(Verdict(
            WARNING, f"{end}.gimbal.velocity_unit_rad_s = {unit:g} rad/s (at the output) is "
            f"{math.degrees(unit):.3g} deg/s a unit, {unit / limit_rad_s:.3g} of the gimbal's "
            f"{limit_rad_s:g} rad/s rate limit: rate commands that coarse are larger than the "
            "motions tracked; a data sheet's figure is often in rpm (the XM430-W350's 0.229 rpm "
            f"= {0.229 * RPM_RAD_S:.4f} rad/s)",
            f"set {end}.gimbal.velocity_unit_rad_s in rad/s: the rpm figure times 2 pi / 60 "
            f"(at most {MAX_VELOCITY_UNIT_RAD_S:g} rad/s here)"))


def _velocity_step_verdict(verdicts: list, ctx: _Link, pointing: dict, unit: float) -> None:
    """The receiver gimbal's smallest rate command turns it ``unit`` x ``controller.period_s``
    a control period: a warning where that is more than the line of sight may move a period
    for the trackers (the bearing rate's rule, :data:`FOV_FRACTION_PER_PERIOD` of the half
    field of view; on a flat top read by its cliff, :data:`VELOCITY_STEP_BAND_FRACTION` of
    the band): the least correction the tracker can command then crosses what it can follow
    between samples. Within the absolute bound (:data:`MAX_VELOCITY_UNIT_RAD_S`) this binds
    at long control periods or narrow bands: the XM430's own 0.024 rad/s on a focused lens's
    0.27 deg band is 0.51 of it a period at 0.1 s, 1.02 at 0.2 s."""
    band = _cliff_band_deg(ctx, pointing)
    if band is not None:
        most, what = VELOCITY_STEP_BAND_FRACTION * band, (
            f"the {band:.3g} deg band where the response falls (flat top to half field of "
            "view), where the tracker reads the bearing")
    else:
        most, what = FOV_FRACTION_PER_PERIOD * ctx.half_fov_deg, (
            f"{FOV_FRACTION_PER_PERIOD:g} of the {ctx.half_fov_deg:.3g} deg half field of "
            "view, which the bearing may cross a period")
    step = math.degrees(unit) * ctx.period_s
    if step <= most:
        return
    verdicts.append(Verdict(
        WARNING, f"receiver.gimbal.velocity_unit_rad_s = {unit:g} rad/s: its smallest rate "
        f"command turns the receiver {step:.3g} deg a control period "
        f"({ctx.period_s:g} s), over {what}: the tracker cannot command a correction small "
        f"enough (a data sheet's rpm figure times 2 pi / 60 is rad/s: the XM430-W350's "
        f"0.229 rpm = {0.229 * RPM_RAD_S:.4f} rad/s)",
        f"a finer receiver.gimbal.velocity_unit_rad_s (<= "
        f"{_down(math.radians(most / ctx.period_s)):.3g} rad/s), or shorten "
        "controller.period_s"))


def _detector_size_verdict(verdicts: list, s: Scenario) -> None:
    """Module docstring: the lens's detector disc against the part's active area."""
    diameter = getattr(s.receiver.optics, "detector_diameter_m", None)
    part = DETECTORS.of(s.receiver.detector).part
    if diameter is None or math.pi * (diameter / 2.0) ** 2 <= part.active_area_m2 * (1 + 1e-9):
        return
    across = 2.0 * math.sqrt(part.active_area_m2 / math.pi)
    verdicts.append(Verdict(
        WARNING, f"receiver.detector_diameter_m = {diameter:g} m is larger than the "
        f"{part.name}'s active area ({across * 1e3:.2f} mm across as a disc; "
        f"receiver.detector.kind = \"{s.receiver.detector.kind}\"): the field of view and the "
        "light collected are those of a detector the part does not have",
        f"set receiver.detector_diameter_m <= {across:.4g}, or choose a larger detector"))


def _diffraction_verdict(verdicts: list, s: Scenario) -> None:
    """Module docstring: a Gaussian beam's divergence against its waist's diffraction limit,
    theta_min = lambda / (pi n w0), n the sea water's index at the wavelength (the beam
    spreads in the water; Siegman 1986, ch. 17: M^2 = pi n w0 theta / lambda >= 1)."""
    beam = s.transmitter.beam
    waist = getattr(beam, "beam_waist_m", None)
    divergence = getattr(beam, "divergence_deg", None)
    if waist is None or divergence is None or waist <= 0.0:  # a point source: no limit here
        return
    wavelength = s.transmitter.wavelength_nm
    n = float(refractive_index(wavelength))
    m2 = beam_quality_m2(waist, divergence, wavelength, n)
    if m2 >= 1.0 - 1e-9:
        return
    least_deg = math.degrees(wavelength * 1e-9 / (math.pi * n * waist))
    least_waist = wavelength * 1e-9 / (math.pi * n * math.radians(divergence))
    verdicts.append(Verdict(
        WARNING, f"transmitter.divergence_deg = {divergence:g} deg is below the diffraction "
        f"limit of a {waist:g} m waist at {wavelength:g} nm in the water (n = {n:.3f}): "
        f"{least_deg:.3g} deg, beam quality M^2 = {m2:.3g} < 1; no beam of that waist spreads "
        "so little, and the light the run receives is that of a beam that cannot exist",
        f"set transmitter.divergence_deg >= {least_deg:.3g} or transmitter.beam_waist_m >= "
        f"{least_waist:.3g}"))


def _turbulence_verdict(verdicts: list, s: Scenario) -> None:
    """Warn when the scintillation index is beyond what the tracker kind was measured to hold
    (``tolerates_scintillation``; any fading for a kind never measured under it, None),
    naming the kinds measured to hold it."""
    index = s.channel.scintillation_index
    tolerated = getattr(TRACKERS.of(s.estimator), "tolerates_scintillation", None)
    if index <= (0.0 if tolerated is None else tolerated):
        return
    others = [(name, value) for name in TRACKERS.names()
              if name != s.estimator.kind
              and (value := getattr(TRACKERS[name], "tolerates_scintillation", None)) is not None
              and value >= index]
    change = (" or ".join(f'estimator.kind = "{name}" (measured to sigma_I^2 = {value:g})'
                          for name, value in others) if others
              else "no tracker kind was measured to hold it: lower channel.scintillation_index")
    measured = (f"is beyond the {tolerated:g} the {s.estimator.kind} tracker was measured to "
                "hold the link at" if tolerated is not None else
                f"is fading the {s.estimator.kind} tracker was never measured to hold the link "
                "through")
    verdicts.append(Verdict(
        WARNING, f"channel.scintillation_index = {index:g} {measured} (docs/optics.md, "
        "docs/zoo.md): expect the estimate to lose the transmitter while the run says "
        "tracking", f"use {change}" if others else change))


def _period_verdict(verdicts: list, s: Scenario) -> None:
    """Warn when the control period is longer than the tracker kind was measured to hold its
    links at (``longest_period_s``; a kind without a measured figure gets none), naming the
    kinds measured at that period."""
    period = s.controller.period_s
    longest = getattr(TRACKERS.of(s.estimator), "longest_period_s", None)
    if longest is None or period <= longest * (1.0 + 1e-9):
        return
    others = [name for name in TRACKERS.names() if name != s.estimator.kind
              and (value := getattr(TRACKERS[name], "longest_period_s", None)) is not None
              and value >= period * (1.0 - 1e-9)]
    kinds = "".join(f', or estimator.kind = "{name}"' for name in others)
    verdicts.append(Verdict(
        WARNING, f"controller.period_s = {period:g} s is longer than the {longest:g} s the "
        f"{s.estimator.kind} tracker was measured to hold its links at (its constants are per "
        "control period; docs/zoo.md, \"The trackers on links the zoo does not draw\"): "
        "expect it to lose links a faster loop holds, and to hold the gimbal while the "
        "transmitter moves out of view",
        f"set controller.period_s <= {longest:g}{kinds}"))


def _changed(section, default, prefix: str, names=None) -> list[tuple[str, object]]:
    """(dotted key, value) of ``section``'s fields (or ``names`` of them) away from
    ``default``'s."""
    fields = names or [f.name for f in dataclasses.fields(section)]
    return [(f"{prefix}.{name}", getattr(section, name)) for name in fields
            if getattr(section, name) != getattr(default, name)]


def _unread_verdicts(verdicts: list, s: Scenario) -> None:
    """Warn of each setting away from its default that nothing in this scenario reads."""
    t = s.topology
    unread = []
    if not t.tx_steered:
        unread.append((_changed(s.transmitter.gimbal, Gimbal(), "transmitter.gimbal"),
                       "only a steered beam has a gimbal", 'set transmitter.steering = '
                       '"gimbal", or remove it'))
    if not t.has_transceiver:
        unread.append((_changed(s.link, LinkConfig(), "link", ["pointing"]),
                       "only a steered transmitter or a duplex link points on anything but "
                       "the beam", 'set transmitter.steering = "gimbal" or link.mode = '
                       '"duplex", or remove it'))
    if not t.uses_beacons:
        unread.append((_changed(s.link, LinkConfig(), "link",
                                ["beacon_half_angle_deg", "beacon_power_w"]),
                       "the link has no beacons (they come with a steered transmitter or a "
                       'duplex link, and link.pointing = "beacon")', "remove it"))
    if not t.rx_floating or VEHICLES.of(s.receiver.vehicle).keeps_station:
        unread.append((_changed(s.receiver, Receiver(), "receiver", ["station_time_constant_s"]),
                       "the weld it times holds only a floating receiver on a vehicle that "
                       "does not keep station itself", 'set receiver.mount = "floating" with '
                       'receiver.vehicle = "default", or remove it'))
    unread += _unread_by_the_vehicle(s)
    c = s.channel
    if c.scintillation_index == 0.0:
        unread.append((_changed(c, ChannelConfig(), "channel", ["coherence_time_s"]),
                       "there is no turbulence (channel.scintillation_index = 0)",
                       "set channel.scintillation_index, or remove it"))
    given = [k for k in ("ambient_w_m2", "background_power_w") if getattr(c, k) is not None]
    if given:
        replaced = f"channel.{given[0]} replaces the sunlight's model"
        unread += [(_changed(c, ChannelConfig(), "channel", ["sunlight"]), replaced,
                    "remove it"),
                   (_changed(s.receiver.filter, FilterConfig(), "receiver.filter",
                             ["bandwidth_nm"]), replaced + " (the band it lets in)",
                    "remove it"),
                   (_changed(s.water, Water(), "water", ["diffuse_attenuation_per_m"]),
                    replaced + " (the sunlight's depth)", "remove it")]
    if getattr(s.estimator, "search", True) is False:
        # A kind that never turns the gimbal (the still kind) refuses search = true.
        never = getattr(TRACKERS.of(s.estimator), "holds_still", False)
        unread.append((_changed(s.estimator, type(s.estimator)(), "estimator",
                                ["search_after_s"]),
                       f'estimator.kind = "{s.estimator.kind}" never searches' if never
                       else "the tracker does not search (estimator.search = false)",
                       "remove it" if never else "set estimator.search = true, or remove it"))
    chain = s.channel.model
    if getattr(chain, "fixed_gain", False):
        unread.append((_changed(chain, type(chain)(), "channel", ["agc_time_constant_s"]),
                       "the gain is fixed", 'set channel.gain_control = "auto", or remove it'))
    for keys, why, change in unread:
        for key, value in keys:
            verdicts.append(Verdict(WARNING, f"{key} = {_shown(value)} is not read: {why}",
                                    change))


def _unread_by_the_vehicle(s: Scenario) -> list:
    """The transmitter drift's keys its vehicle's pilot does not read (``unread`` entries of
    :func:`_unread_verdicts`): the tracking force's (``Tracking``) where the pilot follows
    the reference with a loop of its own (``Vehicle.tracks_with_force``), the attitude
    hold's (``AttitudeHold``) where the pilot holds the attitude itself
    (``Vehicle.holds_attitude_in_model``). A random walk's ``max_thrust_n`` is its force's
    limit, read on every hull."""
    from uwoc_mj.motion.drift import AttitudeHold, Tracking

    drift, vehicle = s.transmitter.drift, s.transmitter.vehicle
    kind = VEHICLES.of(vehicle)
    own = ", ".join(f"transmitter.{f.name}" for f in dataclasses.fields(vehicle))
    takes = f" (its keys: {own})" if own else ""
    out = []
    for part, read, what in ((Tracking, kind.tracks_with_force, "follows the drift's reference"),
                             (AttitudeHold, kind.holds_attitude_in_model,
                              "holds the start attitude")):
        if isinstance(drift, part) and not read:
            names = [f.name for f in dataclasses.fields(part)]
            out.append((_changed(drift, part(), "transmitter.drift", names),
                        f'transmitter.vehicle = "{vehicle.kind}" {what} with a pilot of '
                        f"its own{takes}", "remove it"))
    return out


def _shown(value) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    return f"{value:g}" if isinstance(value, float) else str(value)


def _simulated(m: Motion, s: Scenario) -> str:
    """The motion's window as the verdicts name it: the whole run, or its first seconds and
    how to simulate the rest (a drift that wanders, a random walk, leaves it behind)."""
    if m.seconds >= s.duration_s:
        return f"the {m.seconds:g} s simulated"
    return (f"the first {m.seconds:g} s simulated of the run's {s.duration_s:g} s (uwoc-mj "
            f"check --motion-s {s.duration_s:g} simulates it all)")


def _period_text(s: Scenario, period_s: float) -> str:
    """" to <= T s": the longest control period within ``period_s`` that the loader takes
    (a whole number of physics timesteps, at least ``controller.period_s``'s lower end),
    or nothing when none is."""
    timestep = s.physics.timestep_s
    steps = math.floor(period_s / timestep + 1e-9)
    lowest = _field_lo(type(s.controller), "period_s")
    if steps < 1 or steps * timestep < lowest:
        return ""
    return f" from {s.controller.period_s:g} to <= {steps * timestep:.6g} s"


def _half_angle_units_verdict(verdicts: list, s: Scenario) -> None:
    """A Lambertian LED's ``transmitter.half_power_angle_deg`` under pi / 2 (1.57 deg): a
    number that would be radians of a valid angle (0.5-1.57 rad is 29-90 deg), and narrower
    than LED optics make. fresh17 wrote 0.52 for 30 deg: the check then found 17.9 m of
    range where the LED has 5.5 m, and said nothing."""
    from uwoc_mj.optics.beams import lambertian_order

    angle = getattr(s.transmitter.beam, "half_power_angle_deg", None)
    if angle is None or angle >= math.pi / 2:
        return
    verdicts.append(Verdict(
        WARNING, f"transmitter.half_power_angle_deg = {angle:g} deg is a beam narrower than "
        f"LED optics make (a Lambertian order of {lambertian_order(angle):.3g}); "
        f"if it is in radians, {angle:g} rad is {math.degrees(angle):.3g} deg",
        f"write the angle in degrees (transmitter.half_power_angle_deg = "
        f"{math.degrees(angle):.3g} for {angle:g} rad), or for a laser transmitter.beam = "
        '"gaussian" with divergence_deg'))


#: Miche's (1944) limit of steepness, H / L <= MICHE_STEEPNESS tanh(k h): the highest
#: periodic wave of length L on water of depth h before it breaks (0.142 L in deep water,
#: Michell 1893; 0.142 2 pi h = 0.89 h in shallow water).
MICHE_STEEPNESS = 0.142


def _breaking_verdict(verdicts: list, s: Scenario) -> None:
    """Waves (``transmitter.drift.kind = "waves"``) higher than Miche's breaking limit on the
    water's depth (``water.surface_z_m``): such waves break, and the drift's linear (Airy)
    velocity, which it applies at any height, is then beyond its theory: fresh17's 8 m waves
    on 3 m of water carried the hull 100 m in 20 s at 5 m/s, surfing a crest whose orbital
    velocity exceeds the phase speed."""
    from uwoc_mj.motion.drift import DRIFTS, WavesDrift, wave_number

    drift = s.transmitter.drift
    if not issubclass(DRIFTS.of(drift), WavesDrift) or drift.height_m <= 0.0:
        return
    depth = s.water.surface_z_m
    k = wave_number(drift.wave_period_s, depth)
    limit = MICHE_STEEPNESS * (2.0 * math.pi / k) * math.tanh(k * depth)
    if drift.height_m <= limit:
        return
    phase = 2.0 * math.pi / drift.wave_period_s / k
    orbital = math.pi * drift.height_m / drift.wave_period_s / math.tanh(k * depth)
    verdicts.append(Verdict(
        WARNING, f"transmitter.drift.height_m = {drift.height_m:g} m exceeds the highest "
        f"wave of period {drift.wave_period_s:g} s on water {depth:g} m deep before it breaks "
        f"({limit:.3g} m, Miche's limit H = 0.142 L tanh(k h), L = {2.0 * math.pi / k:.3g} m): "
        f"the linear (Airy) waves the drift applies do not hold there; their orbital velocity "
        f"at the surface, {orbital:.3g} m/s, "
        + ("exceeds" if orbital > phase else "is near")
        + f" the phase speed {phase:.3g} m/s, so the hull can ride a crest and be carried "
        "away (docs/disturbances.md)",
        f"lower transmitter.drift.height_m to <= {_down(limit)} m, lengthen "
        "transmitter.drift.wave_period_s, or deepen the water (water.surface_z_m)"))


#: A vehicle left adrift (:func:`_adrift_verdict`) carried further than this from its start.
ADRIFT_TRAVEL_M = 0.5


def _adrift_verdict(verdicts: list, s: Scenario, m: Motion) -> None:
    """A transmitter on a vehicle with thrusters (``Vehicle.own_hydrodynamics``: the BlueROV2)
    whose drift neither tracks a reference nor holds the attitude (``none``, ``current``)
    has its thrusters off: buoyant and carried by the current, it leaves its place. A user
    who wrote it to hover (fresh16: a BlueROV2 "hovering" 10 m off in a 0.15 m/s current was
    carried 5.3 m sideways and 2.0 m up in 37 s) was told only that the beam turned; this
    names the motion and the drift that holds station."""
    from uwoc_mj.motion.drift import AttitudeHold, Tracking

    drift, vehicle = s.transmitter.drift, s.transmitter.vehicle
    if (m.tx_path_m is None or len(m.tx_path_m) < 2 or isinstance(drift, (Tracking, AttitudeHold))
            or not VEHICLES.of(vehicle).own_hydrodynamics):
        return
    offset = m.tx_path_m - m.tx_path_m[0]
    travel = np.linalg.norm(offset, axis=1)
    far = int(np.argmax(travel))
    if not travel[far] > ADRIFT_TRAVEL_M:
        return
    verdicts.append(Verdict(
        WARNING, f'transmitter.drift.kind = "{drift.kind}" leaves transmitter.vehicle = '
        f'"{vehicle.kind}" adrift, its thrusters off (docs/vehicles.md): the motion carried '
        f"it {travel[far]:.2f} m from its start ({offset[far, 2]:+.2f} m in z) in "
        f"{_simulated(m, s)}, and the verdicts here judge that motion",
        'to hold it on station (hover), write [transmitter.drift] kind = "sway" with '
        "amplitude_m = [0.0, 0.0, 0.0]: its thrusters then hold the start pose "
        "(docs/disturbances.md)"))


def _motion_verdicts(verdicts: list, ctx: _Link, m: Motion, pointing: dict,
                     start_off_deg: float = 0.0) -> None:
    s, period, distance = ctx.s, ctx.period_s, ctx.distance_m
    _adrift_verdict(verdicts, s, m)
    half_fov, half_angle = ctx.half_fov_deg, ctx.half_angle_deg
    fastest = pointing[_FASTEST_KEY]
    pointing[f"bearing rate at the receiver, 95th percentile (deg/s; {m.seconds:g} s of "
             "motion)"] = m.receiver_rate_deg_s
    ends = [("receiver", m.receiver_rate_deg_s)]
    if m.transmitter_rate_deg_s is not None:
        pointing["bearing rate at the transmitter, 95th percentile (deg/s)"] = \
            m.transmitter_rate_deg_s
        ends.append(("transmitter", m.transmitter_rate_deg_s))
    for end, rate in ends if not ctx.held else ():  # the trackers' limit
        if rate > fastest:
            verdicts.append(Verdict(
                INFEASIBLE, f"the bearing rate {rate:.2f} deg/s at the {end} at "
                f"{distance:.1f} m exceeds what the field of view ({half_fov:.2f} deg "
                f"half-angle) allows at the control period {period:g} s: "
                f"{rate * period:.3f} deg a period, over {FOV_FRACTION_PER_PERIOD:g} of "
                f"the half field of view ({fastest:.2f} deg/s)",
                f"widen the field of view ({_fov_keys(s)}), shorten controller.period_s"
                f"{_period_text(s, FOV_FRACTION_PER_PERIOD * half_fov / rate)}, or lengthen "
                "the link"))
    _cliff_verdict(verdicts, ctx, m, pointing, start_off_deg)
    spin = m.hull_rate_deg_s
    if spin is not None and spin > HULL_SPIN_DEG_S:  # the run's summary warns of it after
        verdicts.append(Verdict(
            WARNING, f"in the motion a free hull turns at up to {spin:.0f} deg/s about its "
            f"roll or pitch axis (more than {HULL_SPIN_DEG_S:.0f}): its attitude is not held, "
            "and every angle of the link moves with it",
            "weaken the current or the waves (water.current_m_s, the drift's keys), or give "
            "the hull an attitude hold that can hold it (docs/vehicles.md)"))
    edge = pointing.get(_EDGE_KEY)
    if edge is not None and not ctx.held:  # the tilt the pan-only gimbal never corrects
        out = float(np.mean(np.abs(m.tilt_deg) > edge))
        pointing["uncontrolled tilt: time beyond where the light is in view"] = f"{out:.0%}"
        what = (f"the gimbal does not control tilt (receiver.axes = [\"pan\"]) and the motion "
                f"moves the line of sight beyond {edge:.2f} deg in tilt, where the detector "
                f"sees the light no more, {out:.0%} of {_simulated(m, s)}")
        change = ('set receiver.axes = ["pan", "tilt"], or widen the field of view '
                  f"({_fov_keys(s)})")
        if out > UNCONTROLLED_OUT_FRACTION:
            verdicts.append(Verdict(INFEASIBLE, what, change))
        elif out > 0.0:
            verdicts.append(Verdict(WARNING, what + ": out of view at least that share of "
                                    "the time", change))
    linear = pointing.get(_LINEAR_KEY)
    step = m.receiver_rate_deg_s * period
    if linear is not None and step > linear and not ctx.held:
        verdicts.append(Verdict(
            WARNING, f"the line of sight moves {step:.3f} deg a control period at the "
            f"receiver ({m.receiver_rate_deg_s:.2f} deg/s at {distance:.1f} m, 95th "
            f"percentile), beyond the quadrant detector's {linear:.3f} deg linear range: its "
            "readings saturate between samples: the quadrant tracker steps back by the "
            "differences' sign, the belief tracker was seen to lose the transmitter on the "
            "fastest of such sways (docs/design.md)",
            f"shorten controller.period_s{_period_text(s, linear / m.receiver_rate_deg_s)}, "
            "widen the linear range (a larger receiver.spot_diameter_m or a shorter "
            "receiver.focal_length_m), or lengthen the link"))
    aiming = {"transmitter": m.transmitter_rate_deg_s if ctx.steered and not ctx.held else None,
              "receiver": m.receiver_rate_deg_s if ctx.duplex and not ctx.held else None}
    for end, rate in aiming.items():
        lag_deg = (rate or 0.0) * period
        if lag_deg > LAG_BEAM_FRACTION * half_angle:
            loss = -_db(ctx.model.beam_factor(distance, math.radians(lag_deg)))
            verdicts.append(Verdict(
                WARNING, f"the bearing moves {lag_deg:.3f} deg a control period at the "
                f"{end} ({rate:.2f} deg/s at {distance:.1f} m), "
                f"{lag_deg / half_angle:.2f} of the beam's {half_angle:g} deg: a period's "
                f"lag costs {loss:.1f} dB, the aim must lead the motion",
                f"shorten controller.period_s"
                f"{_period_text(s, LAG_BEAM_FRACTION * half_angle / rate)}, widen "
                f"{_beam_key(s)}, or lengthen the link"))
    off = 0.0
    short = _budget_short(ctx, m) if _has_distance(m) and ctx.aligned.margin_db > 0 else None
    if not ctx.steered and ctx.aligned.margin_db > 0:
        limit = ctx.beam_error_for_margin_deg
        beyond = m.theta_deg > limit
        if short is not None:  # the margin at each period's own distance: an approach's grows
            beyond = beyond & short
        off = float(np.mean(beyond))
        pointing["fixed beam: time the hull turns it past the margin"] = f"{off:.0%}"
        change = f"steer it (transmitter.steering = \"gimbal\") or widen {_beam_key(s)}"
        wide = _beam_width_for(ctx, float(np.nanmax(m.theta_deg))) if off > 0.0 else None
        if wide is not None:
            change += (f" from {getattr(s.transmitter.beam, _beam_key(s).split('.')[-1]):g} "
                       f"to >= {wide:.3g} deg (its margin then spent no nearer than the "
                       "motion's widest angle)")
        if off > FIXED_BEAM_OFF_FRACTION:
            verdicts.append(Verdict(
                INFEASIBLE, f"the beam is fixed to the hull and the motion turns it beyond "
                f"{limit:.2f} deg (where the margin is spent) {off:.0%} of the time"
                + (f" ({_simulated(m, s)})" if m.seconds < s.duration_s else ""), change))
        elif off > 0.0:  # the budget cannot close then, however well the receiver points
            verdicts.append(Verdict(
                WARNING, f"the beam is fixed to the hull and the motion turns it beyond "
                f"{limit:.2f} deg (where the margin is spent) {off:.0%} of "
                f"{_simulated(m, s)}: the data link is down at least that share of "
                "the time", change))
    _motion_budget_verdict(verdicts, ctx, m, off, pointing, short)


def _has_distance(m: Motion) -> bool:
    """Did the motion record the optical sites' distance at every period?"""
    return m.distance_m is not None and m.distance_m.size > 0


def _beam_width_for(ctx: _Link, angle_deg: float, spent_deg=None) -> float | None:
    """The narrowest width of the beam's key (deg, rounded up) whose margin at the link's
    distance is spent no nearer than ``angle_deg`` off its axis: a wider beam spreads the
    light over more angle but lowers its on-axis power, so the angle where the margin is
    spent rises with the width only while the margin lasts. Scanned on a geometric grid up
    to the key's range, then bisected; None when no width within the range reaches it.
    ``spent_deg``: the angle (deg) a :class:`LinkModel` of a width spends, if not its
    margin's (:func:`_view_spent`: the pointing sample's in-view level)."""
    s, distance = ctx.s, ctx.distance_m
    name = _beam_key(s).split(".")[-1]
    if not hasattr(s.transmitter.beam, name):  # a kind with no width key
        return None
    start = float(getattr(s.transmitter.beam, name))
    top = float(_field_hi(type(s.transmitter.beam), name))

    def margin_spent(model: LinkModel) -> float:
        margin = model.budget(distance).margin_db
        return math.degrees(error_for_loss(lambda e: model.beam_factor(distance, e), margin,
                                           math.radians(89.0)))

    spent = margin_spent if spent_deg is None else spent_deg

    def reaches(width: float) -> float:
        return spent(LinkModel(s.with_({_beam_key(s): width}))) - angle_deg

    grid = np.geomspace(start, top, BEAM_WIDTH_GRID)
    previous = start
    for width in grid[1:]:
        if reaches(float(width)) >= 0.0:
            return _up(_bisect(reaches, previous, float(width), BEAM_WIDTH_BISECTIONS))
        previous = float(width)
    return None


def _budget_short(ctx: _Link, m: Motion) -> np.ndarray:
    """Where along the motion the budget does not close (one bool a period): the received
    power at that period's distance and, for a beam fixed to the hull, its emission angle,
    the detector aligned (``LinkModel.received_w``), below the sensitivity."""
    model = ctx.model
    theta = np.radians(m.theta_deg) if not ctx.steered else np.zeros_like(m.distance_m)
    floor = math.log(model.sensitivity_w())
    return np.array([not (p > 0.0 and math.log(p) >= floor)
                     for p in (model.received_w(float(d), float(e))
                               for d, e in zip(m.distance_m, np.nan_to_num(theta),
                                               strict=True))], dtype=bool)


def _motion_budget_verdict(verdicts: list, ctx: _Link, m: Motion, angle_off: float,
                           pointing: dict, short: np.ndarray | None = None) -> None:
    """The budget at every period of the motion: its distance and, for a beam fixed to the
    hull, its emission angle, the detector aligned (``LinkModel.received_w``). A verdict when
    the link fails there more of the time than the fixed beam's angle alone (``angle_off``,
    judged at the start distance) explains: a random walk or waves that carry the hull
    beyond the range the start geometry's margin gives. ``short``: :func:`_budget_short`'s,
    when the caller has it."""
    if not _has_distance(m) or ctx.aligned.margin_db <= 0:
        return
    s = ctx.s
    down = float(np.mean(_budget_short(ctx, m) if short is None else short))
    pointing["budget along the motion: time it does not close"] = f"{down:.0%}"
    if down - angle_off < MOTION_BUDGET_EXTRA:
        return
    far = float(np.nanmax(m.distance_m))
    with_angle = "" if ctx.steered else " and the fixed beam's angle"
    what = (f"the motion carries the link where its budget does not close (the distance "
            f"{float(np.nanmin(m.distance_m)):.2f}-{far:.2f} m{with_angle}; aligned at "
            f"{ctx.distance_m:.2f} m the margin is {ctx.aligned.margin_db:+.2f} dB) "
            f"{down:.0%} of {_simulated(m, s)}")
    change = (f"raise {_power_key_text(s.transmitter)}, lower "
              "channel.bit_rate_bps, relax channel.target_ber, "
              + ("" if ctx.steered else f"widen {_beam_key(s)}, ")
              + "or hold the transmitter nearer (its drift's keys)")
    if down > FIXED_BEAM_OFF_FRACTION:
        verdicts.append(Verdict(INFEASIBLE, what, change))
    else:
        verdicts.append(Verdict(WARNING, what + ": the data link is down at least that "
                                "share of the time", change))


def _power_key(tx) -> tuple[str, str]:
    """(the transmitter's power key the scenario gave, the other one's name): a verdict names
    the key the user wrote, ``transmitter.average_power_w`` where the file gave the average
    over OOK's bits, else ``transmitter.optical_power_w`` (the on-state power)."""
    if tx.average_power_w is not None:
        return "transmitter.average_power_w", "optical_power_w"
    return "transmitter.optical_power_w", "average_power_w"


def _power_key_text(tx) -> str:
    """'transmitter.optical_power_w (or average_power_w)', the key the file gave first
    (:func:`_power_key`)."""
    key, other = _power_key(tx)
    return f"{key} (or {other})"


def _power_keys(s: Scenario, short_db: float, link) -> str:
    """The budget's keys to change, with the transmitter's power that closes it: the received
    power is proportional to ``transmitter.optical_power_w`` and the sensitivity does not
    depend on it, so the power times 10^(short/10) (rounded up) meets the target BER. At a
    bit rate beyond the fastest the link can run (:func:`_rate_verdict`) no power brings the
    link up: the rate comes first, and no power is named (it would be the impossible rate's)."""
    tx = s.transmitter
    if link.bit_rate_bps > link.max_bit_rate_bps:
        return (f"first bring channel.bit_rate_bps within the {link.max_bit_rate_bps:.4g} b/s "
                "the link can run (the bit rate's verdict: lower it or widen the receiver; "
                f"beyond it no power brings the link up), then raise {_power_key_text(tx)}, "
                "relax channel.target_ber, or shorten the link")
    if math.isinf(short_db):  # no light on the detector there: no power is enough (stress20)
        return ("no transmitter power closes it (none of the light reaches the detector "
                "there): lower the pointing error or widen the view")
    # beyond 100 dB short no power within any range closes it (a 5 km link: 10^2000, which
    # overflows a float): the power is then named without a figure, as above its range
    gain = 10.0 ** (short_db / 10.0) if short_db < 100.0 else math.inf
    if tx.average_power_w is None:
        now_w, needed_w = tx.optical_power_w, _up_or_inf(tx.optical_power_w * gain)
        other_w, top_w = needed_w / OOK_ON_OVER_AVERAGE, _field_hi(type(tx), "optical_power_w")
    else:  # the file gave the average: name it, the on-state power beside it
        now_w, needed_w = tx.average_power_w, _up_or_inf(tx.average_power_w * gain)
        other_w, top_w = needed_w * OOK_ON_OVER_AVERAGE, _field_hi(type(tx), "average_power_w")
    key, other = _power_key(tx)
    power = (f"raise {_power_key_text(tx)}" if needed_w > top_w else
             f"raise {key} from {now_w:.3g} W to >= {needed_w:.3g} W ({other} >= "
             f"{other_w:.3g} W; that closes it at 0 dB: each dB of margin kept for the scan, "
             "the tracker's error and fading is 1.26 times the power)")
    return (f"{power}, lower channel.bit_rate_bps, relax channel.target_ber, or shorten "
            "the link")


def _field_hi(config: type, name: str) -> float:
    """The upper end of a config field's documented range (``config.param``'s ``hi``)."""
    return next(f.metadata["hi"] for f in dataclasses.fields(config) if f.name == name)


def _field_lo(config: type, name: str) -> float:
    """The lower end of a config field's documented range (``config.param``'s ``lo``)."""
    return next(f.metadata["lo"] for f in dataclasses.fields(config) if f.name == name)


def _budget_verdicts(verdicts: list, s: Scenario, distance: float, aligned: Budget,
                     worst: Budget, range_aligned: float, range_servo: float, link
                     ) -> Verdict | None:
    """The budget at the start geometry; returns the verdict of a budget short aligned
    (None if it closes), which the motion may change (:func:`_approach_verdicts`)."""
    if aligned.margin_db < 0:
        where = ("the budget does not close at any distance" if range_aligned <= 0 else
                 f"the budget closes only within {range_aligned:.2f} m in this water")
        verdict = Verdict(INFEASIBLE, f"{where} (the link is {distance:.2f} m at the start: "
                          f"{_short_text(-aligned.margin_db)} dB short aligned)",
                          _power_keys(s, -aligned.margin_db, link))
        verdicts.append(verdict)
        return verdict
    if worst.margin_db < 0 and not math.isfinite(worst.margin_db):
        # Nothing of the beam reaches the detector at that error (past the receiver's view,
        # or the beam's): no power closes it, the keys are the error's and the view's.
        verdicts.append(Verdict(
            INFEASIBLE, f"at the pointing error the servos allow (beam "
            f"{worst.beam_error_deg:.3f} deg, detector {worst.detector_error_deg:.3f} deg off) "
            "none of the light reaches the detector: no transmitter power closes the budget",
            f"use finer servos (*.gimbal.backlash_deg, velocity_unit_rad_s, "
            f"encoder_counts_per_rev), or widen {_beam_key(s)} and the field of view "
            f"({_fov_keys(s)})"))
    elif worst.margin_db < 0:
        verdicts.append(Verdict(
            INFEASIBLE, f"at the pointing error the servos allow (beam "
            f"{worst.beam_error_deg:.3f} deg, detector {worst.detector_error_deg:.3f} deg off) "
            f"the budget is {_short_text(-worst.margin_db)} dB short (it closes within "
            f"{_range_text(range_servo)} there)",
            f"widen {_beam_key(s)}, use finer servos (*.gimbal.backlash_deg, "
            f"velocity_unit_rad_s, encoder_counts_per_rev), or "
            f"{_power_keys(s, -worst.margin_db, link)}"))
    return None


def _amplifier_noise_verdict(verdicts: list, s: Scenario, distance: float,
                             aligned: Budget) -> None:
    """A budget that closes aligned only because the data receiver's amplifier is taken as
    noise-free (``receiver.detector.amplifier_noise_nv_rthz`` = 0, the default: no op-amp
    named): with a typical part's voltage noise it does not close. A warning, naming the key:
    the noise it leaves out grows as the bit rate cubed across the detector's capacitance."""
    if getattr(s.receiver.detector, "amplifier_noise_nv_rthz", None) != 0.0:
        return
    typical = LinkModel(s.with_({"receiver.detector.amplifier_noise_nv_rthz":
                                 TYPICAL_AMPLIFIER_NOISE_NV_RTHZ})).budget(distance)
    if typical.margin_db >= 0.0:
        return
    verdicts.append(Verdict(
        WARNING, f"the budget closes aligned ({aligned.margin_db:+.2f} dB) with the data "
        "receiver's amplifier taken as noise-free (receiver.detector.amplifier_noise_nv_rthz "
        f"= 0, no op-amp named); with a typical low-noise part's "
        f"{TYPICAL_AMPLIFIER_NOISE_NV_RTHZ:g} nV/sqrt(Hz) it is "
        f"{_short_text(-typical.margin_db)} dB short at {s.channel.bit_rate_bps:.4g} b/s "
        "(its noise across the detector's capacitance grows as the bit rate cubed)",
        "give your amplifier's receiver.detector.amplifier_noise_nv_rthz, or lower "
        "channel.bit_rate_bps"))


def _rate_verdict(verdicts: list, s: Scenario, link) -> None:
    """OOK at ``channel.bit_rate_bps`` must be within the fastest rate the link can run
    (``Link.max_bit_rate_bps``: ``channel.max_bit_rate_bps``, else the Nyquist rate of the
    receiver's bandwidth); faster, its pulses smear into each other whatever the SNR. A
    ``channel.max_bit_rate_bps`` above the receiver's Nyquist rate is not the cap (the lesser
    is, ``optics/link.py``): a warning says so."""
    nyquist, cap_given = 2.0 * link.receiver_bandwidth_hz, s.channel.max_bit_rate_bps
    if cap_given is not None and cap_given > nyquist:
        verdicts.append(Verdict(
            WARNING, f"channel.max_bit_rate_bps = {cap_given:.4g} b/s is above twice the "
            f"receiver's {link.receiver_bandwidth_hz:.4g} Hz bandwidth: a faster transmitter "
            f"does not make the receiver faster, so the link runs at most {nyquist:.4g} b/s "
            "(Nyquist)",
            "give the receiver's own bandwidth (channel.receiver_bandwidth_hz, or "
            f"receiver.detector.load_ohm), or lower channel.max_bit_rate_bps to <= {nyquist:.4g}"))
    if link.bit_rate_bps <= link.max_bit_rate_bps:
        return
    given = cap_given is not None and cap_given < nyquist
    limit = ("channel.max_bit_rate_bps" if given else
             f"twice the receiver's {link.receiver_bandwidth_hz:.4g} Hz bandwidth (Nyquist)")
    widen = "channel.receiver_bandwidth_hz, receiver.detector.load_ohm"
    if not given and s.channel.receiver_bandwidth_hz is None:
        # The bandwidth is the RC pole 1 / (2 pi R C): the load that makes 2 B the bit rate.
        detector = link.detector
        load_ohm = _down(detector.config.load_ohm * link.max_bit_rate_bps / link.bit_rate_bps)
        widen = (f"receiver.detector.load_ohm from {detector.config.load_ohm:.4g} to <= "
                 f"{load_ohm:.4g} ohm (the RC pole with the part's"
                 + (" and the amplifier's" if detector.input_capacitance_f
                    != detector.part.capacitance_f else "")
                 + f" {detector.input_capacitance_f * 1e12:.3g} pF; its thermal noise 4kT/R "
                 "rises as the load falls), or channel.receiver_bandwidth_hz")
    verdicts.append(Verdict(
        INFEASIBLE, f"channel.bit_rate_bps = {link.bit_rate_bps:.4g} b/s is beyond the fastest "
        f"rate the link can run, {link.max_bit_rate_bps:.4g} b/s ({limit}): the BER and the "
        "budget at that rate assume a receiver fast enough for it",
        f"lower channel.bit_rate_bps to at most {link.max_bit_rate_bps:.4g}, or widen the "
        f"receiver ({widen})"
        + (", or raise channel.max_bit_rate_bps" if given else "")))


def _as_scenario(scenario) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    from uwoc_mj.resources import find_scenario

    if isinstance(scenario, dict):
        return from_dict(dict(scenario), "<dict>")
    if not isinstance(scenario, str | Path):
        raise UserInputError(f"check(): expected a Scenario, a shipped scenario's name, a "
                             f".toml path or a dict, got {type(scenario).__name__}")
    path = find_scenario(str(scenario))
    if "sweep" not in read_table(path):
        return load(path)
    from uwoc_mj.sweep import load_study

    return load_study(path)  # a study file: its scenario, as uwoc-mj check reads it
