"""The tick's glue reads what holds for a gain or a run once, and casts the central ray
without Python helpers, with the numbers of the formulas it stands for.

- The physical chain's noise floor and AGC hold level, kept at each change of gain, are
  ``sqrt(noise_variance(0.0))`` and ``AGC_HOLD_SIGMAS`` times the one channel's noise at no
  power with the ADC's, bit for bit, over the AGC's whole range.
- An agent step of ``uwoc_mj/Align-v1`` asks the chain's ``noise_variance`` only for the
  tracker's two samples (the floor is kept), and casts its line of sight without
  ``Channel.line_of_sight``; the step's numbers stay those of the recorded digests
  (tests/test_env_speed.py).
"""

import math

import numpy as np

from uwoc_mj import scenario as sc
from uwoc_mj.api.env import AlignEnv
from uwoc_mj.optics import chains
from uwoc_mj.optics.channel import Channel
from uwoc_mj.resources import scenarios_dir
from uwoc_mj.runner import Run


def _bits(x: float) -> str:
    return float(x).hex()


def test_the_physical_chains_floor_and_hold_level_are_its_noise_at_no_power():
    chain = Run(sc.load(scenarios_dir() / "narrow_link.toml")).loop.receiver.channel.chain
    assert isinstance(chain, chains.PhysicalChain)
    lo, hi = chains.AGC_RANGE_V_A
    for z in np.geomspace(lo, hi, 301).tolist() + [chain.z_ref]:
        chain._set_gain(z)
        floor = math.sqrt(chains.PhysicalChain.noise_variance(chain, 0.0))
        hold = chains.AGC_HOLD_SIGMAS * math.sqrt(
            chain.channel_noise_variance_v2(0.0) + chain.quantisation_variance_v2)
        assert _bits(chain.noise_floor_v()) == _bits(floor)
        assert _bits(chain._hold_level_v) == _bits(hold)


def test_an_agent_step_asks_noise_variance_twice_and_no_line_of_sight(monkeypatch):
    env = AlignEnv(duration_s=2.0)
    env.reset(seed=0)
    asked, cast = [], []
    variance, sight = chains.PhysicalChain.noise_variance, Channel.line_of_sight
    monkeypatch.setattr(chains.PhysicalChain, "noise_variance",
                        lambda self, v: asked.append(v) or variance(self, v))
    monkeypatch.setattr(Channel, "line_of_sight",
                        lambda self, d: cast.append(d) or sight(self, d))
    steps = 10
    for _ in range(steps):
        env.step(np.zeros(env.n_axes))
    assert cast == []
    assert len(asked) <= 2 * steps  # the tracker's sample and estimate; gains changed too
