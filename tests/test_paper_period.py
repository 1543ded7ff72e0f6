"""The paper tracker's tracking period compiled whole (tracking/period.c's paper_period, the
supervisor's steady path included) against the Python methods it stands for
(Supervisor.tick and Supervisor.command, PaperTracker.step), on one axis (the paper's filter)
and on two (the joint filter, five states or six with x1's change per period): the same
numbers and the same state after every period, on each branch it takes, the move's test
against the fading decided alike a billionth either side of its bound, and the same traces
from the loop."""

import collections
import dataclasses
import math

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.runner import Run
from uwoc_mj.tracking import kalman_native
from uwoc_mj.tracking.readings import Reading

pytestmark = pytest.mark.skipif(kalman_native.paper_period() is None,
                                reason="the compiled period is not built")

#: What the comparison leaves out: the objects both supervisors share by construction, and
#: the callables and tables a period never changes.
_SKIP = {"compiled_period", "period_plan", "table", "qpd_table", "controllers", "search",
         "_controls", "_float_commands", "tracker", "_kernel", "_native", "_window", "_h",
         "_held", "_paper_step", "_two_axis_step", "_constants", "F", "B", "R", "_x0", "_p0",
         "_q0", "_zero_u", "_fit_scan", "_own_fading_allows"}


def _canon(value, depth=0):
    """``value`` as nested tuples of exact reprs (a float's repr is its bits: -0.0 and nan
    included), recursing into the state objects of a period."""
    if isinstance(value, np.ndarray):
        return ("array", value.shape, repr(value.tolist()))
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return (type(value).__name__, tuple(_canon(v, depth) for v in value))
    if isinstance(value, dict):
        return tuple((k, _canon(v, depth)) for k, v in sorted(value.items()) if k not in _SKIP)
    if callable(value) and not hasattr(value, "__dict__"):
        return "callable"
    if hasattr(value, "__dict__") and depth < 3:
        return (type(value).__name__, _canon(vars(value), depth + 1))
    if isinstance(value, (int, str, bool, type(None))):
        return repr(value)
    return type(value).__name__  # an object of slots: the filter's arrays, compared apart


def _state(sup):
    """Everything a period may change: the supervisor's, its tracker's (the filter, its
    state and its fading estimate; another kind's models), the turn's light and fading."""
    ekf = getattr(sup.tracker, "ekf", None)
    if ekf is None:
        return _canon(vars(sup)), _canon(vars(sup.tracker))
    kf = ekf._kf
    return (_canon(vars(sup)), _canon(vars(ekf)), _canon(vars(sup.tracker)),
            _canon((kf.x, kf.P, kf.Q)))


#: The layouts the compiled period takes: the paper's filter on one axis, the joint filter
#: on two (five states), and on two with x1's change per period (six: a steered partner);
#: and around another kind's own step (kalman_native.steady_period): the target-motion
#: tracker on one axis (tracking_sway's), the circular scan on two (laser_narrow_fov's).
PAPER_LAYOUTS = ("one axis", "two axes", "two axes, x1's rate")
_SHIPPED = {"target motion": "tracking_sway", "circular scan": "laser_narrow_fov",
            "quadrant": "reacquire", "quadrant, narrow": "narrow_link"}
LAYOUTS = PAPER_LAYOUTS + tuple(_SHIPPED)


def _scenario_of(layout, seconds, scintillation=0.0):
    """The default scenario (with ``layout``'s axes), or the shipped one with ``layout``'s
    tracker, for ``seconds``; with ``scintillation`` the channel's scintillation index
    (coherence 0.2 s)."""
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import scenarios_dir

    if layout in _SHIPPED:
        name = _SHIPPED[layout]
        s = sc.with_overrides(sc.load(scenarios_dir() / f"{name}.toml"), duration_s=seconds,
                              where=name)
    else:
        s = scenario(duration_s=seconds, **(
            {} if layout == "one axis" else {"receiver": {"axes": ["pan", "tilt"]}}))
    if scintillation:
        s = sc.with_dotted(s, {"channel.scintillation_index": scintillation,
                               "channel.coherence_time_s": 0.2}, "the test")
    return s


def _twins(layout="one axis", seconds=1.0, scintillation=0.0):
    """Two supervisors of ``layout``'s scenario's receiver (:func:`_scenario_of`), built
    alike: compiled, reference."""
    from uwoc_mj.tracking.two_axis_ekf import X1_RATE_Q_V2, TwoAxisEKF

    supervisors = []
    for _ in range(2):
        s = _scenario_of(layout, seconds, scintillation)
        run = Run(s)
        end = run.loop.receiver
        end.begin()
        sup = end.pointing.supervisor
        if layout == "two axes, x1's rate":  # the joint filter as a steered partner has it
            tracker = sup.tracker
            tracker.ekf = TwoAxisEKF(dataclasses.replace(tracker.ekf.settings,
                                                         x1_rate_q=X1_RATE_Q_V2))
            tracker.reset()
            sup.begin()
        supervisors.append(sup)
    compiled, reference = supervisors
    assert compiled.compiled_period is not None
    if layout not in _SHIPPED:
        assert compiled.tracker.ekf._kf.x.size == {"one axis": 3, "two axes": 5}.get(layout, 6)
    reference.compiled_period = None
    return compiled, reference


