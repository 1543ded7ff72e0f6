"""The end's steer whole in one call (tick_module.c's ``steer_whole``, ``End._steer``'s
first lines), with the loop's row check (``row_checked``) and the waterline's steady period
(``waterline``) compiled, against their Python references (the rest of ``End._steer``,
``ClosedLoop._check_row``, ``Waterline.tick``): the same trace, the
same MuJoCo state and the same tracker and command stage bit for bit, on every path the
compiled call takes (the paper tracker's compiled period, the supervisor's own tick for the
other kinds and the search, two axes, the compensating and the continuous servo, the physical
chain's variances, a quadrant detector, a duplex link's two ends, the belief's still hold),
and off where it must be (a user's action, a replaced method)."""

import mujoco
import numpy as np
import pytest
from helpers import scenario

from uwoc_mj import scenario as sc
from uwoc_mj.optics.channel import Measurement
from uwoc_mj.resources import scenarios_dir
from uwoc_mj.runner import Run
from uwoc_mj.sim import loop as loop_module
from uwoc_mj.sim import tick_native
from uwoc_mj.sim.end import End

compiled = pytest.mark.skipif(tick_native.module() is None,
                              reason="uwoc_mj.sim._tick is not built (or is stale)")


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def _run(s, whole: bool):
    loop = Run(s).loop
    if not whole:
        for end in loop.ends:
            end._native_whole = None  # _bind_whole gives None: the Python reference
        # and the row's check and the waterline as written (begin() asks tick_native)
        loop_module.row_checker = lambda: None
        loop_module.use_compiled_waterline = lambda waterline: None
    try:
        loop.run()
    finally:
        loop_module.row_checker = tick_native.row_checker
        loop_module.use_compiled_waterline = tick_native.use_compiled_waterline
    assert (loop._row_checked is not None) is whole
    assert (loop.waterline.steady is not None) is whole
    d = loop.world.data
    ends = [end for end in loop.ends if end.gimbal is not None]
    assert ends and all((end._whole_bound is not None) is whole for end in ends)
    state = [loop.trace.filled.copy(), d.qpos.copy(), d.qvel.copy(), d.ctrl.copy()]
    for end in ends:
        stage = end.servo_command
        state += [np.array(end._u_prev, dtype=float), np.array(end._rate_deg),
                  np.array(end._encoder_deg), np.array(stage.first + stage.second),
                  np.array(stage._block, dtype=float), np.array(end.tracker.x, dtype=float)]
    return state


def _same(s) -> None:
    ours, theirs = _run(s, True), _run(s, False)
    for a, b in zip(ours, theirs, strict=True):
        assert a.shape == b.shape and _bits(a) == _bits(b)


def test_steer_whole_reads_measurements_fields_where_they_are():
    """steer_whole reads v_d, qpd_pan, qpd_tilt and saturated at Measurement's indices 0,
    12, 13 and 14 (M_* in tick_module.c)."""
    fields = Measurement._fields
    assert (fields.index("v_d"), fields.index("qpd_pan"), fields.index("qpd_tilt"),
            fields.index("saturated")) == (0, 12, 13, 14)


@compiled
@pytest.mark.parametrize("name", ["default", "two_axis", "photodetector", "quadrant",
                                  "duplex", "belief_lens", "laser_narrow_fov", "reacquire",
                                  "kekatos_budget"])
def test_a_shipped_scenario_steers_as_its_python_reference(name):
    """3 s of a shipped scenario (its first light, its search or its tracking): the compiled
    steer and the Python reference bit for bit."""
    base = sc.load(scenarios_dir() / f"{name}.toml")
    _same(sc.with_overrides(base, duration_s=3.0, where=name))


@compiled
@pytest.mark.parametrize("sections", [
    {"receiver": {"gimbal": {"compensation": "on"}}},
    {"receiver": {"gimbal": {"velocity_unit_rad_s": 0.0, "encoder_counts_per_rev": 0}}},
], ids=["compensating servo", "continuous servo"])
def test_the_servos_steer_as_the_python_reference(sections):
    """The compensating servo's eq. 6 (eq6_compensated) and a continuous servo's (no units,
    exact encoders): bit for bit, 3 s."""
    _same(scenario(duration_s=3.0, **sections))


