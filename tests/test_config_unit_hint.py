"""The unit hint of a number written as a string (``config._unit_hint``): a key's unit is read
from its name's last word, and a one-letter last word that is also a symbol (n, k, a, v) is a
unit only for the keys that say so (``config._LETTER_UNIT_KEYS``): check24 (the lead's
review of session 16: ``sigma_n`` and ``_k`` read as newtons and kelvin by their last
letter)."""

from __future__ import annotations

import pytest

from uwoc_mj import config
from uwoc_mj.errors import UserInputError
from uwoc_mj.scenario import Scenario, from_dict


def _letter_unit(name: str) -> bool:
    """Whether the longest unit suffix of ``name`` (``config._KEY_UNITS``) is a one-letter
    symbol's (``transimpedance_v_a`` ends in V/A, not in A)."""
    suffixes = [suffix for suffix, _, _ in config._KEY_UNITS if name.endswith(suffix)]
    return bool(suffixes) and max(suffixes, key=len) in config._LETTER_UNITS


def test_every_shipped_key_ending_in_a_one_letter_unit_is_named_by_the_table():
    """The schema's keys that end in _n, _k, _a or _v (as their longest unit suffix) are
    exactly the table's, and each one's doc says what it measures in that unit (a new key
    must be decided on, not guessed)."""
    ending = {leaf.key.rsplit(".", 1)[-1]: leaf for leaf in config.leaves(Scenario)
              if _letter_unit(leaf.key.rsplit(".", 1)[-1])}
    assert set(ending) == config._LETTER_UNIT_KEYS
    measures = {"max_thrust_n": "force", "sigma_n": "force", "temperature_k": "temperature",
                "dark_current_a": "current", "adc_full_scale_v": "scale",
                "amplifier_swing_v": "swing", "min_signal_v": "V_d"}
    for name, word in measures.items():
        assert word in ending[name].meta["doc"], (name, ending[name].meta["doc"])


@pytest.mark.parametrize("key", ["estimator.window_n", "estimator.gain_k", "drift.order_a",
                                 "receiver.response_v", "controller.samples_n"])
def test_a_users_key_ending_in_a_symbol_letter_is_not_told_a_unit(key):
    """A user's kind's key whose last word is a symbol: no "the unit is in the key's name, N"
    (before: newtons, kelvin, amperes, volts by the letter)."""
    hint = config._unit_hint("3 N", key)
    assert "unit is in the key's name" not in hint
    assert config._unit_hint("3", key) == " (write the number without quotes: 3)"


@pytest.mark.parametrize(("table", "hint"), [
    ({"transmitter": {"drift": {"kind": "random_walk", "sigma_n": "0.2 N"}}},
     "(the unit is in the key's name, N: write 0.2 for 0.2 N)"),
    ({"receiver": {"detector": {"temperature_k": "300 K"}}},
     "(the unit is in the key's name, K: write 300 for 300 K)"),
    ({"receiver": {"detector": {"dark_current_a": "1 nA"}}},
     "(the unit is in the key's name, A: write 1e-09 for 1 nA)"),
])
def test_the_tables_keys_keep_their_hint(table, hint):
    with pytest.raises(UserInputError) as error:
        from_dict({"name": "units", **table}, "<t>")
    assert str(error.value).endswith(hint), str(error.value)
