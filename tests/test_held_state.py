"""The "held" lock state: a period whose controllers' move the supervisor's gate refused (the
samples do not support it) is HELD in the trace's ``lock_state``, and nothing else is."""

import math

import numpy as np
import pytest
from test_belief_scan_view import SWAY_UNDER_FADING
from test_contracts import Still
from test_turbulence_hold import STRONG_SCINTILLATION

from uwoc_mj.runner import Run
from uwoc_mj.scenario import from_dict
from uwoc_mj.tracking.control import StateFeedback
from uwoc_mj.tracking.readings import Reading
from uwoc_mj.tracking.supervisor import (
    COAST,
    CONTROL,
    HELD,
    HELD_STILL,
    LOCK_STATES,
    TRACK,
    Supervisor,
)


class _Gated(Still):
    """A toy tracker whose posterior supports a move only when told to."""

    supports = False

    def supports_move(self, u, rate_now_deg):
        return self.supports


def _supervisor(tracker):
    return Supervisor(tracker, [StateFeedback((0.5, 1.0))], None, n_axes=1, half_fov_deg=30.0,
                      response=lambda t: math.cos(math.radians(t)), rate_limit_deg=27.5,
                      search_after_periods=20, fit_periods=1, fit_at_start=False)


def _tick(supervisor, signal):
    """One period as the loop runs it: the tick, then the scan stage's next angle asked (at
    rest: the toy has no scan)."""
    tick = supervisor.tick(Reading(v_d=1.0 if signal else 0.0), signal, [0.0], (0.0, 0.0),
                           (0.0, 0.0), 1e-3)
    supervisor.scan_deg(0)
    return tick


def test_held_has_its_own_code_and_name():
    assert HELD not in (0, 1, 2, 3) and LOCK_STATES[HELD] == "held"
    assert HELD_STILL not in (0, 1, 2, 3, 4) and LOCK_STATES[HELD_STILL] == "held still"
    assert len(set(LOCK_STATES)) == len(LOCK_STATES) == 6


@pytest.mark.parametrize("signal, held_in", [(True, TRACK), (False, COAST)])
def test_a_gated_move_is_held_for_its_period_and_the_state_taken_up_after(signal, held_in):
    """Tracking (or coasting on the prediction): the gate refuses the move, the gimbal is
    stopped (u cancels the rate in force), ``gated`` counts it and the period is HELD; the
    next tick goes on from the state it was held in, as if it had not been marked."""
    tracker = _Gated()
    sup = _supervisor(tracker)
    tick = _tick(sup, signal)
    assert tick.drive == CONTROL and sup.state == held_in
    assert sup.command(tick, [0.3]) == pytest.approx([-0.3])
    assert sup.state == HELD and sup.gated == 1
    _tick(sup, signal)
    assert sup.state == held_in
    assert sup._dark == (0 if signal else 2)  # the coast's count goes on through the hold
    tracker.supports = True  # a move the gate lets through: not held
    sup.command(_tick(sup, signal), [0.3])
    assert sup.state == held_in and sup.gated == 1


def test_a_move_made_is_not_held():
    sup = _supervisor(Still())  # no gate at all
    sup.command(_tick(sup, True), [0.3])
    assert sup.state == TRACK and sup.gated == 0


@pytest.fixture(scope="module")
def strong():
    """tests/test_turbulence_hold.py's strong scintillation on a bare photodiode, seed 2: the
    seed whose first-light fit is accepted, so that the belief tracks and its gate holds."""
    run = Run(from_dict(STRONG_SCINTILLATION, "<test>"), seed=2)
    run.simulate()
    return run


def test_the_belief_under_strong_fading_shows_held_where_the_gimbal_did_not_move(strong):
    """Every period the gate held is HELD in the trace (as many as the supervisor's
    ``gated``), the gimbal commanded still over the period after it (eq. 6: u sets the rate
    from the next tick), and, held for two periods in a row, the gimbal's joint at rest."""
    tr = strong.trace
    state = tr.column("lock_state")
    held = np.flatnonzero(state == HELD)
    assert len(held) == strong.loop.receiver.pointing.supervisor.gated > 100
    after = held[held + 1 < len(state)] + 1
    assert np.all(tr.column("gimbal_rate_cmd_rad_s")[after] == 0.0)
    still = held[np.isin(held - 1, held) & np.isin(held - 2, held)]
    assert len(still) > 100
    assert np.max(np.abs(np.degrees(tr.column("gimbal_rate_rad_s")[still]))) < 0.1
    # The rest is the supervisor's other states; nothing held before the fit's first lock.
    assert set(np.unique(state[state != HELD])) <= {0.0, 3.0}
    assert held[0] > np.flatnonzero(state == 3.0)[-1] - 10