def _period(sup, k, reading, signal, applied, gimbal, variance, rate_now, taken):
    """Period k as End._steer runs it: the compiled call where it takes the period, else
    (and with compiled_period None, always) tick, command and scan_deg(k + 1): (the tick,
    u, the next scan). ``taken`` counts the branches
    the compiled call took."""
    if sup.compiled_period is not None:
        before = (sup.gated, sup.divergences)
        got = sup.compiled_period(sup, reading, signal, applied, gimbal, variance, False,
                                  rate_now, k + 1, sup.period_plan)
        if got is not None:
            tick, u, scan = got
            assert (u is None) == (scan is None)
            taken["whole" if u is not None else "command left"] += 1
            taken["gated"] += sup.gated > before[0]
            taken["diverged"] += sup.divergences > before[1]
            taken["rejected"] += bool(getattr(getattr(sup.tracker, "ekf", sup.tracker),
                                              "rejected", False))
            if u is None:
                u, scan = sup.command(tick, rate_now), sup.scan_deg(k + 1)
            return tick, u, scan
        taken["declined"] += 1
    tick = sup.tick(reading, signal, applied, (0.0, 0.0), gimbal, variance, False)
    return tick, sup.command(tick, rate_now), sup.scan_deg(k + 1)


def _drive(sup, events, taken, periods=260, seed=3):
    """``periods`` periods of a crude plant on the supervisor's axes (the gimbal turns by
    eq. 6's rate, the target at a bearing of 2 deg (and -1.5 deg in tilt), V_d = x1
    g(|phi + psi|) times a fading, with noise), with ``events(k)`` a dict of what to do to
    period k: "dark", "v_scale", "fading", "jump_deg", "new_scan", "kick" (added to the
    filter's rate estimate, in place: an estimate run away). Yields each period's (tick, u,
    the next scan)."""
    rng = np.random.default_rng(seed)
    axes = sup.n_axes
    target = [2.0, -1.5][:axes]
    gimbal, rate, u_prev = [0.0] * axes, [0.0] * axes, [0.0] * axes
    psi = sup.scan_deg(0)
    x1 = 5.0
    for k in range(periods):
        e = events(k)
        target = [t + e.get("jump_deg", 0.0) * (1.0, 0.4)[a] for a, t in enumerate(target)]
        paper = hasattr(sup.tracker, "scan_sequence")  # the paper tracker's scan and filter
        if e.get("new_scan") and paper:  # a pattern of half the angles: its table and turn anew
            sup.tracker.scan_sequence = tuple(0.5 * a for a in sup.tracker.scan_sequence)
        if paper:
            sup.tracker.ekf._kf.x[2] += e.get("kick", 0.0)
        applied = list(u_prev)
        for a in range(axes):
            rate[a] += u_prev[a]
            gimbal[a] += rate[a]
        phi = [g - t for g, t in zip(gimbal, target, strict=True)]  # eq. 6: the rate adds
        fading = math.exp(e.get("fading", 0.02) * rng.standard_normal())
        theta = math.hypot(*[phi[a] + psi[a] for a in range(axes)])
        v = x1 * sup.table.at(theta) * fading + 0.01 * rng.standard_normal()
        v *= e.get("v_scale", 1.0)
        if e.get("dark"):
            v = 0.0
        signal = v >= 0.05
        psi_deg = (psi[0], psi[1] if axes == 2 else 0.0)
        reading = Reading(v, psi_deg, (0.0, 0.0), None, e.get("extra", 0.0), False)
        got = _period(sup, k, reading, signal, applied, tuple(gimbal), 1e-4, rate, taken)
        u_prev = list(got[1])
        psi = got[2]
        yield got


def _events(k):
    if 40 <= k < 44 or 200 <= k < 230:  # a short blockage (coasting), then a loss
        return {"dark": True}
    if k in (60, 61, 62):  # outliers: the gate rejects two, the third is taken
        return {"v_scale": 40.0}
    if 80 <= k < 130:  # strong fading: moves held against it
        return {"fading": 0.6}
    if k == 150:  # the target jumps out of the estimate's view: a divergence, a refit
        return {"jump_deg": 25.0}
    if k == 170:  # the rate estimate beyond the gimbal's limit: a divergence, a refit
        return {"kick": 40.0}
    if k == 180:
        return {"new_scan": True}
    return {}


