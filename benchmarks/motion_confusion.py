"""The motion selector (``benchmarks/motion_select.py``) and the sway fit's own gates
(``SwayHistory.fit``) on simulated bearings whose motion is known: still, a constant trend,
a random walk (an OU velocity), a sway; each with white noise on the bearings. Prints the
confusion table (rows the truth, columns what was chosen) of the selector and, per truth,
how often the sway fit's gates alone would follow a sway (docs/history/zoo.md, "Which motion is
this?").

In in-view radii R = 1 deg (the selector's and the gates' numbers scale with R):

- still: b = c + noise;
- trend: b = c + r k, |r| 0.01-0.05 R a period (0.1-0.5 deg/s at R = 1 deg);
- walk: b_k = b_{k-1} + v_k, v_k = a v_{k-1} + e_k, a = exp(-1 / tau), tau 30-200 periods
  (the zoo's walks' 3-20 s), e_k's std such that v's rms is 0.01-0.06 R a period;
- sway: b = c + A sin(2 pi k / T + phi), T 60-300 periods, A 1.5-6 R, two axes at a ratio of
  0.3 (the zoo's tilt share);

the noise's std 0.05-0.2 R; the bearings span ``--span`` periods ending at the newest (for
the sway, that many of its periods when ``--span`` is under 5: a share of its period).

    PYTHONPATH=$PWD python benchmarks/motion_confusion.py --n 200 --seed 0
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from uwoc_mj.tracking import sway
from uwoc_mj.tracking.sway import SWAY_MIN_SPAN, SwayHistory

sys.path.insert(0, str(Path(__file__).resolve().parent))
from motion_select import MODELS, STILL, SWAY, TREND, WALK, select_motion  # noqa: E402

RADIUS = 1.0


def simulate(motion: str, rng: np.random.Generator, n_periods: int = 240,
             sway_share: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(ks, bearings (n, 2)) of one draw of ``motion`` (module docstring), over
    ``n_periods`` periods (a sway over ``sway_share`` of its period where given)."""
    noise = rng.uniform(0.05, 0.2) * RADIUS
    if motion == SWAY:
        period = rng.uniform(60.0, 300.0)
        n = int(round(sway_share * period)) if sway_share is not None else n_periods
    else:
        n = n_periods
    k = np.arange(n, dtype=float)
    if motion == STILL:
        b = np.zeros((n, 2)) + rng.normal(0.0, 2.0, 2)
    elif motion == TREND:
        r = rng.uniform(0.01, 0.05) * rng.choice([-1.0, 1.0], 2) * np.array([1.0, 0.3])
        b = rng.normal(0.0, 2.0, 2) + np.multiply.outer(k, r)
    elif motion == WALK:
        tau = rng.uniform(30.0, 200.0)
        a = math.exp(-1.0 / tau)
        v_rms = rng.uniform(0.01, 0.06) * RADIUS
        e = rng.normal(0.0, v_rms * math.sqrt(1.0 - a * a), (n, 2)) * np.array([1.0, 0.3])
        v = np.empty((n, 2))
        v[0] = rng.normal(0.0, v_rms, 2) * np.array([1.0, 0.3])
        for j in range(1, n):
            v[j] = a * v[j - 1] + e[j]
        b = np.cumsum(v, axis=0)
    elif motion == SWAY:
        amp = rng.uniform(1.5, 6.0) * RADIUS
        phi = rng.uniform(0.0, 2.0 * math.pi)
        w = 2.0 * math.pi / period
        s = np.sin(w * k + phi)
        b = np.column_stack([amp * s, 0.3 * amp * s]) + rng.normal(0.0, 2.0, 2)
    else:
        raise ValueError(motion)
    return k, b + rng.normal(0.0, noise, b.shape)


def gates_follow(k: np.ndarray, b: np.ndarray, min_span: float = SWAY_MIN_SPAN) -> bool:
    """Whether ``SwayHistory.fit``'s gates alone (a span of ``min_span`` of the period, set
    as ``sway.SWAY_MIN_SPAN`` for the call) make a sway to follow of these bearings."""
    h = SwayHistory()
    for kk, bb in zip(k, b, strict=True):
        h.add(int(kk), bb)
    kept = sway.SWAY_MIN_SPAN
    sway.SWAY_MIN_SPAN = min_span
    try:
        return h.fit(RADIUS) is not None
    finally:
        sway.SWAY_MIN_SPAN = kept


def confusion(n: int, seed: int, n_periods: int, sway_share: float | None,
              min_span: float = SWAY_MIN_SPAN):
    """{truth: {chosen: count}} of the selector, {truth: the gates' follows} and {truth:
    the gates' follows the selector calls a sway}."""
    rng = np.random.default_rng(seed)
    table = {m: dict.fromkeys((*MODELS, "none"), 0) for m in MODELS}
    gates = dict.fromkeys(MODELS, 0)
    both = dict.fromkeys(MODELS, 0)
    for truth in MODELS:
        for _ in range(n):
            k, b = simulate(truth, rng, n_periods, sway_share)
            got = select_motion(k, b, RADIUS)
            table[truth][got.motion if got is not None else "none"] += 1
            follows = gates_follow(k, b, min_span)
            gates[truth] += follows
            both[truth] += follows and got is not None and got.motion == SWAY
    return table, gates, both


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200, help="draws per motion")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--periods", type=int, default=240,
                        help="bearings' span (periods) for still, trend and walk")
    parser.add_argument("--sway-share", type=float, default=None,
                        help="the sway's bearings over this share of its period "
                             "(default: --periods periods)")
    parser.add_argument("--min-span", type=float, default=SWAY_MIN_SPAN,
                        help="the gates' span of the period (sway.SWAY_MIN_SPAN)")
    args = parser.parse_args(argv)
    table, gates, both = confusion(args.n, args.seed, args.periods, args.sway_share,
                                   args.min_span)
    cols = (*MODELS, "none")
    print("| truth | " + " | ".join(cols) + " | the gates follow | gates and selector |")
    print("|---" * (len(cols) + 3) + "|")
    for truth in MODELS:
        print(f"| {truth} | " + " | ".join(str(table[truth][c]) for c in cols)
              + f" | {gates[truth]} | {both[truth]} |")


if __name__ == "__main__":
    main()