def test_the_metrics_count_held_periods_as_in_lock(strong):
    """tracking_fraction, lock_losses and time_to_lock_s take HELD for the lock it is (the
    gimbal held in lock, not lost); held_fraction and final_lock_state name it."""
    m = strong.metrics()
    state = strong.trace.column("lock_state")
    assert m["held_fraction"] == np.mean(state == HELD) > 0.5
    assert m["tracking_fraction"] == np.mean(np.isin(state, (0.0, 1.0, 4.0)))
    assert m["lock_losses"] == 0
    first = np.flatnonzero(np.isin(state, (0.0, 4.0)))[0]
    assert m["time_to_lock_s"] == strong.trace.column("t_s")[first]
    assert m["final_lock_state"] == LOCK_STATES[int(state[-1])]
    assert m["lock_state_changes"] == np.count_nonzero(np.diff(state))


def test_the_pictures_name_the_held_periods(strong, tmp_path):
    """states.png's lock-state panel has a "held" tick and steps to it, the recording's
    events say "lock_state: held", the video's text box "LOCK held"."""
    from types import SimpleNamespace

    from uwoc_mj.outputs.plots import states_axes
    from uwoc_mj.outputs.video import FrameRenderer

    trace = {name: strong.trace.column(name) for name in ("t_s", "lock_state", "link_state")}
    full = {name: strong.trace.column(name) for name in strong.trace.columns()}
    fig = states_axes(full, strong.scenario)
    (ax,) = [ax for ax in fig.axes if ax.get_ylabel() == "supervisor"]
    assert "held" in [label.get_text() for label in ax.get_yticklabels()]
    (line,) = [line for line in ax.lines if line.get_label() == "lock state"]
    assert HELD in line.get_ydata()

    assert "lock_state: held" in _lock_events(trace, tmp_path)

    held_row = int(np.flatnonzero(trace["lock_state"] == HELD)[0])
    box = SimpleNamespace(trace={"lock_state": trace["lock_state"]}, half_fov_deg=None)
    assert FrameRenderer._scan_lines(box, held_row) == [("LOCK held", (235, 235, 235))]


def _lock_events(trace: dict, tmp_path) -> list[str]:
    """The texts of the recording's ``events/lock_state`` for ``trace``'s lock_state."""
    import rerun as rr
    import rerun.chunk

    from uwoc_mj.outputs.recording import _log_states

    rec = rr.RecordingStream("held-test")
    memory = rec.memory_recording()
    _log_states(rec, trace["t_s"], trace, "")
    rec.flush()
    (tmp_path / "r.rrd").write_bytes(memory.drain_as_bytes())
    texts = []
    for chunk in rerun.chunk.RrdReader(tmp_path / "r.rrd").store().stream().to_chunks():
        if chunk.entity_path == "/events/lock_state":
            batch = chunk.to_record_batch()
            column = next(n for n in batch.schema.names if n.endswith("Text") or "text" in n)
            texts += [row[0] for row in batch.column(column).to_pylist()]
    return texts


