"""The zoo's turbulent cases against the gimbal left still, and what lost the view.

Runs the turbulent cases of one zoo seed (``benchmarks/zoo.py``'s draw, 60 s each) with a
tracker and with the gimbal left still (``uwoc_mj.scenario.STILL_GIMBAL``: no control, no
scan, no search), lists every case the tracker is less in view than the still gimbal, and
names, for each period the tracker is out of view while the still gimbal is in, the stage
that put the detector there (:func:`stage_of`):

- ``acquisition``: the supervisor searching or fitting first light (``lock_state`` 2 or 3;
  a first-light turn's scan counts here);
- ``gimbal``: the gimbal's axis itself out of view (the receiver's pointing loss at the
  axis's angle, without the scan's offset, at least ``zoo.IN_VIEW_LOSS_DB``), whatever
  drove it there (a controller's step, a coast on the rate);
- ``scan``: the axis in view, the scan stage's offset (the tracker's circle, aimed or not)
  carried the detector out.

In view is the zoo's: the pointing loss under ``zoo.IN_VIEW_LOSS_DB`` (docs/zoo.md). The
2026 zoo's report half is never run: with ``--zoo-seed 2026`` only ``--half tune``.

``--set SECTION.KEY=VALUE`` (repeatable, the value TOML: ``estimator.hold_still=false``) sets a
key in the tracked runs after the tracker's table (``benchmarks/zoo.py``'s ``--set``); the still
runs take ``STILL_GIMBAL`` over it.

    PYTHONPATH=$PWD python benchmarks/zoo_turbulence.py --zoo-seed 2027 --half all
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from uwoc_mj.tracking.supervisor import FIT, SEARCH

sys.path.insert(0, str(Path(__file__).resolve().parent))
import zoo  # noqa: E402 - the zoo's draw and its in-view level

#: ``lock_state`` codes (``sim/trace.py``, the supervisor's states) of its acquisition:
#: searching, fitting.
ACQUISITION_STATES = (float(SEARCH), float(FIT))
#: The zoo seed whose report half nobody but the lead runs (docs/zoo.md).
REPORT_SEED = zoo.ZOO_SEED


def axis_loss_db(optics, axis_deg: np.ndarray) -> np.ndarray:
    """The pointing loss (dB, 10 log10 rho(0) / rho(theta), capped as the channel caps it)
    of ``optics`` (a receiver optics kind, ``optics/receivers.py``) at the off-axis angles
    ``axis_deg``, the source in the plane of x: every shipped optics' rho depends on the
    off-axis angle alone."""
    from uwoc_mj.optics.channel import POINTING_LOSS_CAP_DB

    peak = optics.respond(0.0, 0.0, 1.0).fraction
    loss = np.empty(axis_deg.size)
    for k, theta in enumerate(np.radians(axis_deg)):
        rho = optics.respond(math.sin(theta), 0.0, math.cos(theta)).fraction
        ratio = rho / peak if peak > 0.0 else 0.0
        cap = 10.0 ** (-POINTING_LOSS_CAP_DB / 10.0)
        loss[k] = -10.0 * math.log10(ratio) if ratio > cap else POINTING_LOSS_CAP_DB
    return loss


def stage_of(lock_state: np.ndarray, axis_loss: np.ndarray, seen: np.ndarray,
             still_seen: np.ndarray) -> dict[str, int]:
    """Per stage (``acquisition``, ``gimbal``, ``scan``: the module's docstring), how many
    periods the tracked run is out of view (``seen`` false) while the still run is in
    (``still_seen`` true); ``lock_state`` and ``axis_loss`` (dB) are the tracked run's, per
    period."""
    lost = ~seen & still_seen
    acquisition = lost & np.isin(lock_state, ACQUISITION_STATES)
    gimbal = lost & ~acquisition & (axis_loss >= zoo.IN_VIEW_LOSS_DB)
    scan = lost & ~acquisition & ~gimbal
    return {"acquisition": int(acquisition.sum()), "gimbal": int(gimbal.sum()),
            "scan": int(scan.sum())}


def run_pair(case: dict, tracker: str, sets: dict | None = None) -> dict:
    """One case tracked (``tracker``, then ``sets``' dotted keys: ``zoo.apply_sets``) and still:
    in view, and the stages of the periods lost."""
    import uwoc_mj
    from uwoc_mj.scenario import STILL_GIMBAL
    from uwoc_mj.sim.hardware import build_link

    table = json.loads(json.dumps(case["table"]))
    table["estimator"] = {"kind": tracker}
    table = zoo.apply_sets(table, sets or {}, "zoo_turbulence.py")
    tracked = uwoc_mj.simulate(table)
    still = uwoc_mj.simulate(json.loads(json.dumps(table)), overrides=STILL_GIMBAL)
    tr, st = tracked.trace, still.trace
    seen = tr["pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    still_seen = st["pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    axis = np.degrees(np.hypot(tr["phi_rad"], np.nan_to_num(tr["tilt_rad"])))
    loss = axis_loss_db(build_link(tracked.scenario).optics, axis)
    return {**case["info"], "tracker": tracker, "in_view": float(seen.mean()),
            "still_in_view": float(still_seen.mean()),
            "stages": stage_of(tr["lock_state"], loss, seen, still_seen)}


def _run(job: tuple[dict, str, dict]) -> dict:
    return run_pair(*job)


def chosen_cases(zoo_seed: int, half: str, only: set[int] | None) -> list[dict]:
    """The seed's turbulent cases on ``half`` ("tune" or "all"), or those of ``only``."""
    if zoo_seed == REPORT_SEED and half != "tune":
        raise SystemExit(f"zoo seed {REPORT_SEED}: only --half tune (its report half is the "
                         "lead's, docs/zoo.md)")
    cases = zoo.draw_zoo(200, zoo_seed)
    return [c for c in cases if c["info"]["turbulence"]
            and (half == "all" or c["info"]["half"] == half)
            and (only is None or c["info"]["index"] in only)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--zoo-seed", type=int, default=REPORT_SEED)
    parser.add_argument("--half", choices=("tune", "all"), default="tune")
    parser.add_argument("--tracker", default="belief")
    parser.add_argument("--only", default=None, help="comma-separated case indices")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--out", default=None, help="write every case's result (JSON)")
    zoo.add_set_option(parser, "the tracked runs")
    args = parser.parse_args()
    sets = zoo.parse_sets(args.sets, "zoo_turbulence.py")
    only = None if args.only is None else {int(i) for i in args.only.split(",")}
    cases = chosen_cases(args.zoo_seed, args.half, only)
    zoo.check_sets(cases, args.tracker, sets, "zoo_turbulence.py")
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(_run, [(c, args.tracker, sets) for c in cases]))
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=1))
    below = [r for r in results if r["in_view"] < r["still_in_view"]]
    for r in below:
        stages = ", ".join(f"{k} {v}" for k, v in r["stages"].items() if v)
        print(f"{r['index']:4d} {r['family']:15s} {r['motion']:12s} "
              f"{'2 axes' if r['two_axes'] else '1 axis'}  {args.tracker} {r['in_view']:.3f} "
              f"still {r['still_in_view']:.3f}  lost: {stages}")
    print(f"zoo seed {args.zoo_seed} ({args.half}): {len(results)} turbulent cases, "
          f"{len(below)} less in view than the still gimbal")


if __name__ == "__main__":
    main()
