"""``uwoc-mj sweep``: one scenario over several seeds and controllers, in parallel processes.

Each combination is an ordinary run folder, ``DIR/<controller>-seed<N>/``, exactly what
``uwoc-mj run --seed N --controller K`` would write, so any of them can be plotted or rendered
later. ``DIR/summary.csv`` has one row per run; ``DIR/summary.md`` the mean and spread per
controller. Processes, not threads: MuJoCo's control callback is process-wide.
"""

from __future__ import annotations

import contextlib
import csv
import json
import multiprocessing
import os
import signal
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from uwoc_mj import runner
from uwoc_mj.errors import PhysicsUnstable, Terminated, UserInputError
from uwoc_mj.outputs import rundir
from uwoc_mj.scenario import Scenario, with_overrides

#: Columns of summary.csv (besides controller and seed), all from metrics.json.
SUMMARY_METRICS = ("rmse_phi_deg", "rmse_phi_second_half_deg", "max_abs_phi_deg",
                   "estimation_rmse_phi_deg", "settling_time_s", "link_availability",
                   "outage_count", "mean_v_d", "snr_db", "ber", "mean_received_power_dbm",
                   "mean_pointing_loss_db", "outage_fraction", "throughput_bps",
                   "control_effort", "wall_time_s")


# --------------------------------------------------------------------------- workers
# A worker ignores SIGINT (the terminal sends Ctrl-C to every process of the group; the
# parent decides) and turns SIGTERM into Terminated while a run is under way, so a run it
# stops keeps its rows like an interrupted `uwoc-mj run`. Once the shared stop event is
# set, a worker starts no more runs.

_stop = None
_running = False


def _init_worker(stop) -> None:
    global _stop
    _stop = stop
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _terminate_run)


def _terminate_run(signum, frame) -> None:
    if _running:
        raise Terminated()


def _one(scenario: Scenario, folder: str) -> dict | None:
    """Run one combination; its metrics (``complete`` false if stopped), or None if it was
    never started (the sweep was being stopped)."""
    global _running
    if _stop is not None and _stop.is_set():
        return None
    _running = True
    try:
        values, _ = runner.run_scenario(scenario, Path(folder))
        return values
    except (KeyboardInterrupt, PhysicsUnstable):
        return _partial_metrics(Path(folder))
    finally:
        _running = False


def _partial_metrics(folder: Path) -> dict | None:
    try:
        return json.loads((folder / "metrics.json").read_text())
    except (OSError, ValueError):
        return None


def run_sweep(scenario: Scenario, out_dir: Path, seeds: list[int], controllers: list[str],
              jobs: int, where: str, stream=None) -> list[dict]:
    """Run every (controller, seed) into ``out_dir``; return the metrics of those that ran.

    Ctrl-C (or SIGTERM) cancels the queue, stops the running workers (their runs keep their
    rows, ``"complete": false``), writes the summary of the finished and partial runs, then
    raises :class:`runner.Interrupted`.
    """
    stream = sys.stderr if stream is None else stream  # the current one, not import time's
    seeds, controllers = list(dict.fromkeys(seeds)), list(dict.fromkeys(controllers))
    plans = [(kind, seed, with_overrides(scenario, seed=seed, controller=kind, where=where))
             for kind in controllers for seed in seeds]  # every override checked up front
    claim_sweep_dir(out_dir)
    results: list[dict] = []
    stop = multiprocessing.get_context().Event()
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_init_worker, initargs=(stop,))
    futures: dict = {}
    seen: set = set()
    try:
        for kind, seed, s in plans:
            futures[pool.submit(_one, s, str(out_dir / f"{kind}-seed{seed}"))] = (kind, seed)
        for done, future in enumerate(as_completed(futures), 1):
            seen.add(future)
            kind, seed = futures[future]
            values = future.result()
            if values is None:
                continue
            results.append(values)
            state = "" if values.get("complete") else " (stopped: physics unstable)"
            rms, link = values.get("rmse_phi_deg"), values.get("link_availability")
            stream.write(f"[sweep] {done}/{len(plans)} {kind} seed {seed}: RMS phi "
                         f"{_num(rms, '.2f')} deg, link {_num(link, '.0%')}{state}\n")
            stream.flush()
        pool.shutdown(wait=True)
    except KeyboardInterrupt as error:
        results += _stop_workers(pool, stop, futures, seen)
        write_summary(out_dir, results, scenario.name)
        partial = sum(not r.get("complete") for r in results)
        raise runner.Interrupted(
            f"{'terminated (SIGTERM)' if isinstance(error, Terminated) else 'interrupted'}: "
            f"{len(results) - partial} of {len(plans)} runs finished, {partial} partial "
            f"(\"complete\": false); summary of both in {out_dir / 'summary.md'}") from None
    except BaseException:
        _stop_workers(pool, stop, futures, seen)
        write_summary(out_dir, results, scenario.name)
        raise
    write_summary(out_dir, results, scenario.name)
    return results