@compiled
def test_a_users_action_or_a_replaced_method_runs_the_python_steer():
    """A loop's action (checked each period) and a subclass's _steer_tail or encoder_rad
    are what the Python runs: the compiled call is not taken for them."""
    calls = []

    class Tailed(End):
        def _steer_tail(self, *args):
            calls.append(1)
            return End._steer_tail(self, *args)

    loop = Run(scenario(duration_s=0.3)).loop
    end = loop.receiver
    end.__class__ = Tailed
    loop.begin()
    assert end._whole_bound is None
    end.__class__ = End
    loop.begin()
    assert end._whole_bound is not None
    seen = []
    end.action = lambda e: (seen.append(1), [0.0] * e.n_axes)[1]
    loop.run()
    assert seen and not calls
    assert end._whole_bound is not None  # bound, but not taken while the action is set


def _check_python(loop, row, k):
    """_check_row's reference on ``row`` (k: its row number): the next last row, or None
    where it raises."""
    loop.trace.rows = k + 1
    try:
        loop._row_checked = None
        loop._check_row(row)
    except Exception:  # noqa: BLE001 - the reference refuses the row
        return None
    return loop._last_row


@compiled
def test_the_compiled_row_check_passes_what_the_reference_passes():
    """row_checked on rows that pass, that are huge, not finite or turned too far (k = 0
    and later): the reference's next last row bit for bit where it passes the row, None
    (the reference then raises) exactly where it refuses it."""
    loop = Run(scenario(duration_s=0.3)).loop
    loop.begin()
    rng = np.random.default_rng(7)
    index = loop._check_index
    limit = loop._turn_limit_rad
    cases = 0
    for trial in range(400):
        row = rng.normal(size=loop.trace.data.shape[1]) * 10.0 ** rng.integers(-3, 4)
        pick = trial % 8
        if pick == 1:
            row[index[rng.integers(len(index) - 1)]] = [np.nan, np.inf, -np.inf, 2e15][
                trial % 4]
        elif pick == 2:
            row[index[-1]] = limit * (1.0 + rng.uniform(-1e-15, 1e-15) * (trial % 3))
        k = 0 if pick == 3 else 5
        last = (float(rng.normal()), 0.0 if pick != 4 else float("nan"))
        loop._last_row = last
        got = tick_native.module().row_checked(row.copy(), index, 1e15, last, limit, k)
        loop._last_row = last
        want = _check_python(loop, row.copy(), k)
        if got is None:  # the reference judges: at the edge (huge / 2) it may still pass
            assert want is None or sum(abs(row[i]) for i in index[:-1]) >= 0.5e15
        else:
            cases += 1
            assert want is not None and _bits(got) == _bits(want)
    assert cases > 100


@compiled
def test_the_compiled_waterline_is_steady_only_where_the_reference_does_nothing():
    """waterline on hulls at depths across the surface and the seabed: True only where
    the reference's tick scales no fluid and raises nothing."""
    loop = Run(scenario(duration_s=0.3, water={"surface_z_m": 3.0})).loop
    loop.begin()
    water, d = loop.waterline, loop.world.data
    mujoco.mj_forward(loop.world.model, d)
    water.tick(d, 0.0)  # binds its rows
    steady = water.steady
    assert steady is not None and water._steady_args
    seen = set()
    for z in np.linspace(-0.5, 4.0, 91):
        for hull in water._hulls:
            d.subtree_com[hull.root, 2] = z
        for fractions in (None, 1.0, 0.5):
            if fractions is not None:
                for hull in water._hulls:
                    hull.fraction = fractions
            before = [hull.fraction for hull in water._hulls]
            fluid = loop.world.model.geom_fluid.copy()
            quiet = steady(water.surface, *water._steady_args)
            water.steady = None
            try:
                water.tick(d, 0.0)
                raised = False
            except Exception:  # noqa: BLE001 - the reference stops the run
                raised = True
            water.steady = steady
            did_nothing = (not raised and [h.fraction for h in water._hulls] == before
                           and np.array_equal(fluid, loop.world.model.geom_fluid))
            assert not quiet or did_nothing
            seen.add((quiet, did_nothing))
    assert (True, True) in seen and (False, False) in seen