def test_the_still_gimbal_hold_shows_in_the_trace_metrics_summary_and_recording(tmp_path):
    """``estimator.hold_still`` engaged (tests/test_belief_scan_view.py's sway under the
    channel's fading, held from 3.3 s): each period the gate held while the tracker held the
    gimbal as a still gimbal is HELD_STILL in lock_state, the others HELD as before (the two
    together the supervisor's ``gated``), the scan stage at rest there; held_still_fraction
    and held_still_from_s say how much and from when, held_fraction counts both; the summary's
    lock line, the recording's events, the plot's ticks and the video's box name it. The key
    off: no HELD_STILL, held_still_fraction 0."""
    from uwoc_mj.outputs.plots import states_axes
    from uwoc_mj.runner import _lock_text

    run = Run(from_dict(SWAY_UNDER_FADING, "<test>"))
    run.simulate()
    tr = run.trace
    state, t = tr.column("lock_state"), tr.column("t_s")
    still = np.flatnonzero(state == HELD_STILL)
    assert len(still) > 20
    assert np.count_nonzero(np.isin(state, (HELD, HELD_STILL))) == \
        run.loop.receiver.pointing.supervisor.gated
    assert run.loop.receiver.tracker.held_still  # held at the end: its last period is one
    assert state[-1] == HELD_STILL
    settled = still[np.isin(still - 1, still)]  # a period after another held still
    assert np.max(np.abs(tr.column("psi_rad")[settled])) < 1e-5  # the circle at rest
    m = run.metrics()
    assert m["held_still_fraction"] == np.mean(state == HELD_STILL)
    assert m["held_fraction"] == np.mean(np.isin(state, (HELD, HELD_STILL)))
    assert m["held_still_from_s"] == t[still[0]]
    assert m["final_lock_state"] == "held still"
    assert m["tracking_fraction"] == np.mean(np.isin(state, (0.0, 1.0, 4.0, 5.0)))
    text = _lock_text(m)
    assert (f"; held as a still gimbal (estimator.hold_still) "
            f"{100 * m['held_still_fraction']:.1f}% of the run, first at "
            f"{t[still[0]]:.1f} s") in text
    assert "at the end" not in text  # held still is in lock
    trace = {name: tr.column(name) for name in ("t_s", "lock_state", "link_state")}
    assert "lock_state: held still" in _lock_events(trace, tmp_path)
    fig = states_axes({name: tr.column(name) for name in tr.columns()}, run.scenario)
    (ax,) = [ax for ax in fig.axes if ax.get_ylabel() == "supervisor"]
    assert "held still" in [label.get_text() for label in ax.get_yticklabels()]

    off = Run(from_dict({**SWAY_UNDER_FADING, "estimator": {"kind": "belief",
                                                             "hold_still": False}}, "<test>"))
    off.simulate()
    assert HELD_STILL not in off.trace.column("lock_state")
    assert off.metrics()["held_still_fraction"] == 0.0
    assert off.metrics()["held_still_from_s"] is None
    assert "still gimbal" not in _lock_text(off.metrics())


def test_the_summary_takes_a_run_ending_held_for_one_in_lock():
    """The lock line remarks on a run that ends out of lock, not on one whose last period
    the gate held."""
    from uwoc_mj.runner import _lock_text

    values = {"time_to_lock_s": 3.1, "lock_losses": 0, "divergences": 0,
              "coasting_fraction": 0.0}
    assert _lock_text({**values, "final_lock_state": "held"}) == (
        "tracking from 3.1 s, lost 0 times")
    assert _lock_text({**values, "final_lock_state": "searching"}).endswith(
        "; searching at the end")


def test_an_end_without_a_tracker_has_null_lock_metrics_and_one_that_tracks_has_them_all():
    """A duplex link's fixed transmitter runs no tracker: its uplink's lock_state is nan
    throughout, so every lock metric is null (not 0 % tracking and a change counted at each
    nan step); the keys are the same as a tracked end's."""
    from uwoc_mj.outputs.metrics import LOCK_METRIC_KEYS, _lock_metrics

    t = np.arange(5) * 0.1
    none = _lock_metrics(t, np.full(5, np.nan))
    tracked = _lock_metrics(t, np.array([3.0, 3.0, 0.0, 4.0, 0.0]))
    assert tuple(none) == tuple(tracked) == LOCK_METRIC_KEYS
    assert all(value is None for value in none.values())
    assert tracked["lock_state_changes"] == 3 and tracked["final_lock_state"] == "tracking"
    run = Run(from_dict({"duration_s": 0.5, "link": {"mode": "duplex"}}, "<test>"))
    run.simulate()
    values = run.metrics()
    assert values["transmitter_steering"] == "fixed"
    assert all(values[f"uplink_{key}"] is None for key in LOCK_METRIC_KEYS)
    assert values["lock_state_changes"] is not None
