"""Misalignment against the scintillation index on the turbulence scenario (docs table).

    python benchmarks/turbulence_sweep.py [--seeds 3]
"""

from __future__ import annotations

import argparse

import numpy as np

import uwoc_mj
from uwoc_mj.resources import scenarios_dir
from uwoc_mj.scenario import from_dict, load, to_dict


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()
    base = to_dict(load(scenarios_dir() / "turbulence.toml"))
    print("| σ_I² | RMS φ, LQR (deg) | φ̂ RMSE (deg) | RMS φ, open loop (deg) |")
    print("|---|---|---|---|")
    for index in (0.0, 0.0003, 0.001, 0.003, 0.01):
        row = {}
        for kind in ("lqr", "none"):
            values = []
            for seed in range(args.seeds):
                table = {**base, "seed": seed}
                table["channel"] = {**base["channel"], "scintillation_index": index}
                # The still gimbal takes no keys of the LQR's (q_diag, r_diag).
                table["controller"] = ({**base["controller"], "kind": kind} if kind != "none"
                                       else {"kind": "none"})
                values.append(uwoc_mj.simulate(from_dict(table)).metrics)
            row[kind] = values
        lqr, none = row["lqr"], row["none"]
        print(f"| {index:g} | {np.mean([v['rmse_phi_deg'] for v in lqr]):.2f} | "
              f"{np.mean([v['estimation_rmse_phi_deg'] for v in lqr]):.2f} | "
              f"{np.mean([v['rmse_phi_deg'] for v in none]):.2f} |", flush=True)


if __name__ == "__main__":
    main()
