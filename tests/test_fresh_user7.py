"""A seventh new user's design questions: the check's advice names a value that closes the
budget (the transmitter's power), checked by applying it and against the budget by hand."""

from __future__ import annotations

import math
import re

import uwoc_mj

#: The default LED into the bare photodiode at 1 Mb/s in turbid harbour water at night,
#: 2.77 m apart: the budget closes only within 1.63 m.
HARBOUR_1MBPS = {"water": {"preset": "turbid_harbor"},
                 "transmitter": {"position_m": [3.0, 0.0, 2.0]},
                 "channel": {"model": "physical", "bit_rate_bps": 1e6, "sunlight": 0.0}}


def _budget_verdict(checked):
    return next(v for v in checked.verdicts if "budget closes" in v.reason
                or "budget is" in v.reason)


def test_a_short_budget_names_the_power_that_closes_it():
    """The received power is proportional to ``transmitter.optical_power_w`` and the
    sensitivity does not depend on it: the power that closes a budget S dB short is
    P 10^(S/10). The verdict names it; applied, the margin is 0 to the verdict's rounding."""
    checked = uwoc_mj.check(HARBOUR_1MBPS, motion=False)
    verdict = _budget_verdict(checked)
    short_db = -checked.aligned.margin_db
    assert 15.0 < short_db < 16.0
    found = re.search(r"optical_power_w from 0\.2 W to >= ([0-9.]+) W \(average_power_w "
                      r">= ([0-9.]+) W", verdict.change)
    assert found, verdict.change
    needed_w, average_w = float(found[1]), float(found[2])
    by_hand_w = 0.2 * 10.0 ** (short_db / 10.0)
    assert by_hand_w <= needed_w <= by_hand_w * 1.001
    assert average_w == needed_w / 2
    applied = uwoc_mj.check(uwoc_mj.load_scenario(HARBOUR_1MBPS).with_(
        {"transmitter.optical_power_w": needed_w}), motion=False)
    assert 0.0 <= applied.aligned.margin_db < 0.01
    assert not any("budget" in v.reason for v in applied.verdicts)
    # the received power follows the transmitter's power exactly (10 log10 of the ratio)
    gain_db = 10.0 * math.log10(needed_w / 0.2)
    assert math.isclose(applied.aligned.margin_db - checked.aligned.margin_db, gain_db,
                        abs_tol=1e-9)


def test_a_power_beyond_the_keys_range_is_not_offered():
    """At 60 m in harbour water no power within optical_power_w's 1000 W closes it: the
    verdict names the key without a value rather than one the loader would refuse."""
    far = {**HARBOUR_1MBPS, "transmitter": {"position_m": [60.0, 0.0, 2.0]}}
    verdict = _budget_verdict(uwoc_mj.check(far, motion=False))
    assert "raise transmitter.optical_power_w (or average_power_w)" in verdict.change
    assert " W to >= " not in verdict.change


def test_a_bit_rate_beyond_the_rc_pole_names_the_load_that_carries_it():
    """10 Mb/s into the APD (6 pF) at its 10 kOhm load: the RC pole 1 / (2 pi R C) is
    2.65 MHz, the Nyquist rate 5.3 Mb/s. The load whose pole makes 2 B = 10 Mb/s is
    1 / (2 pi 6 pF 5 MHz) = 5305 ohm; the verdict names it (rounded down) and, applied, the
    rate fits the receiver."""
    apd = {"transmitter": {"position_m": [10.0, 0.0, 2.0]},
           "receiver": {"detector": {"kind": "apd"}},
           "channel": {"model": "physical", "bit_rate_bps": 1e7, "sunlight": 0.0}}
    checked = uwoc_mj.check(apd, motion=False)
    verdict = next(v for v in checked.verdicts if "beyond the fastest rate" in v.reason)
    found = re.search(r"receiver\.detector\.load_ohm from 1e\+04 to <= ([0-9.]+) ohm",
                      verdict.change)
    assert found, verdict.change
    load_ohm = float(found[1])
    by_hand_ohm = 1.0 / (2.0 * math.pi * 6e-12 * 5e6)
    assert by_hand_ohm * 0.999 <= load_ohm <= by_hand_ohm
    applied = uwoc_mj.check({**apd, "receiver": {"detector": {"kind": "apd",
                                                              "load_ohm": load_ohm}}},
                            motion=False)
    assert not any("beyond the fastest rate" in v.reason for v in applied.verdicts)