@pytest.mark.parametrize("layout", PAPER_LAYOUTS)
def test_the_compiled_period_keeps_every_number_and_state_of_the_python_one(layout):
    compiled, reference = _twins(layout)
    taken = collections.Counter()
    for k, (a, b) in enumerate(zip(_drive(compiled, _events, taken),
                                   _drive(reference, _events, collections.Counter()),
                                   strict=True)):
        assert _canon(a[0]) == _canon(b[0]), f"period {k}: the tick"
        assert _canon(list(a[1])) == _canon(list(b[1])), f"period {k}: u"
        assert _canon(a[2]) == _canon(b[2]), f"period {k}: the scan"
        assert _state(compiled) == _state(reference), f"period {k}: the state"
    # Each branch of the compiled call was taken: the whole period, a move gated against the
    # fading, an outlier rejected by the gate, a divergence (a hold left to command, then a
    # refit); and the periods it leaves to the Python methods (the fits, coasting).
    assert taken["whole"] > 100 and taken["gated"] > 20 and taken["rejected"] >= 2
    assert taken["diverged"] >= 1 and taken["command left"] >= taken["diverged"]
    assert taken["declined"] > 40 and compiled.losses >= 2


@pytest.mark.parametrize("layout", PAPER_LAYOUTS)
def test_the_compiled_move_test_meets_the_fading_bound_where_the_python_one_does(layout):
    """The test of a move against the fading decided a billionth either side of its bound:
    the reference's turn signal set, in each period that reaches the bound, to 1 +- 1e-9
    times what puts the move exactly on it (from the reference's own fading and turn fit
    then), and handed to the compiled supervisor before its same period. The compiled call
    allows and holds the same moves only if its turn fit's spread and fading are the
    reference's to well within 1e-9 (the periods above sit far from the bound)."""
    from uwoc_mj.tracking.supervisor import EVIDENCE_TURNS

    compiled, reference = _twins(layout)
    sides = collections.Counter()
    allows = type(reference)._own_fading_allows

    def at_the_bound(u, rate_now):  # the reference's own test, its signal set first
        fading, light = reference._fading, reference._fading_light
        d1, measured = fading.samples_fading()
        fitted = light.fit() if measured and d1 > 0.0 else None
        if fitted is not None:
            reference._own_turn_signal()  # the pattern's key kept, then its signal set
            side = 1.0 + 1e-9 if sum(sides.values()) % 2 else 1.0 - 1e-9
            signal = light.bound(fitted[1], 1.0) * d1 / EVIDENCE_TURNS * side
            reference._own_signal = (reference._own_signal[0], signal)
        allowed = allows(reference, u, rate_now)
        if fitted is not None:
            sides[allowed] += 1
        return allowed

    reference._own_fading_allows = at_the_bound

    def handed(k):  # the compiled supervisor's period k, after the reference's
        compiled._own_key, compiled._own_signal = reference._own_key, reference._own_signal
        return _events(k)

    taken = collections.Counter()
    for k, (b, a) in enumerate(zip(_drive(reference, _events, collections.Counter()),
                                   _drive(compiled, handed, taken), strict=True)):
        assert _canon(a[0]) == _canon(b[0]), f"period {k}: the tick"
        assert _canon(list(a[1])) == _canon(list(b[1])), f"period {k}: u"
        assert _state(compiled) == _state(reference), f"period {k}: the state"
    assert sides[True] >= 20 and sides[False] >= 20 and taken["gated"] >= 15


def _recorded(layout: str, seconds: float, scintillation: float) -> tuple:
    """What the loop handed the supervisor in each period of a run of ``layout``'s scenario
    (:func:`_scenario_of`) on the Python methods (recording wrappers turn the compiled call
    off): (tick's arguments, command's rate, scan_deg's k) per period."""
    s = _scenario_of(layout, seconds, scintillation)
    run = Run(s)
    sup = run.loop.receiver.pointing.supervisor
    periods = []
    tick, command, scan_deg = sup.tick, sup.command, sup.scan_deg

    def ticked(reading, signal, applied, encoder_rate, gimbal, variance, saturated=False):
        periods.append([(reading, signal, list(applied), encoder_rate, gimbal, variance,
                         saturated), None, None])
        return tick(reading, signal, applied, encoder_rate, gimbal, variance, saturated)

    def commanded(decided, rate_now):
        periods[-1][1] = list(rate_now)
        return command(decided, rate_now)

    def scanned(k):
        periods[-1][2] = k
        return scan_deg(k)

    sup.tick, sup.command, sup.scan_deg = ticked, commanded, scanned
    run.simulate()
    assert sup.compiled_period is None and all(p[1] is not None for p in periods)
    return tuple(tuple(p) for p in periods)


def _replayed(compiled, reference, k, args, rate_now, k_next, taken):
    """Period k of recorded inputs (tick's arguments, command's rate, scan_deg's k) into both
    supervisors, the compiled call where it takes the period: the same tick, u, next scan
    and state asserted; ``taken`` counts the compiled call's outcomes and its ticks' drives.
    Returns the compiled side's tick."""
    reading, signal, applied, encoder_rate, gimbal, variance, saturated = args
    outputs = []
    for sup in (compiled, reference):
        got = None
        if sup.compiled_period is not None:
            got = sup.compiled_period(sup, reading, signal, list(applied), gimbal, variance,
                                      saturated, list(rate_now), k_next, sup.period_plan)
            taken["whole" if got is not None and got[1] is not None else
                  "declined" if got is None else "command left"] += 1
            if got is not None:
                taken[got[0].drive] += 1
        if got is None:
            decided = sup.tick(reading, signal, list(applied), encoder_rate, gimbal,
                               variance, saturated)
            got = decided, sup.command(decided, list(rate_now)), sup.scan_deg(k_next)
        elif got[1] is None:
            got = got[0], sup.command(got[0], list(rate_now)), sup.scan_deg(k_next)
        outputs.append(got)
    (ta, ua, sa), (tb, ub, sb) = outputs
    assert _canon(ta) == _canon(tb), f"period {k}: the tick"
    assert _canon(list(ua)) == _canon(list(ub)), f"period {k}: u"
    assert _canon(sa) == _canon(sb), f"period {k}: the scan"
    assert _state(compiled) == _state(reference), f"period {k}: the state"
    return ta


