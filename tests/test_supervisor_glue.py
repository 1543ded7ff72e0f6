"""The supervisor's per-period glue against what it replaces, bit for bit: the response
table's scalar read against numpy's ``interp``, and the turn signal kept for a tracker's
``scan_key`` against the pattern asked of ``scan_deg`` every time."""

from __future__ import annotations

import math

import numpy as np

from uwoc_mj.tracking.supervisor import ResponseTable


def _lens(d: float) -> float:
    """A steep response with a flat top and a cliff (the table's hard cases)."""
    return 1.0 if d < 2.0 else max(0.0, math.cos(math.radians(8.0 * (d - 2.0)))) ** 3


def test_table_at_is_numpys_interp_bit_for_bit() -> None:
    rng = np.random.default_rng(7)
    for response, reach in ((lambda d: math.cos(math.radians(d)), 40.0), (_lens, 15.0)):
        table = ResponseTable(response, reach)
        nodes = table.theta.tolist()
        points = (rng.uniform(-1.0, reach + 2.0, 20000).tolist() + nodes
                  + [0.0, -0.0, reach, reach + 1e-9, -1e-300, math.inf, -math.inf, math.nan]
                  + [math.nextafter(x, math.inf) for x in nodes[:50]]
                  + [math.nextafter(x, -math.inf) for x in nodes[:50]])
        for theta in points:
            want = float(table(theta))
            got = table.at(theta)
            assert type(got) is float
            assert got == want or (math.isnan(got) and math.isnan(want)), theta
            assert math.copysign(1.0, got) == math.copysign(1.0, want), theta


def _receiver(name: str, duration_s: float):
    """The receiver's end of shipped scenario ``name`` after ``duration_s`` of its loop."""
    import tomllib

    from uwoc_mj.resources import find_scenario
    from uwoc_mj.runner import Run
    from uwoc_mj.scenario import from_dict

    path = find_scenario(name)
    s = from_dict(tomllib.loads(path.read_text()) | {"duration_s": duration_s}, str(path))
    loop = Run(s).loop
    loop.run()
    return loop.receiver


def _signal_asked_afresh(supervisor) -> float:
    """The turn signal from the pattern asked of ``scan_deg``, nothing kept."""
    kept = supervisor._scan_key, supervisor._own_signal, supervisor._own_key
    supervisor._scan_key, supervisor._own_signal = None, (None, math.inf)
    try:
        return supervisor._own_turn_signal()
    finally:
        supervisor._scan_key, supervisor._own_signal, supervisor._own_key = kept


def test_the_turn_signal_kept_for_the_scan_key_is_the_patterns() -> None:
    for name in ("default", "tracking_sway", "two_axis"):
        supervisor = _receiver(name, 4.0).pointing.supervisor
        tracker = supervisor.tracker
        first = supervisor._own_turn_signal()
        assert first == _signal_asked_afresh(supervisor)
        asked = []
        scan_deg = tracker.scan_deg
        tracker.scan_deg = lambda k, asked=asked, scan_deg=scan_deg: (asked.append(k)
                                                                  or scan_deg(k))
        assert supervisor._own_turn_signal() == first
        assert not asked, name  # the key unchanged: no turn asked of scan_deg
        del tracker.scan_deg
        # A scan that changes (a smaller sequence) changes the key: the signal is taken again.
        owner = tracker.models[0] if hasattr(tracker, "models") else tracker
        owner.scan_sequence = tuple(0.5 * v for v in owner.scan_sequence)
        again = supervisor._own_turn_signal()
        assert again == _signal_asked_afresh(supervisor)
        assert again != first, name


def test_the_circular_scans_key_follows_its_radius() -> None:
    tracker = _receiver("laser_narrow_fov", 1.0).tracker
    key = tracker.scan_key()
    tracker.amplitude_deg = tracker.amplitude_deg * 0.5
    assert tracker.scan_key() != key
    assert _receiver("quadrant", 0.5).tracker.scan_key() == ()
