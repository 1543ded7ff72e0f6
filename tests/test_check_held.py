"""One predicate says whether the gimbals are held still: the design check's (``held``,
which drops the verdicts on what a tracker can do) and the supervisor's (which then adds no
step of its own) are ``tracking/registry.py``'s, and agree on every shipped scenario."""

from __future__ import annotations

import pytest

from uwoc_mj.design.check import _gimbals_held
from uwoc_mj.resources import find_scenario, shipped_scenarios
from uwoc_mj.runner import Run
from uwoc_mj.scenario import STILL_GIMBAL, load, with_dotted
from uwoc_mj.tracking.registry import control_holds_still, gimbals_held

#: The variants of each shipped scenario, with whether nothing turns their gimbals.
VARIANTS = {
    "shipped": ({}, False),
    "still": (STILL_GIMBAL, True),  # uwoc-mj run --still
    "still kind, lqr": ({"estimator.kind": "still", "estimator.search": False,
                         "controller.kind": "lqr"}, True),
    "open loop": ({"controller.kind": "none", "estimator.search": False}, True),
    "open loop, search": ({"controller.kind": "none", "estimator.search": True}, False),
    "search off": ({"estimator.search": False}, False),
}


@pytest.mark.parametrize("name", sorted(shipped_scenarios()))
def test_the_check_and_the_supervisor_agree_on_whether_the_gimbals_are_held(name):
    for variant, (overrides, held) in VARIANTS.items():
        s = with_dotted(load(find_scenario(name)), overrides)
        assert _gimbals_held(s) is held, variant
        for end in Run(s).loop.ends:  # the run's own supervisors, one per end
            sup = end.pointing.supervisor
            assert gimbals_held(sup.tracker, sup.controllers, sup.search is not None) is held, (
                variant, end)
            # The supervisor's own step (a quadrant's linear range) only where control turns
            # the gimbals: held, and an open loop with a search, have none.
            steps = not control_holds_still(sup.tracker, sup.controllers)
            assert steps is (not held and variant != "open loop, search"), (variant, end)
            if sup.qpd_table is not None:
                assert (sup.linear_range is not None) is steps, (variant, end)


def test_a_user_controller_object_is_taken_to_turn_the_gimbals():
    import dataclasses

    from uwoc_mj.scenario import UserObjects

    s = with_dotted(load(find_scenario("default")), {"controller.kind": "none",
                                                     "estimator.search": False})
    assert _gimbals_held(s)
    assert not _gimbals_held(dataclasses.replace(s, user_objects=UserObjects(
        controller="MyController")))