@pytest.mark.parametrize("layout, scintillation, gated", [
    ("two axes", 0.0, 0), ("target motion", 0.0, 0), ("circular scan", 0.0, 0),
    ("two axes", 0.05, 50), ("target motion", 0.01, 30), ("circular scan", 0.2, 3),
    ("quadrant", 0.0, 0), ("quadrant", 0.05, 0), ("quadrant, narrow", 0.0, 0)])
def test_the_compiled_period_keeps_a_recorded_run_s_numbers_and_states(layout, scintillation,
                                                                       gated):
    """The supervisor's inputs of a real run (20 s of the loop on its Python methods: the
    first-light fit, the tracking of a swaying transmitter, the scan's turns; with
    scintillation, moves gated against the fading and losses) replayed into a compiled and
    a reference supervisor built alike: every period's tick, u, next scan and state the
    same, the compiled call taking most periods (around the tracker's own step for the
    target-motion and circular-scan trackers)."""
    compiled, reference = _twins(layout, 20.0, scintillation)
    taken = collections.Counter()
    for k, (args, rate_now, k_next) in enumerate(_recorded(layout, 20.0, scintillation)):
        _replayed(compiled, reference, k, args, rate_now, k_next, taken)
    # (narrow_link's fit is two periods: the quadrant's differences say where)
    declined = 2 if layout == "quadrant, narrow" else 6
    assert taken["whole"] > 80 and taken["declined"] >= declined and compiled.gated >= gated
    if compiled.linear_range is not None:  # the quadrant's steps beyond its linear range
        assert taken["step"] >= 3, taken


def _runs_compiled_or_not(s, monkeypatch) -> tuple[Run, Run]:
    """(a run of ``s`` with the compiled period, one without it), after checking that the
    compiled period took most of its periods and that the two traces are the same bit for
    bit."""
    function = kalman_native.paper_period()
    calls = []

    def counted(*args):
        got = function(*args)
        calls.append(got is not None)
        return got

    monkeypatch.setattr(kalman_native, "paper_period", lambda: counted)
    compiled = Run(s)
    compiled.simulate()
    monkeypatch.setattr(kalman_native, "paper_period", lambda: None)
    reference = Run(s)
    reference.simulate()
    assert sum(calls) > 0.5 * len(calls) > 10  # the compiled period ran most periods
    a, b = compiled.trace.filled, reference.trace.filled
    assert a.shape == b.shape and a.tobytes() == b.tobytes()  # bit for bit
    return compiled, reference


@pytest.mark.parametrize("name, seconds", [("default", 16.0), ("turbulence", 16.0),
                                           ("blockage", 20.0), ("two_axis", 20.0),
                                           ("quadrant", 16.0), ("reacquire", 20.0),
                                           ("narrow_link", 16.0)])
def test_the_loop_writes_the_same_trace_with_the_period_compiled_or_not(
        name, seconds, monkeypatch):
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import scenarios_dir

    s = sc.with_overrides(sc.load(scenarios_dir() / f"{name}.toml"), duration_s=seconds,
                          where=name)
    compiled, reference = _runs_compiled_or_not(s, monkeypatch)
    sa, sb = (r.loop.receiver.pointing.supervisor for r in (compiled, reference))
    assert (sa.losses, sa.divergences, sa.gated, sa.refits) == (
        sb.losses, sb.divergences, sb.gated, sb.refits)


def test_a_turn_of_one_scan_angle_has_no_light_fit_compiled_or_not(monkeypatch):
    """A scan of one angle (``estimator.scan_deg = [-2.0]``: a turn of one sample, whose
    trend sum jj is 0) has no light fit: LightEvidence.fit gives None (fresh13), and so does
    period.c's light_fit, its compiled twin, which took 0 / 0 for the spread before (nan: the
    compiled period held the gimbal 97 of 100 periods of the sway where the Python tracked
    them all). The loop's trace the same bit for bit with the period compiled or not."""
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import scenarios_dir

    s = sc.with_dotted(sc.load(scenarios_dir() / "default.toml"),
                       {"estimator.scan_deg": [-2.0], "duration_s": 10.0}, "<test>")
    compiled, reference = _runs_compiled_or_not(s, monkeypatch)
    assert compiled.loop.receiver.pointing.supervisor._turn.turn == 1
    assert compiled.loop.receiver.pointing.supervisor.gated == \
        reference.loop.receiver.pointing.supervisor.gated


