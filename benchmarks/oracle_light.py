"""Whether the zoo's "light available" says what a perfect pointer could reach: each zoo case
run once with the gimbal pointed at the truth (an oracle), against ``zoo.light_at_receiver``.

The oracle: the case's scenario with the gimbal left still (``STILL_GIMBAL``: no scan, no
search) and an ideal servo's command path (no velocity quantum, no backlash, an exact
encoder), and the loop's action hook (``ClosedLoop.action``) in place of the controllers:
each tick it reads the true misalignment of the gimbal's axis (the channel's own geometry,
``Channel.geometry``) and commands the rate that closes most of the error left two periods
on (:class:`Oracle`; eq. 6: phi_k+1 = phi_k + g_k - omega_k).
What it reports per case: the oracle's pointing error (RMS and largest, deg, after its
first second), its share of the run in view by the zoo's measure (pointing loss < 10 dB),
the share the light is seen by the trace's own ``in_view`` column (the detector's signal
above ``metrics.in_view_sigmas`` noise floors with a clear line of sight: what a perfectly
pointed receiver sees), the zoo's ``light_available`` computed on the oracle's own trace,
and the periods where the two disagree. The 2026 zoo's report half is never run.

    PYTHONPATH=$PWD python benchmarks/oracle_light.py --half tune --jobs 2 [--only 6 34]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import zoo  # noqa: E402 - the zoo's draw, its in-view level and light

#: The oracle's ideal servo command path (the pointing's hardware is not what is judged).
IDEAL_SERVO = {"receiver.gimbal.velocity_unit_rad_s": 0.0, "receiver.gimbal.backlash_deg": 0.0,
               "receiver.gimbal.encoder_counts_per_rev": 0}
#: The share of the error left two periods on that the oracle's command closes.
GAIN = 0.7


class Oracle:
    """The loop's action hook: u per axis (deg per period, eq. 6) from the true misalignment
    (the channel's geometry) and the gimbal's encoder angle G: the bearing b = G - phi, its
    change omega over the last period, and the rate over the period after the coming one
    that closes :data:`GAIN` of the error left two periods on, omega + GAIN (b + omega - G -
    g) with g the rate in force (a deadbeat 1 rings against the servo's lag)."""

    def __init__(self, n_axes: int) -> None:
        self.n_axes = n_axes
        self.last_b = None

    def __call__(self, loop) -> list[float]:
        end = loop.receiver
        geometry = end.channel.geometry()
        phi = (math.degrees(geometry.phi_pan_rad), math.degrees(geometry.phi_tilt_rad))
        g_now = list(end.rate_deg)
        b = [float(end._encoder_deg[a]) - phi[a] for a in range(self.n_axes)]
        omega = ([0.0] * self.n_axes if self.last_b is None
                 else [b[a] - self.last_b[a] for a in range(self.n_axes)])
        self.last_b = b
        u = []
        for a in range(self.n_axes):
            ahead = b[a] + omega[a] - (float(end._encoder_deg[a]) + g_now[a])
            u.append(omega[a] + GAIN * ahead - g_now[a])
        return u


def oracle_run(table: dict):
    """(the trace, the scenario) of ``table`` pointed by :class:`Oracle`."""
    from uwoc_mj.runner import Run
    from uwoc_mj.scenario import STILL_GIMBAL, from_dict, with_dotted

    s = with_dotted(from_dict(json.loads(json.dumps(table)), table["name"]),
                    {**STILL_GIMBAL, **IDEAL_SERVO}, where="oracle_light")
    run = Run(s)
    run.loop.action = Oracle(len(s.receiver.axes))
    from uwoc_mj.api.library import Columns

    return Columns(run.simulate()), s


def judge(case: dict) -> dict:
    tr, s = oracle_run(case["table"])
    t = tr["t_s"]
    err = np.degrees(np.hypot(tr["phi_rad"], np.nan_to_num(tr["tilt_rad"])))
    settled = err[t >= 1.0]
    seen_light = tr["in_view"] > 0.5
    lit = zoo.light_at_receiver(tr, s)
    info = case["info"]
    return {"index": info["index"], "family": info["family"], "motion": info["motion"],
            "turbulence": info["turbulence"], "half_fov_deg": info["half_fov_deg"],
            "rms_deg": float(np.sqrt(np.mean(settled ** 2))), "max_deg": float(settled.max()),
            "in_view": float(np.mean(tr["pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB)),
            "sees_light": float(np.mean(seen_light)), "light_available": float(np.mean(lit)),
            "disagree": int(np.sum(seen_light != lit)),
            "disagree_after_1s": int(np.sum((seen_light != lit) & (t >= 1.0)))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--zoo-seed", type=int, default=zoo.ZOO_SEED)
    parser.add_argument("--half", choices=("tune", "all"), default="tune")
    parser.add_argument("--only", type=int, nargs="*")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--duration-s", type=float)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    cases = zoo.development_cases(args.zoo_seed, args.half, args.only)
    for c in cases:
        if args.duration_s is not None:
            c["table"]["duration_s"] = args.duration_s
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(judge, cases))
    print("case family         motion      turb  rms_deg max_deg in_view sees_light "
          "light_available disagree (after 1 s)")
    for r in results:
        print(f"{r['index']:4d} {r['family']:14s} {r['motion']:11s} "
              f"{'y' if r['turbulence'] else 'n'}    {r['rms_deg']:7.4f} {r['max_deg']:7.3f} "
              f"{r['in_view']:.3f}   {r['sees_light']:.3f}      {r['light_available']:.3f}"
              f"        {r['disagree']} ({r['disagree_after_1s']})")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
