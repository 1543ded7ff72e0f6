"""The compiled eq. 6 for a servo that compensates (``_tick.eq6_compensated``) against
``end.eq6_rates`` with ``Servo.compensated``, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.sim import tick_native
from uwoc_mj.sim.gimbal import Servo

GIMBALS = {"whole units, backlash": {"backlash_deg": 0.25},
           "whole units": {"backlash_deg": 0.0},
           "continuous, backlash": {"backlash_deg": 0.25, "velocity_unit_rad_s": 0.0}}


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def _args(servo: Servo, limit_deg: float) -> tuple:
    return (servo.model_gap_rad, servo.residual_deg, servo.quantised, servo.unit_deg,
            servo.max_units, servo.unit_rad_s, limit_deg, servo.half_gap_rad, servo.period_s)


@pytest.mark.parametrize("gimbal", GIMBALS.values(), ids=GIMBALS.keys())
def test_the_compiled_compensated_eq6_is_the_ends_own(gimbal):
    """Random rates and commands (some past the rate limit, some zero), one axis and two:
    the same rate commands, applied u, kept rates, gap model and residuals."""
    from uwoc_mj.sim.end import eq6_rates

    config = scenario(receiver={"gimbal": gimbal}).receiver.gimbal
    ours, theirs = Servo(config, 0.1, 4.8, True), Servo(config, 0.1, 4.8, True)
    assert ours.compensating
    native = tick_native.module()
    rng = np.random.default_rng(17)
    rate_c, rate_py = [0.0, 0.0], [0.0, 0.0]
    for i in range(4000):
        u = (rng.normal(0.0, 0.4, 1 + i % 2) * (40.0 if i % 17 == 0 else 1.0)
             * (0.0 if i % 11 == 0 else 1.0)).tolist()
        got = native.eq6_compensated(rate_c, u, *_args(ours, 27.5))
        want = eq6_rates(theirs, rate_py, u, 27.5, 0.17)
        assert [_bits(x) for x in got] == [_bits(x) for x in want], i
        assert _bits(rate_c) == _bits(rate_py)
        assert _bits(ours.model_gap_rad) == _bits(theirs.model_gap_rad)
        assert _bits(ours.residual_deg) == _bits(theirs.residual_deg)
    assert native.eq6_compensated([0.0, 0.0], [np.float64(1.0)], *_args(ours, 9.0)) is None


def test_belief_lens_closes_its_loop_with_the_compiled_compensated_eq6():
    """The shipped scenario whose servo compensates: its end takes the compiled stage, and
    its trace is the Python reference's bit for bit."""
    import tomllib

    from uwoc_mj.resources import find_scenario
    from uwoc_mj.runner import Run
    from uwoc_mj.scenario import from_dict

    path = find_scenario("belief_lens")
    s = from_dict(tomllib.loads(path.read_text()) | {"duration_s": 4.0}, str(path))
    traces = []
    for compiled in (True, False):
        loop = Run(s).loop
        end = loop.receiver
        assert end.servo.compensating
        assert end._eq6 is tick_native.module().eq6_compensated
        if not compiled:
            end._eq6 = None
        loop.run()
        traces.append(loop.trace.data[: loop.trace.rows])
    assert traces[0].shape[0] == 40
    assert _bits(traces[0]) == _bits(traces[1])