@pytest.mark.parametrize("axes, where, name", [
    (1, "tracker", "step"), (1, "tracker", "scan_deg"), (1, "filter", "step"),
    (1, "controller", "command"), (1, "StateFeedback", "command"), (1, "Supervisor", "tick"),
    (1, "Supervisor", "command"), (1, "TurnFading", "update"), (2, "tracker", "step"),
    (2, "tracker", "_axes"), (2, "filter", "_step_two_axis"), (2, "filter", "_updated"),
    (2, "TwoAxisEKF", "_updated"), (2, "tilt controller", "command"),
    (2, "Supervisor", "_residual")])
def test_a_replaced_method_turns_the_compiled_period_off(axes, where, name, monkeypatch):
    """A method the compiled call does the work of, replaced on its object (a recording
    wrapper, as tests/test_gimbal.py's) or on its class (a patch, as tests/test_loop.py's),
    is called: the period runs the Python methods."""
    from uwoc_mj.tracking import supervisor as module
    from uwoc_mj.tracking.control import StateFeedback
    from uwoc_mj.tracking.turn_fading import TurnFading
    from uwoc_mj.tracking.two_axis_ekf import TwoAxisEKF

    sections = {"receiver": {"axes": ["pan", "tilt"]}} if axes == 2 else {}
    run = Run(scenario(duration_s=1.0, **sections))
    end = run.loop.receiver
    end.begin()
    sup = end.pointing.supervisor
    assert sup.compiled_period is not None and sup.n_axes == axes
    owners = {"tracker": sup.tracker, "filter": sup.tracker.ekf,
              "controller": sup.controllers[0], "tilt controller": sup.controllers[-1],
              "StateFeedback": StateFeedback, "Supervisor": module.Supervisor,
              "TurnFading": TurnFading, "TwoAxisEKF": TwoAxisEKF}
    owner = owners[where]
    original = getattr(owner, name)
    if isinstance(owner, type):
        monkeypatch.setattr(owner, name, lambda self, *a, **k: original(self, *a, **k))
    else:
        monkeypatch.setattr(owner, name, lambda *a, **k: original(*a, **k), raising=False)
    end.begin()
    assert end.pointing.supervisor.compiled_period is None


