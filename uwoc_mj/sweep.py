"""``uwoc-mj sweep``: one scenario over several seeds and controllers, in parallel processes.

Each combination is an ordinary run folder, ``DIR/<controller>-seed<N>/``, exactly what
``uwoc-mj run --seed N --controller K`` would write, so any of them can be plotted or rendered
later. ``DIR/summary.csv`` has one row per run; ``DIR/summary.md`` the mean and spread per
controller. Processes, not threads: MuJoCo's control callback is process-wide.
"""

from __future__ import annotations

import csv
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from uwoc_mj import runner
from uwoc_mj.outputs import rundir
from uwoc_mj.scenario import Scenario, with_overrides

#: Columns of summary.csv (besides controller and seed), all from metrics.json.
SUMMARY_METRICS = ("rmse_phi_deg", "rmse_phi_second_half_deg", "max_abs_phi_deg",
                   "estimation_rmse_phi_deg", "settling_time_s", "link_availability",
                   "outage_count", "mean_v_d", "snr_db", "ber", "mean_received_power_dbm",
                   "mean_pointing_loss_db", "outage_fraction", "throughput_bps",
                   "control_effort", "wall_time_s")


def _one(scenario: Scenario, folder: str) -> dict:
    values, _ = runner.run_scenario(scenario, Path(folder))
    return values


def run_sweep(scenario: Scenario, out_dir: Path, seeds: list[int], controllers: list[str],
              jobs: int, where: str, stream=sys.stderr) -> list[dict]:
    """Run every (controller, seed) into ``out_dir``; return the metrics of those that ran."""
    plans = [(kind, seed, with_overrides(scenario, seed=seed, controller=kind, where=where))
             for kind in controllers for seed in seeds]  # every override checked up front
    rundir.prepare_run_dir(out_dir)
    results = []
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(_one, s, str(out_dir / f"{kind}-seed{seed}")): (kind, seed)
                   for kind, seed, s in plans}
        try:
            for done, future in enumerate(as_completed(futures), 1):
                kind, seed = futures[future]
                values = future.result()
                results.append(values)
                stream.write(f"[sweep] {done}/{len(plans)} {kind} seed {seed}: RMS phi "
                             f"{values['rmse_phi_deg']:.2f} deg, link "
                             f"{100 * values['link_availability']:.0f}%\n")
                stream.flush()
        except BaseException:
            for future in futures:
                future.cancel()
            raise
        finally:
            write_summary(out_dir, results)
    return results


def write_summary(out_dir: Path, results: list[dict]) -> None:
    """summary.csv (a row per run) and summary.md (mean ± std per controller)."""
    results = sorted(results, key=lambda r: (r["controller"], r["seed"]))
    with (out_dir / "summary.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(("controller", "seed", *SUMMARY_METRICS))
        for r in results:
            writer.writerow((r["controller"], r["seed"],
                             *("" if r.get(k) is None else r.get(k) for k in SUMMARY_METRICS)))
    lines = ["| controller | runs | RMS φ (deg) | φ̂ RMSE (deg) | link availability | "
             "pointing loss (dB) | outage fraction | throughput (Mb/s) | settled runs |",
             "|---|---|---|---|---|---|---|---|---|"]
    for kind in sorted({r["controller"] for r in results}):
        rows = [r for r in results if r["controller"] == kind]

        def spread(key: str, rows=rows, scale: float = 1.0) -> str:
            values = np.array([r[key] for r in rows], dtype=float) * scale
            std = values.std(ddof=1) if values.size > 1 else 0.0
            return f"{values.mean():.2f} ± {std:.2f}"

        settled = sum(r["settling_time_s"] is not None for r in rows)
        lines.append(f"| {kind} | {len(rows)} | {spread('rmse_phi_deg')} | "
                     f"{spread('estimation_rmse_phi_deg')} | {spread('link_availability')} | "
                     f"{spread('mean_pointing_loss_db')} | {spread('outage_fraction')} | "
                     f"{spread('throughput_bps', scale=1e-6)} | {settled}/{len(rows)} |")
    name = results[0]["name"] if results else "(none finished)"
    (out_dir / "summary.md").write_text(f"# Sweep of {name}\n\nMean ± std over seeds.\n\n"
                                        + "\n".join(lines) + "\n")


def default_jobs() -> int:
    """One process per core."""
    return max(1, os.cpu_count() or 1)


def parse_seeds(text: str) -> list[int]:
    """'0-4' or '0,3,7' (or a mix) as a sorted list of distinct seeds."""
    seeds = set()
    for part in text.split(","):
        part = part.strip()
        if "-" in part:
            first, last = (int(v) for v in part.split("-", 1))
            seeds.update(range(first, last + 1))
        elif part:
            seeds.add(int(part))
    if not seeds or min(seeds) < 0:
        raise ValueError(text)
    return sorted(seeds)
