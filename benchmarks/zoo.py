"""The zoo: links nobody tuned, drawn over the documented ranges, each tracked by the tracker
its optics call for with no per-scenario keys. docs/zoo.md.

    python benchmarks/zoo.py [--cases 200] [--half report|tune|all] [--jobs 2]
                             [--write docs/zoo.md] [--json F | --from-json F] [--save-worst DIR]
                             [--tracker KIND] [--import MODULE ...] [--duration-s S]
                             [--still-all] [--check] [--set SECTION.KEY=VALUE ...]
                             [--stress NAME ...]

Each case is drawn from its own generator (``--zoo-seed``, default 2026, with the case's
number and its attempt: :func:`case_rng`, so a case redrawn by a budget change moves no
other case) and numbered; even
numbers are the *tuning* half (any constant in the trackers may be chosen looking at them),
odd numbers the *report* half (only measured). A case draws: the receiver optics (bare
photodiode, lens-coupled photodiode with a focused or a defocused spot, quadrant detector,
a quarter each), one or two axes, distance 2-12 m, water preset, wavelength 450-560 nm, beam
(a Lambertian LED for the bare photodiode, a Gaussian laser or a narrow LED for the lenses)
and power, the transmitter's motion (still, sway, a current, a random walk), turbulence in a
quarter of the cases, the receiver's depth, the start error (inside 0.6 of the half field of
view in 60 % of the cases, 1.5-4 half fields of view outside in the rest) and the run's seed.
A draw is kept only if its aligned link budget closes: the data link's SNR at the bit rate,
aligned, at least the target BER's (``optics/link.py``), and the aligned pointing signal at
least 20 times its noise floor. Tracker by optics: bare -> target_motion, lens ->
circular_scan, quadrant -> quadrant; LQR on each axis; 60 s. ``--tracker KIND`` runs every
case with that registered tracker instead (a user's too: ``--import MODULE`` imports the module
that registers it, here and in every worker), ``--duration-s`` shortens the runs, and
``--still-all`` runs every case, not only the turbulent ones, also with the gimbal still.
``--set SECTION.KEY=VALUE`` (repeatable; the value TOML, ``estimator.hold_still=false``) sets a
key in every case after its tracker's table (``--tracker`` replaces the case's estimator
table with the kind alone, so a tracker's key is set here); a key the scenario does not have
or a bad value stops the run before it starts (exit 2). The still runs take the keys too, then
``STILL_GIMBAL``'s (a kind set drops the old kind's keys). ``--stress NAME`` (repeatable, or
comma-separated: :data:`STRESSES`) changes every case to a link the zoo does not draw (a 5 or
20 Hz control rate, a 120 s run, turbulence everywhere, waves, a worn or uncompensated servo,
turbid water, half as far again, half the field of view, every lens focused) before
``--set``; each result row names its stresses (``stress``).

Per case: in view (pointing loss under 10 dB) as a fraction of the run, RMS pointing error
over the second half, time to acquire (first step in view), whether it was then held (in
view >= 90 % of the time after acquiring), throughput; with turbulence, the same case with
the gimbal left still (``uwoc_mj.scenario.STILL_GIMBAL``: no control, the still kind: no
scan, no search) for comparison, its result marked ``open_loop`` and labelled with the
``tracker`` "still" (older saved results label it with the case's tracker: both are read);
the light available (``light_available``: the share of the run a perfectly pointed receiver
would have the transmitter's beam above the in-view level, :func:`aligned_light`;
``in_view_lit``: in view over those periods). The targets (:data:`TARGETS`): in view
>= 90 % of the time in >= 95 % of the quadrant cases, >= 90 % of the lens cases, >= 95 % of
the bare cases; from outside the field of view acquired within 15 s (median) and then held
in >= 90 %; under turbulence no case less in view than with the gimbal still.
They are reported over every case and over the light-available ones (light available >= 90 %
of the run): a miss of a case without the light is the link's (the transmitter's beam
walked off the receiver), not the tracker's.
Results saved before ``light_available`` was recorded say "not recorded".
Each miss (in view < 90 %) is listed with its light available, its in view while lit and,
with ``--check`` (the link-design check, ``uwoc-mj check``, run on each tracked case: its
``check_feasible`` and ``check_refusals`` in the results), the check's verdict.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

MARKER = "<!-- benchmarks/zoo.py writes below this line -->"
FAMILIES = ("bare", "lens_focused", "lens_defocused", "quadrant")
TRACKER_OF = {"bare": "target_motion", "lens_focused": "circular_scan",
              "lens_defocused": "circular_scan", "quadrant": "quadrant"}
PRESETS = ("pure_sea", "clear_ocean", "coastal", "coastal", "turbid_harbor")
IN_VIEW_LOSS_DB = 10.0
#: The report's optics groups and the share of each group's cases the targets ask to be in
#: view >= 90 % of the time.
GROUPS = (("bare", ("bare",)), ("lens", ("lens_focused", "lens_defocused")),
          ("lens_focused", ("lens_focused",)), ("lens_defocused", ("lens_defocused",)),
          ("quadrant", ("quadrant",)))
TARGETS = {"bare": 0.95, "lens": 0.90, "quadrant": 0.95}
#: A case is light-available when the light reaches the receiver (light_at_receiver) for at
#: least this share of its run, the share of the run the targets ask it to be in view.
LIGHT_SHARE = 0.9
DURATION_S = 60.0
#: The zoo's draw (``--zoo-seed``'s default), whose report half only the lead runs
#: (docs/zoo.md); other seeds (2027, 2028, ...) are development sets.
ZOO_SEED = 2026


#: The transmitters' wavelengths the zoo draws from (nm).
WAVELENGTH_RANGE_NM = (450.0, 560.0)


def _lens(rng, focused: bool, quadrant: bool) -> dict:
    from uwoc_mj.optics.receivers import min_f_number
    from uwoc_mj.optics.seawater import refractive_index

    focal = float(rng.uniform(0.015, 0.05))
    detector = float(rng.uniform(0.0015, 0.003))
    if quadrant:
        spot = float(rng.uniform(0.1, 0.4)) * detector
    elif focused:
        spot = float(rng.uniform(0.1, 0.3)) * detector
    else:
        spot = float(rng.uniform(0.6, 0.9)) * detector
    # No lens is faster than n_w / 2 (receivers.min_f_number, the detector in air: refused
    # since 25 Dec 2026, f/0.5 before phys20): a draw wider than focal over it at the zoo's
    # shortest wavelength (450 nm, the largest index: no case refused whatever its
    # wavelength, drawn after) is that fastest lens (the same draws, so every other case is
    # as before).
    fastest = min_f_number(float(refractive_index(WAVELENGTH_RANGE_NM[0])))
    aperture = min(float(rng.uniform(0.01, 0.05)), focal / fastest)
    return {"optics": "quadrant" if quadrant else "lens", "focal_length_m": focal,
            "detector_diameter_m": detector, "spot_diameter_m": spot,
            "aperture_diameter_m": aperture}


def half_fov_deg(receiver: dict) -> float:
    if receiver["optics"] == "bare":
        return 30.0
    return math.degrees(math.atan(receiver["detector_diameter_m"] / 2
                                  / receiver["focal_length_m"]))


def draw_case(rng: np.random.Generator, index: int) -> dict:
    """One scenario table (the TOML's shape) and what was drawn, before the budget check."""
    family = FAMILIES[(index // 2) % len(FAMILIES)]  # each half has every family
    d = float(rng.uniform(2.0, 12.0))
    two = bool(rng.random() < 0.6) or family == "quadrant"
    if family == "bare":
        receiver = {"optics": "bare"}
        beam = {"beam": "lambertian", "half_power_angle_deg": float(rng.uniform(10.0, 45.0)),
                "optical_power_w": float(10 ** rng.uniform(-1.3, 0.0))}
    else:
        receiver = _lens(rng, family == "lens_focused", family == "quadrant")
        if rng.random() < 0.75:
            beam = {"beam": "gaussian", "divergence_deg": float(rng.uniform(1.0, 8.0)),
                    "beam_waist_m": float(rng.uniform(5e-4, 3e-3)),
                    "optical_power_w": float(10 ** rng.uniform(-2.0, -0.5))}
        else:
            beam = {"beam": "lambertian", "half_power_angle_deg": float(rng.uniform(5.0, 20.0)),
                    "optical_power_w": float(10 ** rng.uniform(-1.0, 0.0))}
    fov = half_fov_deg(receiver)
    # The bearing swing the motion causes stays inside what the beam and the gimbal allow.
    motion = rng.choice(["still", "sway", "sway", "current", "random_walk"])
    beam_half = beam.get("divergence_deg", beam.get("half_power_angle_deg", 30.0))
    swing_deg = float(rng.uniform(0.3, 1.0)) * min(8.0, 0.8 * beam_half)
    amp = d * math.tan(math.radians(swing_deg))
    if motion == "still":
        drift = {"kind": "none"}
        current = [0.0, 0.0, 0.0]
    elif motion == "sway":
        drift = {"kind": "sway", "amplitude_m": [0.0, amp, 0.3 * amp if two else 0.0],
                 "period_s": float(rng.uniform(8.0, 30.0))}
        current = [0.0, 0.0, 0.0]
    elif motion == "current":
        drift = {"kind": "current", "variation_m_s": [0.0, float(rng.uniform(0.0, 0.02)), 0.0]}
        current = [0.0, float(rng.uniform(-0.01, 0.01)), 0.0]
        drift["variation_period_s"] = float(rng.uniform(30.0, 120.0))
    else:
        drift = {"kind": "random_walk", "sigma_n": float(rng.uniform(0.02, 0.2)),
                 "tau_s": float(rng.uniform(3.0, 20.0))}
        current = [0.0, 0.0, 0.0]
    inside = bool(rng.random() < 0.6)
    start = float(rng.uniform(0.0, 0.6) if inside else rng.uniform(1.5, 4.0)) * fov
    sign = 1.0 if rng.random() < 0.5 else -1.0
    receiver.update({"axes": ["pan", "tilt"] if two else ["pan"],
                     "initial_pan_deg": sign * start * (0.8 if two else 1.0)})
    if two:
        receiver["initial_tilt_deg"] = max(-50.0, min(50.0, float(rng.uniform(-0.6, 0.6))
                                                      * start))
    turbulence = bool(rng.random() < 0.25)
    channel = {"model": "physical"}
    if turbulence:
        channel.update({"scintillation_index": float(rng.uniform(0.01, 0.3)),
                        "coherence_time_s": float(rng.uniform(0.2, 2.0))})
    table = {
        "name": f"zoo_{index:03d}",
        "seed": int(rng.integers(0, 1000)),
        "duration_s": DURATION_S,
        "water": {"preset": str(rng.choice(PRESETS)), "current_m_s": current,
                  "surface_z_m": float(rng.uniform(4.0, 40.0))},
        "transmitter": {"position_m": [d, 0.0, 2.0],
                        "wavelength_nm": float(rng.uniform(*WAVELENGTH_RANGE_NM)),
                        **beam, "drift": drift},
        "receiver": receiver,
        "channel": channel,
        "estimator": {"kind": TRACKER_OF[family]},
        "controller": {"kind": "lqr"},
    }
    info = {"index": index, "family": family, "half": "tune" if index % 2 == 0 else "report",
            "distance_m": d, "two_axes": two, "motion": str(motion), "inside": inside,
            "start_deg": start, "half_fov_deg": fov, "turbulence": turbulence}
    return {"table": table, "info": info}


def _lens_only(keys):
    """A stress's keys for a lens receiver (``optics = "lens"``), none for the other optics."""
    return lambda table: keys(table["receiver"]) if table["receiver"]["optics"] == "lens" else {}


def _narrow(table: dict) -> dict:
    """Half the field of view: a bare photodiode's fov_deg halved, a lens's or a quadrant
    detector's focal length doubled (the detector and the spot as drawn)."""
    receiver = table["receiver"]
    if receiver["optics"] == "bare":
        return {"receiver.fov_deg": 30.0}
    return {"receiver.focal_length_m": min(1.0, 2.0 * receiver["focal_length_m"])}


def _far(table: dict) -> dict:
    """The transmitter half as far again (its motion as drawn)."""
    x, y, z = table["transmitter"]["position_m"]
    return {"transmitter.position_m": [1.5 * x, y, z]}


#: ``--stress NAME``: links the zoo does not draw, each a change made to every case after its
#: tracker's table and before ``--set`` (a function of the case's table: the keys it sets
#: there), with what it stands for (docs/zoo.md, "The trackers on links the zoo does not
#: draw"). Every case keeps its draw otherwise, so the stressed run is compared case by case
#: with the unstressed one.
STRESSES = {
    "fast": ("a 20 Hz control rate (controller.period_s 0.05)",
             lambda table: {"controller.period_s": 0.05}),
    "slow": ("a 5 Hz control rate (controller.period_s 0.2)",
             lambda table: {"controller.period_s": 0.2}),
    "long": ("a 120 s run", lambda table: {"duration_s": 120.0}),
    "scintillation": ("turbulence in every case, sigma_I^2 0.5 with a 0.5 s coherence time",
                      lambda table: {"channel.scintillation_index": 0.5,
                                     "channel.coherence_time_s": 0.5}),
    "waves": ("the transmitter on the documented waves (0.5 m, 8 s) instead of its motion",
              lambda table: {"transmitter.drift.kind": "waves"}),
    "backlash": ("a worn gimbal: 1 deg of backlash (the XM430's 0.25 deg four times)",
                 lambda table: {"receiver.gimbal.backlash_deg": 1.0}),
    "uncompensated": ("the servo's command path without backlash take-up or velocity-unit "
                      "error feedback (receiver.gimbal.compensation off)",
                      lambda table: {"receiver.gimbal.compensation": "off"}),
    "turbid": ("turbid harbour water in every case",
               lambda table: {"water.preset": "turbid_harbor"}),
    "far": ("the transmitter half as far again", _far),
    "narrow": ("half the field of view (bare fov_deg 30; a lens's focal length doubled)",
               _narrow),
    "focused": ("every lens focused: the spot 0.15 of the detector",
                _lens_only(lambda r: {"receiver.spot_diameter_m":
                                      0.15 * r["detector_diameter_m"]})),
}


def parse_stresses(names: list[str] | None, tool: str = "zoo.py") -> list[str]:
    """``--stress NAME`` arguments (repeatable, or comma-separated) as the :data:`STRESSES`
    names, in order, each once; an unknown name stops the tool (exit 2) naming it and the
    names there are."""
    chosen: list[str] = []
    for item in names or ():
        for name in (part.strip() for part in item.split(",")):
            if name not in STRESSES:
                print(f"{tool}: --stress {name!r}: expected one of {', '.join(STRESSES)}",
                      file=sys.stderr)
                raise SystemExit(2)
            if name not in chosen:
                chosen.append(name)
    return chosen


def stress_sets(table: dict, names: list[str]) -> dict:
    """The dotted keys the stresses ``names`` set in the case ``table``, later ones last."""
    sets: dict = {}
    for name in names:
        sets.update(STRESSES[name][1](table))
    return sets


def parse_sets(items: list[str] | None, tool: str = "zoo.py") -> dict:
    """``--set SECTION.KEY=VALUE`` arguments (a top-level key too: ``seed=3``) as dotted keys
    and their TOML-parsed values (``["estimator.hold_still=true"]`` ->
    ``{"estimator.hold_still": True}``). An item without ``=`` or a key, or whose value is
    not TOML, stops the tool (exit 2) naming it and what was expected."""
    import tomllib

    sets: dict = {}
    for item in items or ():
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not all(key.split(".")):
            _bad_set(tool, item, "expected SECTION.KEY=VALUE, e.g. estimator.hold_still=false")
        try:
            sets[key] = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            _bad_set(tool, item, f"the value {text.strip()!r} is not a TOML value (a string "
                     "is quoted: estimator.kind=\"belief\")")
    return sets


def _bad_set(tool: str, item: str, expected: str):
    print(f"{tool}: --set {item}: {expected}", file=sys.stderr)
    raise SystemExit(2)


def _stop(tool: str, error) -> None:
    """A scenario's own message for a bad key (UserInputError), under the tool's name: exit 2."""
    print(f"{tool}: {error}", file=sys.stderr)
    raise SystemExit(2) from None


def add_set_option(parser, runs: str, after: str | None = "the tracker's table") -> None:
    """The tools' ``--set SECTION.KEY=VALUE`` (repeatable; :func:`parse_sets` reads it into
    ``args.sets``), set in ``runs`` (after ``after``, when it is given)."""
    when = f", after {after}" if after else ""
    parser.add_argument("--set", dest="sets", action="append", default=[],
                        metavar="SECTION.KEY=VALUE", help=f"set this key (its value TOML) in "
                        f"{runs}{when}; may be repeated")


def check_sets(cases: list, kind: str, sets: dict, tool: str) -> None:
    """A bad ``--set`` stops the tool before any worker starts (exit 2, :func:`apply_sets`):
    tried on the first case's table with the tracker ``kind`` (the case is left as drawn)."""
    for case in cases[:1]:
        apply_sets({**case["table"], "estimator": {"kind": kind}}, sets, tool)


def check_overrides(scenario, overrides: dict, tool: str) -> None:
    """A bad ``--set`` stops a tool that hands its keys to ``uwoc_mj.simulate`` as
    ``overrides`` before any run starts (exit 2, the scenario's own message): ``overrides``
    set on ``scenario`` (a name, a file or a Scenario) as ``simulate`` sets them."""
    from uwoc_mj import load_scenario
    from uwoc_mj.errors import UserInputError
    from uwoc_mj.scenario import with_dotted

    try:
        with_dotted(load_scenario(scenario), overrides, "--set")
    except UserInputError as error:
        _stop(tool, error)


def apply_sets(table: dict, sets: dict, tool: str = "zoo.py") -> dict:
    """A copy of ``table`` (a scenario's TOML table) with ``sets``' dotted keys set
    (:func:`parse_sets`) as every dotted change is (``config.set_dotted``: each section made a
    table where the case has none; a kind set drops the keys of the kind it replaces), then
    read as a scenario (``scenario.from_dict``): a key it does not have, or a bad value, stops
    the tool (exit 2) with the scenario's own message, which names the key and what was
    expected. ``table`` itself is left as it was."""
    from uwoc_mj.config import set_dotted
    from uwoc_mj.errors import UserInputError
    from uwoc_mj.scenario import Scenario, from_dict

    if not sets:
        return table
    try:
        table = set_dotted(Scenario, table, sets, "--set")
        from_dict(table, "--set")
    except UserInputError as error:
        _stop(tool, error)
    return table


def budget_closes(table: dict) -> tuple[bool, float]:
    """Aligned: the data link meets its BER and the pointing signal is 20 noise floors up."""
    from uwoc_mj.scenario import from_dict
    from uwoc_mj.sim.hardware import build_chain, build_link

    s = from_dict(table, table["name"])
    link = build_link(s)
    d = s.transmitter.position_m[0] - s.receiver.position_m[0]
    c = s.water.attenuation_at(s.transmitter.wavelength_nm)
    power = (link.beam.collected_w(1.0, d, link.collecting_radius_m) * math.exp(-c * d)
             * link.data_detector.optical_gain * link.optics.aligned_fraction())
    snr = link.data_snr(power)
    chain = build_chain(s, link)
    pointing = power * chain.volts_per_watt
    return bool(snr >= link.required_snr and pointing >= 20 * chain.noise_floor_v()), snr


#: The most draws a case may take before its budget closes (the zoo's links are feasible).
MAX_TRIES_PER_CASE = 50


def case_rng(zoo_seed: int, index: int, attempt: int) -> np.random.Generator:
    """Case ``index``'s own stream for its ``attempt``-th draw: a case is what it is whatever
    the cases before it drew, so a change to the budget (a physics fix) redraws only the
    cases whose budget it moves, not every case after the first it moves."""
    return np.random.default_rng([zoo_seed, index, attempt])


def draw_zoo(n_cases: int, zoo_seed: int) -> list[dict]:
    """Cases 0 .. ``n_cases`` - 1, each its first draw whose budget closes (a draw that fails
    is drawn again from the case's next stream, :func:`case_rng`)."""
    cases = []
    for index in range(n_cases):
        for attempt in range(MAX_TRIES_PER_CASE):
            case = draw_case(case_rng(zoo_seed, index, attempt), index)
            ok, snr = budget_closes(case["table"])
            if ok:
                case["info"]["aligned_snr_db"] = 10 * math.log10(snr)
                case["info"]["attempt"] = attempt
                cases.append(case)
                break
        else:
            raise RuntimeError(f"zoo case {index}: no budget closed in {MAX_TRIES_PER_CASE} "
                               "draws")
    return cases


def development_cases(zoo_seed: int, half: str, only=None, stresses=()) -> list[dict]:
    """The first 200 cases of ``zoo_seed`` on ``half`` ("tune" or "all"), those numbered in
    ``only`` where it is given, each changed by the :data:`STRESSES` named in ``stresses``:
    a diagnostic's cases. The :data:`ZOO_SEED` draw's report half is refused (SystemExit):
    only the lead runs it (docs/zoo.md)."""
    if zoo_seed == ZOO_SEED and half != "tune":
        raise SystemExit(f"zoo seed {ZOO_SEED}: only --half tune (its report half is the "
                         "lead's, docs/zoo.md)")
    chosen = None if not only else set(only)
    cases = [c for c in draw_zoo(200, zoo_seed)
             if (half == "all" or c["info"]["half"] == half)
             and (chosen is None or c["info"]["index"] in chosen)]
    for case in cases:
        if stresses:
            case["table"] = apply_sets(case["table"], stress_sets(case["table"], stresses))
            case["info"]["stress"] = ",".join(stresses)
    return cases


def aligned_light(trace, s) -> tuple[np.ndarray, np.ndarray]:
    """(the pointing sample's noise-free signal a perfectly pointed receiver would have, the
    in-view level it would be judged against), both in V, per control period of the run of
    scenario ``s`` (a :class:`Scenario`) whose ``trace`` is given.

    The signal is ``optics/channel.py``'s x1 rho clear h with the detector's response at its
    peak, rho(0): the recorded ``x1`` (the beam's pattern at the recorded emission angle
    theta, the path's e^(-cd) / d^2), ``clear_fraction`` (the aperture's share that sees the
    LED) and ``fading``. The level is ``metrics.in_view_sigmas`` times the pointing chain's
    noise floor, as the run judges in view (``sim/end.py``), at the gain the chain's
    automatic gain takes on that signal: the run's own chain, fed the aligned light period by
    period without noise (``uwoc-mj check`` judges the aligned sample at the start so)."""
    from uwoc_mj.sim.hardware import build_chain, build_link

    link = build_link(s)
    chain = build_chain(s, link)
    peak = link.optics.respond(0.0, 0.0, 1.0)
    gain = trace["clear_fraction"] * trace["fading"]
    signal_v = trace["x1"] * peak.fraction * gain
    level_v = np.empty_like(signal_v)
    quiet = (0.0, 0.0, 0.0, 0.0)
    for k in range(signal_v.size):
        if link.optics.has_quadrants:
            chain.read_quadrants(float(trace["x1"][k]), peak.quadrants, float(gain[k]), quiet)
        else:
            chain.read(float(signal_v[k]), float(signal_v[k]) / chain.volts_per_watt, 0.0)
        level_v[k] = s.metrics.in_view_sigmas * chain.noise_floor_v()
    return signal_v, level_v


def light_at_receiver(trace, s) -> np.ndarray:
    """Per control period, whether a perfectly pointed receiver would have the transmitter in
    view: a clear line of sight and :func:`aligned_light`'s signal at or above its level."""
    signal_v, level_v = aligned_light(trace, s)
    return (trace["clear_fraction"] > 0.0) & (signal_v >= level_v)


def design_verdict(table: dict, motion_s: float | None = None) -> dict:
    """The link-design check's verdict on a case's ``table`` (``uwoc_mj.design.check``, its
    own motion of ``motion_s``, None its default): ``check_feasible``, the refusing
    verdicts' lines, ``check_refusals``, and the warnings', ``check_warnings``; a check that
    fails says so in ``check_error``."""
    from uwoc_mj.design.check import INFEASIBLE, WARNING, check

    try:
        result = check(table, motion_s=motion_s)
    except Exception as error:  # noqa: BLE001 - a check that fails is a result
        return {"check_error": f"{type(error).__name__}: {error}"}
    return {"check_feasible": bool(result.feasible),
            "check_refusals": [v.line() for v in result.verdicts if v.level == INFEASIBLE],
            "check_warnings": [v.line() for v in result.verdicts if v.level == WARNING]}


def verdict_text(result: dict) -> str:
    """The check's verdict as the report gives it: passed, refused (the first refusal's
    line, cut), failed, or not checked (a run made without ``--check``)."""
    if "check_error" in result:
        return f"check failed: {result['check_error'][:60]}"
    if "check_feasible" not in result:
        return "not checked"
    if result["check_feasible"]:
        return "passed"
    first = result["check_refusals"][0] if result["check_refusals"] else ""
    more = len(result["check_refusals"]) - 1
    return f"refused: {first[:90]}" + (f" (+{more})" if more > 0 else "")


def run_case(case: dict, open_loop: bool = False, checked: bool = False) -> dict:
    """One run of ``case`` (with the gimbal still: ``open_loop``); ``checked``: a tracked
    run's row also has the link-design check's verdict on it (:func:`design_verdict`)."""
    import uwoc_mj
    from uwoc_mj.scenario import STILL_GIMBAL

    table = json.loads(json.dumps(case["table"]))
    # A still run is labelled with the kind it ran (``open_loop`` true beside it, as in results
    # saved before, which label it with the case's tracker).
    tracker = STILL_GIMBAL["estimator.kind"] if open_loop else table["estimator"]["kind"]
    case = {**case, "info": {**case["info"], "tracker": tracker}}
    started = time.perf_counter()
    try:
        r = uwoc_mj.simulate(table, overrides=STILL_GIMBAL if open_loop else None)
    except Exception as error:  # noqa: BLE001 - a case that fails is a result
        return {**case["info"], "open_loop": open_loop,
                "error": f"{type(error).__name__}: {error}"}
    tr, m = r.trace, r.metrics
    t = tr["t_s"]
    seen = tr["pointing_loss_db"] < IN_VIEW_LOSS_DB
    total = np.degrees(np.hypot(tr["phi_rad"], np.nan_to_num(tr["tilt_rad"])))
    half = total[total.size // 2:]
    first = int(np.argmax(seen)) if seen.any() else None
    after = seen[first:] if first is not None else np.array([], bool)
    lit = light_at_receiver(tr, r.scenario)
    return {**case["info"], "open_loop": open_loop,
            "in_view": float(np.mean(seen)), "rms_deg": float(np.sqrt(np.mean(half ** 2))),
            "acquire_s": float(t[first]) if first is not None else None,
            "held": bool(after.size and np.mean(after) >= 0.9),
            "throughput_mbps": m["throughput_bps"] / 1e6,
            "saturated": m["saturated_fraction"], "wall_s": time.perf_counter() - started,
            "light_available": float(np.mean(lit)),
            "in_view_lit": float(np.mean(seen[lit])) if lit.any() else None,
            **(design_verdict(table) if checked and not open_loop else {})}


def acquisition(outside: list[dict]) -> tuple[float, float]:
    """(the median time to first light in s, never acquired counted as inf; the share of
    the cases acquired within 15 s and then held) of the cases started outside the view."""
    times = [r["acquire_s"] if r["acquire_s"] is not None else math.inf for r in outside]
    held = sum(r["acquire_s"] is not None and r["acquire_s"] <= 15.0 and r["held"]
               for r in outside)
    return float(np.median(times)), held / len(outside)


def summarise(results: list[dict], half: str) -> str:
    closed = [r for r in results if not r["open_loop"]]
    duration = closed[0].get("duration_s", DURATION_S) if closed else DURATION_S
    lines = [f"Half: {half} ({len(closed)} cases, {duration:.0f} s each).", "",
             "| optics | tracker | cases | in view >= 90 % | median in view | median RMS "
             "(deg, 2nd half) | median throughput (Mb/s) | failed runs |",
             "|---|---|---|---|---|---|---|---|"]
    verdicts = []
    targets = TARGETS
    for group, fams in GROUPS:
        rows = [r for r in closed if r["family"] in fams]
        ok = [r for r in rows if "error" not in r]
        if not rows:
            continue
        good = sum(r["in_view"] >= 0.9 for r in ok)
        share = good / len(rows)
        def med(key, rows=ok):
            return f"{np.median([r[key] for r in rows]):.3g}" if rows else "–"

        trackers = sorted({r.get("tracker", TRACKER_OF[r["family"]]) for r in rows})
        lines.append(f"| {group} | {', '.join(trackers)} | {len(rows)} | {good} "
                     f"({100 * share:.0f} %) | {med('in_view')} | {med('rms_deg')} | "
                     f"{med('throughput_mbps')} | {len(rows) - len(ok)} |")
        if group in targets:
            verdicts.append(f"- {group}: in view >= 90 % in {100 * share:.0f} % of cases "
                            f"(target {100 * targets[group]:.0f} %): "
                            f"{'met' if share >= targets[group] else 'NOT met'}")
    outside = [r for r in closed if not r["inside"] and "error" not in r]
    if outside:
        median, held = acquisition(outside)
        verdicts.append(f"- started outside the field of view ({len(outside)} cases): median "
                        f"time to acquire {median:.1f} s (target <= 15 s), acquired within 15 s "
                        f"and held in {100 * held:.0f} % (target 90 %): "
                        f"{'met' if median <= 15.0 and held >= 0.9 else 'NOT met'}")
    pairs, still = {}, {}
    for r in results:
        if "error" in r:
            continue
        if r["turbulence"]:
            pairs.setdefault(r["index"], {})[r["open_loop"]] = r
        still.setdefault(r["index"], {})[r["open_loop"]] = r
    both = [p for p in still.values() if len(p) == 2]
    if len(both) > len(pairs):
        lines_still = [f"- against the gimbal left still ({len(both)} cases): in view less of "
                       f"the time in {sum(p[False]['in_view'] < p[True]['in_view'] for p in both)}"
                       ", more in "
                       f"{sum(p[False]['in_view'] > p[True]['in_view'] for p in both)}"]
        for fam in FAMILIES:
            fp = [p for p in both if p[False]["family"] == fam]
            if fp:
                lines_still.append(
                    f"  - {fam}: median in view {np.median([p[False]['in_view'] for p in fp]):.3g}"
                    f" tracked, {np.median([p[True]['in_view'] for p in fp]):.3g} still; in view "
                    f">= 90 %: {sum(p[False]['in_view'] >= 0.9 for p in fp)} tracked, "
                    f"{sum(p[True]['in_view'] >= 0.9 for p in fp)} still, of {len(fp)}")
    else:
        lines_still = []
    worse = [i for i, p in pairs.items()
             if len(p) == 2 and p[False]["in_view"] < p[True]["in_view"]]
    if pairs:
        verdicts.append(f"- turbulence ({len(pairs)} cases): in view less than the still gimbal in "
                        f"{len(worse)}: {'met' if not worse else 'NOT met'}"
                        + (f" (cases {', '.join(map(str, sorted(worse)))})" if worse else ""))
    lines += ["", *verdicts, *failed_lines(results), *lines_still, "", *light_lines(results),
              *miss_lines(results),
              "",
              "By condition (cases in view >= 90 % of the time / cases):", "",
              "| optics | calm, started inside | calm, outside | turbulence, inside | "
              "turbulence, outside |", "|---|---|---|---|---|"]
    for fam in FAMILIES:
        cells = []
        for turbulent in (False, True):
            for inside in (True, False):
                rows = [r for r in closed if r["family"] == fam and "error" not in r
                        and r["turbulence"] == turbulent and r["inside"] == inside]
                cells.append(f"{sum(r['in_view'] >= 0.9 for r in rows)}/{len(rows)}")
        lines.append(f"| {fam} | " + " | ".join(cells) + " |")
    lines += ["", "Worst cases (lowest in view first):", "",
              "| case | optics | axes | d (m) | motion | start (half FOVs) | turbulence | "
              "in view | RMS (deg) | light available | in view while lit |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted([r for r in closed if "error" not in r], key=lambda r: r["in_view"])[:12]:
        lines.append(f"| {r['index']} | {r['family']} | {2 if r['two_axes'] else 1} | "
                     f"{r['distance_m']:.1f} | {r['motion']} | "
                     f"{r['start_deg'] / r['half_fov_deg']:.2f} | "
                     f"{'yes' if r['turbulence'] else 'no'} | {r['in_view']:.2f} | "
                     f"{r['rms_deg']:.2f} | {_share(r.get('light_available'), r)} | "
                     f"{_share(r.get('in_view_lit'), r)} |")
    return "\n".join(lines)


def failed_lines(results: list[dict]) -> list[str]:
    """The runs that raised, each distinct error with its cases: every table after the first
    leaves them out (the light-available counts, the conditions, the worst cases), so without
    this a tracker that fails in most cases read "met over the light-available cases" on the
    few it finished (fresh20, 25 Dec 2026: 23 of 42 runs of a user's tracker raised an
    AttributeError, and the summary said only "failed runs 7" in its first table)."""
    failed = [r for r in results if "error" in r]
    if not failed:
        return []
    by_error: dict[str, list[str]] = {}
    for r in failed:
        label = f"{r['index']}{' (still)' if r['open_loop'] else ''}"
        by_error.setdefault(r["error"], []).append(label)
    lines = [f"- {len(failed)} of {len(results)} runs failed, left out of every table below "
             "(NOT met where the targets count them):"]
    for error, cases in by_error.items():
        lines.append(f"  - {error[:300]}: cases {', '.join(cases)}")
    return lines


def _share(value: float | None, result: dict) -> str:
    if "light_available" not in result:
        return "not recorded"
    return "–" if value is None else f"{value:.2f}"


def light_lines(results: list[dict]) -> list[str]:
    """The targets over every case and over the light-available ones (the light reaches the
    receiver, pointed perfectly, >= LIGHT_SHARE of the run: :func:`light_at_receiver`), with
    the still gimbal's figures beside the tracker's, and each miss (in view < 90 %) named as
    the tracker's (light available) or the link's (not)."""
    closed = [r for r in results if not r["open_loop"] and "error" not in r]
    if not closed:
        return []
    missing = [r for r in closed if "light_available" not in r]
    if missing:
        return [f"Light available: not recorded ({len(missing)} of the {len(closed)} runs "
                "predate the light_available field; run the cases again to record it)."]
    still = {r["index"]: r for r in results
             if r["open_loop"] and "error" not in r and "light_available" in r}

    def lit(r):
        return r["light_available"] >= LIGHT_SHARE

    def held(rows):
        return sum(r["in_view"] >= 0.9 for r in rows)

    def still_count(rows):
        paired = [still[r["index"]] for r in rows if r["index"] in still]
        return f"{held(paired)} of {len(paired)}" if paired else "–"

    lines = [f"Light available (pointed perfectly, the receiver would have the transmitter's "
             f"beam above the in-view level, metrics.in_view_sigmas noise floors, for >= "
             f"{100 * LIGHT_SHARE:.0f} % of the run; without it a receiver-side tracker has "
             "samples for less of the run, and a miss is counted the link's: docs/zoo.md). In "
             "view >= 90 % of the time, tracked and with the gimbal still:",
             "", "| optics | cases | light-available | all cases: tracked | still | "
             "light-available: tracked | still | misses, light available (the tracker's) | "
             "misses, light not available (the link's) |",
             "|---|---|---|---|---|---|---|---|---|"]
    verdicts = []
    for group, fams in GROUPS:
        rows = [r for r in closed if r["family"] in fams]
        if not rows:
            continue
        lit_rows = [r for r in rows if lit(r)]
        mine = [r["index"] for r in lit_rows if r["in_view"] < 0.9]
        link = [r["index"] for r in rows if not lit(r) and r["in_view"] < 0.9]
        lines.append(f"| {group} | {len(rows)} | {len(lit_rows)} | {held(rows)} | "
                     f"{still_count(rows)} | {held(lit_rows)} | {still_count(lit_rows)} | "
                     f"{', '.join(map(str, mine)) or '–'} | "
                     f"{', '.join(map(str, link)) or '–'} |")
        if group in TARGETS:
            share_all = held(rows) / len(rows)
            text = (f"- {group}: in view >= 90 % in {100 * share_all:.0f} % of all "
                    f"{len(rows)} cases")
            if lit_rows:
                share = held(lit_rows) / len(lit_rows)
                text += (f", in {100 * share:.0f} % of the {len(lit_rows)} light-available "
                         f"(target {100 * TARGETS[group]:.0f} %): "
                         f"{'met' if share >= TARGETS[group] else 'NOT met'} over the "
                         "light-available cases")
            else:
                text += ", none light-available"
            verdicts.append(text)
    outside = [r for r in closed if not r["inside"] and lit(r)]
    if outside:
        median, share = acquisition(outside)
        met = median <= 15.0 and share >= 0.9
        verdicts.append(f"- started outside the field of view, light-available "
                        f"({len(outside)} cases): median time to acquire {median:.1f} s, "
                        f"acquired within 15 s and held in {100 * share:.0f} % (targets "
                        f"<= 15 s, 90 %): {'met' if met else 'NOT met'}")
    return [*lines, "", *verdicts]


def miss_lines(results: list[dict]) -> list[str]:
    """Every tracked case in view under 90 % of the run, the light's first (light available
    most, in view least): its light available and in view while lit (whose miss it is: the
    tracker's where the light is available, the link's where not) and the link-design
    check's verdict where the run recorded it (``--check``)."""
    misses = [r for r in results if not r["open_loop"] and "error" not in r
              and r["in_view"] < 0.9]
    if not misses:
        return []
    lines = ["", "Each miss (in view < 90 % of the run), the light available first:", "",
             "| case | optics | motion | turbulence | light available | in view | "
             "in view while lit | whose | the design check |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(misses, key=lambda r: (-r.get("light_available", 2.0), r["in_view"])):
        light = r.get("light_available")
        whose = ("–" if light is None else
                 "the tracker's" if light >= LIGHT_SHARE else "the link's")
        lines.append(f"| {r['index']} | {r['family']} | {r['motion']} | "
                     f"{'yes' if r['turbulence'] else 'no'} | {_share(light, r)} | "
                     f"{r['in_view']:.3f} | {_share(r.get('in_view_lit'), r)} | {whose} | "
                     f"{verdict_text(r)} |")
    return lines


def _import_all(modules: list[str]) -> None:
    """Import the modules that register a user's kinds (in each worker too)."""
    import importlib

    for name in modules:
        importlib.import_module(name)


def run_cases(chosen: list[dict], jobs_n: int, still_all: bool = False,
              modules: list[str] | None = None, checked: bool = False) -> list[dict]:
    """Each case, and with turbulence (every case: ``still_all``) the same case with the
    gimbal still (``STILL_GIMBAL``), on ``jobs_n`` processes that first import ``modules``;
    ``checked``: each tracked run with the link-design check's verdict (:func:`run_case`)."""
    jobs = [(c, False, checked) for c in chosen] + [(c, True, False) for c in chosen
                                                    if still_all or c["info"]["turbulence"]]
    started, results = time.perf_counter(), []
    with ProcessPoolExecutor(max_workers=jobs_n, initializer=_import_all,
                             initargs=(list(modules or ()),)) as pool:
        for i, result in enumerate(pool.map(run_case, *zip(*jobs, strict=True))):
            results.append(result)
            if (i + 1) % 10 == 0 or i + 1 == len(jobs):
                print(f"[zoo] {i + 1}/{len(jobs)} runs, {time.perf_counter() - started:.0f} s",
                      file=sys.stderr, flush=True)
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--zoo-seed", type=int, default=ZOO_SEED)
    parser.add_argument("--half", choices=("report", "tune", "all"), default="tune",
                        help="the tuning half unless asked (default tune): the report half is "
                        "for measuring, never for choosing (docs/zoo.md)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--only", type=int, nargs="*", help="run only these case numbers")
    parser.add_argument("--json", type=Path, help="write every result here")
    parser.add_argument("--write", type=Path, help="replace the zoo section of this file")
    parser.add_argument("--save-worst", type=Path, help="write the worst cases' TOML here")
    parser.add_argument("--from-json", type=Path,
                        help="summarise the results a --json run saved, instead of running")
    parser.add_argument("--tracker", help="run every case with this registered tracker kind "
                        "(estimator.kind) instead of the one its optics call for")
    parser.add_argument("--import", dest="modules", action="append", default=[],
                        metavar="MODULE", help="import this module first (it registers a "
                        "user's kinds); may be repeated")
    parser.add_argument("--duration-s", type=float, help="each run's length (default 60 s)")
    parser.add_argument("--still-all", action="store_true",
                        help="run every case also with the gimbal still, not only the "
                        "turbulent ones")
    parser.add_argument("--check", action="store_true",
                        help="also run the link-design check on every tracked case: its "
                        "verdict goes in the results and beside each miss in the report")
    parser.add_argument("--stress", dest="stresses", action="append", default=[],
                        metavar="NAME", help="change every case so (before --set): "
                        + "; ".join(f"{k}: {v[0]}" for k, v in STRESSES.items())
                        + "; may be repeated")
    add_set_option(parser, "every case")
    args = parser.parse_args()
    sets = parse_sets(args.sets)
    stresses = parse_stresses(args.stresses)
    _import_all(args.modules)
    if args.tracker is not None:
        from uwoc_mj.tracking.trackers import TRACKERS

        if args.tracker not in TRACKERS:
            sys.exit(f"zoo.py: --tracker: expected a registered tracker kind "
                     f"({', '.join(TRACKERS.names())}), got {args.tracker!r}")
    cases = draw_zoo(args.cases, args.zoo_seed)
    for case in cases:
        if args.tracker is not None:
            case["table"]["estimator"] = {"kind": args.tracker}
        if args.duration_s is not None:
            case["table"]["duration_s"] = args.duration_s
        case["table"] = apply_sets(case["table"], {**stress_sets(case["table"], stresses),
                                                   **sets})
        case["info"]["duration_s"] = case["table"]["duration_s"]
        if stresses:
            case["info"]["stress"] = ",".join(stresses)
    chosen = [c for c in cases if args.half == "all" or c["info"]["half"] == args.half]
    if args.only:
        chosen = [c for c in chosen if c["info"]["index"] in set(args.only)]
    half = args.half
    if args.from_json:
        results = json.loads(args.from_json.read_text())
        halves = {r["half"] for r in results}  # the file's own, not --half's default
        half = halves.pop() if len(halves) == 1 else "all"
    else:
        results = run_cases(chosen, args.jobs, args.still_all, args.modules, args.check)
    text = summarise(results, half)
    print(text)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    if args.save_worst:
        from uwoc_mj.config import dumps_toml

        args.save_worst.mkdir(parents=True, exist_ok=True)
        by_index = {c["info"]["index"]: c for c in cases}
        for r in sorted([r for r in results if not r["open_loop"] and "error" not in r],
                        key=lambda r: r["in_view"])[:12]:
            table = by_index[r["index"]]["table"]
            (args.save_worst / f"{table['name']}.toml").write_text(dumps_toml(table))
    if args.write:
        path = args.write
        head = path.read_text().split(MARKER)[0]
        path.write_text(f"{head}{MARKER}\n\n{text}\n")


if __name__ == "__main__":
    main()