def test_the_compiled_step_beyond_the_quadrant_s_linear_range_keeps_the_python_one_s():
    """LinearRange's law compiled (period.c's range_command) on every branch: after 12 s of
    reacquire's recorded inputs, periods whose differences are saturated on one axis or
    both, either side, held for up to 12 samples (the step grown past DELAY), in range
    again, with the rate in force closing on the light or not and the target's rate
    running away or not: every tick, u, next scan and state the same as the Python's."""
    compiled, reference = _twins("quadrant", 20.0)
    recorded = _recorded("quadrant", 12.0, 0.0)
    rng = np.random.default_rng(5)  # the synthetic periods' rates
    taken, branches = collections.Counter(), collections.Counter()
    edge = compiled.linear_range.edge_deg
    for k in range(len(recorded) + 160):
        args, rate_now, k_next = recorded[min(k, len(recorded) - 1)]
        reading, signal, applied, encoder_rate, gimbal, variance, saturated = args
        if k >= len(recorded):  # the synthetic periods
            j = k - len(recorded)
            side = (1.0, -1.0)[(j // 12) % 2]
            q = [side * 0.99 if (j // 24) % 3 != 1 else 0.3 * side,
                 -side * 0.995 if (j // 24) % 3 != 2 else 0.1]
            if j % 12 == 11:
                q[0] = 0.5 * side  # back in range: the rate estimate kept
            reading = reading._replace(qpd=tuple(q))
            rate_now = [float(v) for v in 2.5 * edge * rng.standard_normal(2)]
            omega = [float(w) for w in 2.0 * edge * rng.standard_normal(2)]
            k_next += j + 1
            signal, saturated = True, False
            for sup in (compiled, reference):  # a target running away at times, on both
                sup.state = 0
                sup.linear_range._omega = list(omega)
        args = (reading, signal, applied, encoder_rate, gimbal, variance, saturated)
        ta = _replayed(compiled, reference, k, args, rate_now, k_next, taken)
        if ta.drive == "step":
            r = reference.linear_range
            for a, s in enumerate(r.signs):
                if s:
                    branches["closing" if -s * rate_now[a] >= edge else "stepped"] += 1
                    branches["grown"] += r._held[a] > 4
                    branches["away"] += -s * r._omega[a] > 0.0
    assert taken["step"] >= 100 and taken["control"] >= 20, taken
    assert min(branches[b] for b in ("closing", "stepped", "grown", "away")) >= 10, branches


@pytest.mark.parametrize("where, name", [
    ("range", "observe"), ("range", "command"), ("LinearRange", "observe"),
    ("LinearRange", "_observe_python"), ("LinearRange", "command"),
    ("StateFeedback", "reset"), ("Supervisor", "command")])
def test_a_replaced_linear_range_method_turns_the_quadrant_s_compiled_period_off(
        where, name, monkeypatch):
    """The quadrant's linear range's methods, which the compiled call does the work of
    (LinearRange.observe and command, the controllers' reset on a saturated axis),
    replaced on the range or its class: the period runs the Python methods."""
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import scenarios_dir
    from uwoc_mj.tracking import supervisor as module
    from uwoc_mj.tracking.control import StateFeedback
    from uwoc_mj.tracking.quadrant_recovery import LinearRange

    s = sc.with_overrides(sc.load(scenarios_dir() / "quadrant.toml"), duration_s=1.0,
                          where="quadrant")
    end = Run(s).loop.receiver
    end.begin()
    sup = end.pointing.supervisor
    assert sup.compiled_period is not None and sup.linear_range is not None
    owner = {"range": sup.linear_range, "LinearRange": LinearRange,
             "StateFeedback": StateFeedback, "Supervisor": module.Supervisor}[where]
    original = getattr(owner, name)
    if isinstance(owner, type):
        monkeypatch.setattr(owner, name, lambda self, *a, **k: original(self, *a, **k))
    else:
        monkeypatch.setattr(owner, name, lambda *a, **k: original(*a, **k), raising=False)
    if where == "range":  # the same range, its method replaced on it
        sup.compiled_period, sup.period_plan = sup._compiled_plan()
    else:
        end.begin()
        sup = end.pointing.supervisor
    assert sup.compiled_period is None


def test_the_lock_states_period_c_reads_are_the_supervisor_s():
    """period.c's TRACK and HELD (lock_states.h) are supervisor.py's: the compiled period
    takes a held state back and writes TRACK by those numbers."""
    from uwoc_mj.tracking.supervisor import HELD, TRACK

    assert kalman_native.lock_states() == (TRACK, HELD)


def test_the_compiled_as_defined_answers_as_the_python_one(monkeypatch):
    """period.c's as_defined against supervisor.py's Python reference: functions, a
    property, a static method, inherited ones, one replaced on the class, one set on the
    object, a name the class lacks, an object without a __dict__, a name that is no
    string (both refuse it)."""
    from uwoc_mj.tracking import supervisor as module

    compiled = kalman_native.compiled_as_defined()
    assert module.as_defined is compiled

    class Base:
        def f(self):
            return 1

        @property
        def p(self):
            return 2

        @staticmethod
        def s():
            return 3

    class Child(Base):
        def g(self):
            return 4

    class Slots:
        __slots__ = ("a",)

        def f(self):
            return 5

    methods = {name: getattr(Child, name) for name in ("f", "p", "s", "g")}
    obj = Child()
    cases = [(obj, methods), (obj, {"f": Base.f, "missing": Base.f}), (Slots(), {"f": Slots.f}),
             (Slots(), {"f": Base.f}), (obj, {}), (obj, {"f": Child.g})]
    answers = [module.as_defined_python(o, m) for o, m in cases]
    assert [compiled(o, m) for o, m in cases] == answers == [True, False, True, False, True,
                                                              False]
    obj.g = lambda: 0  # set on the object
    assert compiled(obj, methods) is module.as_defined_python(obj, methods) is False
    del obj.g
    monkeypatch.setattr(Child, "s", staticmethod(lambda: 0))  # replaced on the class
    assert compiled(obj, methods) is module.as_defined_python(obj, methods) is False
    monkeypatch.undo()
    assert compiled(obj, methods) is True
    for check in (compiled, module.as_defined_python):
        with pytest.raises(TypeError):
            check(obj, {1: Base.f})


#: The kernel's outcomes forced onto the quadrant tracker's period k (k % 9), on both twins
#: alike: the compiled step's bookkeeping of each (quadrant_own_step) against _step's.
_FORCED = {2: "rejected", 4: "singular", 6: "no rows", 8: "not floats"}


def _forcing(native, periods, index):
    """The Kalman functions ``native`` with the step at ``index`` (quadrant_step 8,
    target_step 9, circular_step 10) replaced by a call that returns the kernel's own result
    with its status (the IMM's: each model's) forced as :data:`_FORCED` says for the period
    ``periods[0]`` (None for "not floats": the methods' path), counting its calls by
    outcome in ``periods[1]``."""
    step = native[index]
    codes = {"rejected": kalman_native.REJECTED, "singular": kalman_native.SINGULAR,
             "no rows": kalman_native.NO_ROWS}

    def forced(*args):
        what = _FORCED.get(periods[0] % 9)
        periods[1][what] += 1
        if what == "not floats":
            return None
        got = step(*args)
        if what is None or got is None:
            return got
        if index == 9:  # each model's status: entries 3 and 12
            return got[:3] + (codes[what],) + got[4:12] + (codes[what],) + got[13:]
        return (codes[what],) + got[1:]

    return native[:index] + (forced,) + native[index + 1:]


@pytest.mark.parametrize("layout, variant", [
    ("quadrant", "shipped"), ("quadrant", "gated"), ("quadrant", "no sum"),
    ("quadrant", "fading ignored"), ("quadrant", "fading told"), ("circular scan", "shipped"),
    ("circular scan", "gated"), ("circular scan", "dark"), ("circular scan", "fading told"),
    ("target motion", "shipped"), ("target motion", "gated"), ("target motion", "fading told"),
    ("target motion", "fading ignored")])
def test_the_compiled_bearing_step_keeps_the_python_step_s_numbers_and_state(layout, variant):
    """period.c's own_step (the quadrant's and the circular scan's step: its one call, its
    bookkeeping, the fading estimate, the circle's level walk and radius, the export, with
    the supervisor's views) against the tracker's Python methods, on 12 s of reacquire's
    (laser_narrow_fov's) recorded inputs, with the quadrant's differences dropped every
    fifth period (the circle's samples marked dark every seventh, in "dark"): every tick, u,
    next scan and tracker state the same, through each outcome of the kernel (an update
    taken, rejected by the gate, a singular S, no rows, inputs not floats), with the fading
    estimated, told or ignored, the sum read or not; and the compiled step runs no Python
    method of the tracker where it takes the period."""
    import sys

    from uwoc_mj.tracking.fading import FadingVarianceEstimator

    compiled, reference = _twins(layout, 20.0)
    periods = [0, collections.Counter()]
    index = {"quadrant": 8, "target motion": 9, "circular scan": 10}[layout]
    for sup in (compiled, reference):
        sup.tracker._native = _forcing(sup.tracker._native, periods, index)
        for tracker in getattr(sup.tracker, "models", [sup.tracker]):  # the IMM's models
            if variant == "gated":
                tracker.gate = 3.0
            elif variant == "no sum":
                tracker.use_sum = False
            elif variant == "fading ignored":
                tracker._fading_est = None
            elif variant == "fading told":
                tracker._fading_est, tracker._fading_told = None, 0.02
            assert (tracker._fading_est is None) == variant.startswith("fading")
            if tracker._fading_est is not None:
                assert type(tracker._fading_est) is FadingVarianceEstimator
    from uwoc_mj.tracking import circular_scan, quadrant, target_motion

    module = {"quadrant": quadrant, "circular scan": circular_scan,
              "target motion": target_motion}[layout]
    step_methods = set(module._STEP_METHODS) | set(getattr(module, "_MODEL_METHODS", ()))
    own = [compiled.tracker, *getattr(compiled.tracker, "models", [])]
    own += [getattr(o, "_fading_est", None) for o in own]
    # (the IMM's _held_buffers the compiled step calls where its arrays were rebound)
    names = ({"tolist"} | step_methods | set(kalman_native.ESTIMATOR_METHODS)) - {
        "_held_buffers"}
    calls = [0]

    def profiled(frame, event, arg):  # the compiled twin's step's Python methods
        if event == "call" and frame.f_code.co_name in names and any(
                frame.f_locals.get("self") is o for o in own if o is not None):
            calls[0] += 1

    taken, ran = collections.Counter(), collections.Counter()
    recorded = _recorded(layout, 12.0, 0.0)
    for k, (args, rate_now, k_next) in enumerate(recorded):
        periods[0] = k
        if k % 5 == 3 and args[0].qpd is not None:  # no quadrant sample: the sum alone
            args = (args[0]._replace(qpd=None),) + args[1:]
        if variant == "dark" and k % 7 == 5:  # a dark sample: the gain not corrected
            args = (args[0]._replace(dark=True),) + args[1:]
        declined, calls[0] = taken["declined"], 0
        sys.setprofile(profiled)
        try:
            _replayed(compiled, reference, k, args, rate_now, k_next, taken)
        finally:
            sys.setprofile(None)
        if taken["declined"] == declined:  # the compiled period took it
            ran[_FORCED.get(k % 9, "taken"), calls[0] > 0] += 1
    assert taken["whole"] > 40, taken
    assert min(periods[1][what] for what in _FORCED.values()) >= 8, periods[1]
    # The methods the compiled step stands in for ran only where it left the period to
    # them: inputs not floats (the fits and coasting the compiled period declines).
    assert ran["not floats", True] >= 8 and not ran["not floats", False], ran
    assert ran["taken", False] > 20 and ran["rejected", False] >= 4, ran
    assert not any(ran[what, True] for what in ("taken", "rejected", "singular", "no rows"))
    if layout == "circular scan":  # the level's walk measured over whole turns
        assert reference.tracker._level_samples >= 3


@pytest.mark.parametrize("layout, owner, name", [
    ("quadrant", "tracker", "_after_measure"), ("quadrant", "tracker", "_learn_fading"),
    ("quadrant", "QuadrantKF", "_step"), ("quadrant", "QuadrantKF", "_x_floats_of"),
    ("quadrant", "BearingEKF", "_kernel_status"),
    ("quadrant", "FadingVarianceEstimator", "update"), ("quadrant", "estimator", "update"),
    ("circular scan", "tracker", "_observe_level"), ("circular scan", "tracker", "terms"),
    ("circular scan", "CircularScanEKF", "_adapt"),
    ("circular scan", "CircularScanEKF", "_target_amplitude"),
    ("target motion", "tracker", "_step_one_call"),
    ("target motion", "TargetMotionEKF", "_after_one_call"),
    ("target motion", "TargetMotionIMM", "_held_buffers")])
def test_a_replaced_bearing_method_has_the_compiled_period_call_the_step(layout, owner, name,
                                                                       monkeypatch):
    """A method the compiled bearing step (the quadrant's, the circular scan's) does the
    work of, replaced on the tracker, its fading estimator or a class after the supervisor
    was made: the compiled period calls the tracker's step (the recording sees every
    period's call) and its numbers are the reference's."""
    from uwoc_mj.tracking.bearing_ekf import BearingEKF
    from uwoc_mj.tracking.circular_scan import CircularScanEKF
    from uwoc_mj.tracking.fading import FadingVarianceEstimator
    from uwoc_mj.tracking.quadrant import QuadrantKF
    from uwoc_mj.tracking.target_motion import TargetMotionEKF, TargetMotionIMM

    compiled, reference = _twins(layout, 20.0)
    seen = collections.Counter()
    classes = {"QuadrantKF": QuadrantKF, "BearingEKF": BearingEKF,
               "FadingVarianceEstimator": FadingVarianceEstimator,
               "CircularScanEKF": CircularScanEKF, "TargetMotionEKF": TargetMotionEKF,
               "TargetMotionIMM": TargetMotionIMM}

    def recording(original, counted):
        def wrapper(*a, **k):
            seen[name] += counted
            return original(*a, **k)
        return wrapper

    if owner in classes:  # replaced on the class: the compiled twin's calls counted
        original = getattr(classes[owner], name)
        mine = [compiled.tracker, *getattr(compiled.tracker, "models", [])]
        mine += [getattr(o, "_fading_est", None) for o in mine]

        def on_class(self, *a, **k):
            seen[name] += any(self is o for o in mine)
            return original(self, *a, **k)
        monkeypatch.setattr(classes[owner], name, on_class)
    else:  # set on each twin's object alike (their states compared), the compiled one's counted
        for sup, counted in ((compiled, 1), (reference, 0)):
            target = sup.tracker if owner == "tracker" else sup.tracker._fading_est
            monkeypatch.setattr(target, name, recording(getattr(target, name), counted),
                                raising=False)
    taken = collections.Counter()
    for k, (args, rate_now, k_next) in enumerate(_recorded(layout, 6.0, 0.0)):
        _replayed(compiled, reference, k, args, rate_now, k_next, taken)
    # Every period the compiled call took ran the step's Python methods.
    assert taken["whole"] >= 30 and seen[name] >= taken["whole"], (taken, seen)


@pytest.mark.parametrize("layout", ["quadrant", "circular scan", "target motion"])
def test_the_supervisor_s_tick_takes_the_compiled_step_as_the_python_one(layout):
    """Supervisor.tick with a compiled period that did not take the period (an agent's
    action drives the gimbal: the Gymnasium task's every step; a period off the call's
    path) steps the tracker through the plan's own step (period.c's own_step): 12 s of
    recorded inputs through tick and command alone on a supervisor with the compiled period
    and on one without: every tick, u, next scan and state the same, and the tracker's
    step's Python methods not called on the first while it tracks."""
    import sys

    from uwoc_mj.tracking import circular_scan, quadrant, target_motion

    module = {"quadrant": quadrant, "circular scan": circular_scan,
              "target motion": target_motion}[layout]
    names = (set(module._STEP_METHODS) | set(getattr(module, "_MODEL_METHODS", ()))) - {
        "_held_buffers"}  # which the compiled step calls where the IMM's arrays were rebound
    compiled, reference = _twins(layout, 20.0)
    assert compiled._own_step is not None and reference.compiled_period is None
    own = [compiled.tracker, *getattr(compiled.tracker, "models", [])]
    calls = collections.Counter()

    def profiled(frame, event, arg):
        if event == "call" and frame.f_code.co_name in names and any(
                frame.f_locals.get("self") is o for o in own):
            calls[frame.f_code.co_name] += 1

    tracked, stepped = 0, collections.Counter()
    for k, (args, rate_now, k_next) in enumerate(_recorded(layout, 12.0, 0.0)):
        reading, signal, applied, encoder_rate, gimbal, variance, saturated = args
        outputs, before, was = [], sum(calls.values()), compiled.state
        for sup in (compiled, reference):
            if sup is compiled:
                sys.setprofile(profiled)
            try:
                tick = sup.tick(reading, signal, list(applied), encoder_rate, gimbal,
                                variance, saturated)
            finally:
                sys.setprofile(None)
            outputs.append((tick, sup.command(tick, list(rate_now)), sup.scan_deg(k_next)))
        (ta, ua, sa), (tb, ub, sb) = outputs
        assert _canon(ta) == _canon(tb), f"period {k}: the tick"
        assert _canon(list(ua)) == _canon(list(ub)), f"period {k}: u"
        assert _canon(sa) == _canon(sb), f"period {k}: the scan"
        assert _state(compiled) == _state(reference), f"period {k}: the state"
        if signal and was == compiled.state == 0 and ta.drive == "control":  # tracking
            tracked += 1
            stepped[sum(calls.values()) > before] += 1
    assert tracked > 40 and not stepped[True], (tracked, stepped, calls)