def _num(value, spec: str) -> str:
    return "n/a" if value is None else format(value, spec)


def _stop_workers(pool: ProcessPoolExecutor, stop, futures: dict, seen: set) -> list[dict]:
    """Cancel the queue, SIGTERM the workers' runs, wait for them; the metrics they kept."""
    stop.set()
    for future in futures:
        future.cancel()
    for process in list(getattr(pool, "_processes", {}).values()):
        with contextlib.suppress(ProcessLookupError):
            os.kill(process.pid, signal.SIGTERM)
    kept = []
    for future in futures:
        if future in seen or future.cancelled():
            continue
        while True:  # wait for it, however many more Ctrl-C come
            try:
                values = future.result(timeout=120)
                break
            except KeyboardInterrupt:
                continue
            except BaseException:  # noqa: BLE001 - a broken worker: nothing to keep
                values = None
                break
        if values is not None:
            kept.append(values)
    pool.shutdown(wait=True, cancel_futures=True)
    return kept


def claim_sweep_dir(out_dir: Path) -> None:
    """Create ``out_dir``, refusing a file or a folder that holds anything already (an
    earlier sweep's summary and runs are never mixed with, or overwritten by, a new one)."""
    if out_dir.exists() and not out_dir.is_dir():
        raise UserInputError(f"{out_dir}: --out: expected a folder, found a file")
    if out_dir.is_dir():
        used = sorted(p.name for p in out_dir.iterdir())
        if used:
            shown = ", ".join(used[:5]) + (", ..." if len(used) > 5 else "")
            raise UserInputError(f"{out_dir}: --out: expected a new or empty folder; it holds "
                                 f"{shown} (choose another --out)")
    rundir.prepare_run_dir(out_dir)


def write_summary(out_dir: Path, results: list[dict], name: str | None = None) -> None:
    """summary.csv (a row per run, finished or partial) and summary.md (mean ± std per
    controller over the finished runs; the partial ones listed below the table)."""
    results = sorted(results, key=lambda r: (r["controller"], r["seed"]))
    partial = [r for r in results if not r.get("complete", True)]
    with (out_dir / "summary.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(("controller", "seed", *SUMMARY_METRICS, "complete"))
        for r in results:
            writer.writerow((r["controller"], r["seed"],
                             *("" if r.get(k) is None else r.get(k) for k in SUMMARY_METRICS),
                             str(r.get("complete", True)).lower()))
    results = [r for r in results if r.get("complete", True)]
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
    name = name or (results[0]["name"] if results else "(none finished)")
    if not results:
        lines.append("| (none finished) | 0 | | | | | | | |")
    if partial:
        lines += ["", "Partial runs (interrupted or stopped, `\"complete\": false`; not in the "
                  "table): " + ", ".join(f"{r['controller']}-seed{r['seed']} "
                                         f"({r.get('control_steps', 0)} control steps)"
                                         for r in partial)]
    (out_dir / "summary.md").write_text(f"# Sweep of {name}\n\nMean ± std over seeds.\n\n"
                                        + "\n".join(lines) + "\n")


def default_jobs() -> int:
    """One process per core."""
    return max(1, os.cpu_count() or 1)


#: Most runs one sweep may plan (seeds times controllers).
MAX_RUNS = 10_000
MAX_SEED = 2**32 - 1


def parse_seeds(text: str) -> list[int]:
    """'0-4' or '0,3,7' (or a mix) as a sorted list of distinct seeds, each 0..2^32-1, at most
    ``MAX_RUNS`` of them (checked before any range is expanded)."""
    seeds = set()
    for part in text.split(","):
        part = part.strip()
        if "-" in part:
            first, last = (int(v) for v in part.split("-", 1))
            if not 0 <= first <= last <= MAX_SEED or last - first >= MAX_RUNS:
                raise ValueError(text)
            seeds.update(range(first, last + 1))
        elif part:
            seeds.add(int(part))
        if len(seeds) > MAX_RUNS:
            raise ValueError(text)
    if not seeds or min(seeds) < 0 or max(seeds) > MAX_SEED:
        raise ValueError(text)
    return sorted(seeds)
