"""A bit rate above the receiver's rate cap is down "over bandwidth" (trace link_state 5),
not "below SNR": its SNR may be ample (a new user's 10 Mb/s over a 5.3 Mb/s receiver at 50
dB was counted below SNR)."""

import numpy as np

import uwoc_mj
from uwoc_mj.runner import _down_reasons

#: The default link at its 100 kb/s, the gimbal still: up on every step with a cap above it.
STILL = {"controller.kind": "none", "duration_s": 2.0}


def test_a_bit_rate_over_the_cap_is_down_over_bandwidth_where_its_snr_is_ample():
    capped = uwoc_mj.simulate("default", overrides={**STILL, "channel.max_bit_rate_bps": 5e4})
    free = uwoc_mj.simulate("default", overrides={**STILL, "channel.max_bit_rate_bps": 2e5})
    m = capped.metrics
    # the same light and noise: the SNR at 100 kb/s meets the BER target, as the uncapped run
    # shows, so the SNR is not why the capped link is down
    assert free.metrics["link_up_fraction"] == 1.0 and m["snr_db"] == free.metrics["snr_db"]
    state, seen = capped.trace["link_state"], capped.trace["in_view"] == 1
    assert seen.all() and np.all(state == 5)
    assert m["down_over_bandwidth_fraction"] == 1.0 and m["down_below_snr_fraction"] == 0.0
    assert m["link_up_fraction"] == 0.0 and m["outage_fraction"] == 1.0
    # the step still carries the rate it could run, up to the cap
    assert np.all(capped.trace["rate_bps"] == 5e4)
    assert "over bandwidth 100.0%" in _down_reasons(m)

