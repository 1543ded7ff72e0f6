"""The belief's posterior calibration on the zoo's bare photodiodes, calm or turbulent.

Per tracked period and axis, z = (phi - m) / s: phi the true misalignment of the gimbal's
axis at the sample (the trace's ``phi_rad``, and ``tilt_rad`` on two axes), m and s the
posterior's mean of phi (``BeliefTracker.phi_mean_deg``, G - b) and its std (``std_deg``)
right after that sample's update. A calibrated posterior gives E[z^2] = 1 and |z| > 2 in
4.6 % of periods. The tracker's samples are matched to the trace's rows in order by their
scan offset (``reading.psi_deg`` against ``psi_rad``): the first-light turn's rows and the
coasting periods have no update and are skipped. Also per case: in view (the zoo's level,
``zoo.IN_VIEW_LOSS_DB``) and the RMS pointing error over the second half, as ``zoo.run_case``
gives them. The 2026 zoo's report half is never run: with 2026 only its tune half.

    PYTHONPATH=$PWD python benchmarks/belief_calibration.py --turbulent 2026 2027 2028 2029
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from uwoc_mj.tracking import belief

sys.path.insert(0, str(Path(__file__).resolve().parent))
import zoo  # noqa: E402 - the zoo's draw and its in-view level

#: The share of a standard normal beyond 2 in magnitude.
TWO_SIGMA_SHARE = math.erfc(2.0 / math.sqrt(2.0))


def cases(seeds: list[int], turbulent: bool) -> list[dict]:
    """The bare-photodiode cases of ``seeds`` with or without turbulence (2026: tune half)."""
    out = []
    for seed in seeds:
        for case in zoo.draw_zoo(200, seed):
            info = case["info"]
            if info["family"] != "bare" or info["turbulence"] != turbulent:
                continue
            if seed == zoo.ZOO_SEED and info["half"] != "tune":
                continue
            out.append({**case, "info": {**info, "zoo_seed": seed}})
    return out


def z_values(posterior: list, trace: dict) -> np.ndarray:
    """z per matched period and axis from ``posterior`` (per update: psi (deg), the
    posterior's phi mean (deg) and std (deg) per axis) and the run's ``trace``."""
    psi = np.degrees(trace["psi_rad"])
    truth = [np.degrees(trace["phi_rad"]), np.degrees(np.nan_to_num(trace["tilt_rad"]))]
    row, z = -1, []
    for psi_deg, mean, std in posterior:
        row += 1
        while row < psi.size and abs(psi[row] - psi_deg) > 1e-6:
            row += 1
        if row >= psi.size:
            break
        z.extend((truth[a][row] - mean[a]) / std[a] for a in range(len(mean)))
    return np.array(z)


def run(case: dict, duration_s: float | None) -> dict:
    """One case with the belief: its z values, in view and RMS."""
    import uwoc_mj

    table = json.loads(json.dumps(case["table"]))
    table["estimator"] = {"kind": "belief"}
    if duration_s is not None:
        table["duration_s"] = duration_s
    posterior = []
    step = belief.BeliefTracker.step

    def recorded(self, reading, u_prev):
        x = step(self, reading, u_prev)
        posterior.append((float(reading.psi_deg[0]), self.phi_mean_deg.tolist(),
                          self.std_deg.tolist()))
        return x

    belief.BeliefTracker.step = recorded
    try:
        r = uwoc_mj.simulate(table)
    finally:
        belief.BeliefTracker.step = step
    tr = r.trace
    total = np.degrees(np.hypot(tr["phi_rad"], np.nan_to_num(tr["tilt_rad"])))
    return {"z": z_values(posterior, tr),
            "in_view": float(np.mean(tr["pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB)),
            "rms_deg": float(np.sqrt(np.mean(total[total.size // 2:] ** 2)))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("seeds", type=int, nargs="+", help="zoo seeds")
    parser.add_argument("--turbulent", action="store_true", help="turbulent cases (else calm)")
    parser.add_argument("--duration-s", type=float, help="each run's length (default 60 s)")
    args = parser.parse_args()
    pooled = []
    for case in cases(args.seeds, args.turbulent):
        result = run(case, args.duration_s)
        z = result["z"]
        pooled.append(z)
        print(f"{case['info']['zoo_seed']}:{case['info']['index']:<4d} n {z.size:5d}"
              f"  mean z^2 {np.mean(z * z):6.2f}  |z|>2 {np.mean(abs(z) > 2):.3f}"
              f"  in view {result['in_view']:.4f}  RMS {result['rms_deg']:.2f} deg", flush=True)
    z = np.concatenate(pooled)
    print(f"pooled: n {z.size}  mean z^2 {np.mean(z * z):.2f} (1)  median z^2"
          f" {np.median(z * z):.3f} (0.455)  |z|>2 {np.mean(abs(z) > 2):.3f}"
          f" ({TWO_SIGMA_SHARE:.3f})")


if __name__ == "__main__":
    main()
