"""Why a zoo case's belief tracker is out of view while the light is there: each period
classed by what drove the gimbal and what was out.

Runs zoo cases (any optics, calm or turbulent; ``benchmarks/zoo.py``'s draw, 60 s) with the
belief tracker, recording each period's posterior (wrapping ``Supervisor.command``, which
turns the supervisor's compiled period off, ``supervisor.as_defined``: the numbers are the
same), and for every period out of view (pointing loss >= 10 dB) while a perfectly pointed
receiver would have the light (``zoo.light_at_receiver``) names the cause:

- ``search``, ``fit``, ``coast``: the supervisor searched, fitted (held still for the
  first-light turn) or coasted (no sample);
- ``axis``: tracking or held, the gimbal's own axis off the transmitter by more than the
  in-view radius (``BeliefTracker.in_view_deg``): the gimbal was not where the light is;
- ``probe``: tracking or held, the axis within the in-view radius but the detector (axis
  plus the scan's offset) past it: the scan circle crossed the view's edge.

For tracked periods it also gives the posterior's error against the truth in its own stds
(z, per axis, the largest), the share of tracked periods with the truth beyond 3 stds, the
median std and error (deg). ``--periods`` prints each lost period with its neighbours.
``--odds`` prints, over the cases' lit tracked and held periods, the posterior's own chance
that the detector is in view where the scan sent it (P_probe) and on the gimbal's axis
(P_hold), binned by P_probe against how often it was (:func:`probe_odds`: the grid's
``in_view_fractions`` at radius 0, as the scan was sent: the run is the same).
The 2026 zoo's report half is never run (``--half tune``, or another ``--zoo-seed``).

``--set SECTION.KEY=VALUE`` (repeatable, the value TOML: ``estimator.hold_still=false``) sets a
key in the belief's runs after its estimator table (``benchmarks/zoo.py``'s ``--set``).

    PYTHONPATH=$PWD python benchmarks/loss_causes.py --zoo-seed 2032 --half all --only 10 11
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

CAUSES = ("search", "fit", "coast", "axis", "probe")


def recorded_run(table: dict, sets: dict | None = None) -> tuple[list[dict], object, object]:
    """(one row per supervisor command of the belief tracker's run of ``table``, ``sets``'
    dotted keys set after its estimator table (``zoo.apply_sets``), the run's trace, its
    scenario): the drive, the posterior's phi = G - b and std per axis (deg), the
    confidence, the circle's radius, the in-view radius and whether the gate held."""
    import uwoc_mj
    from uwoc_mj.tracking import supervisor
    from uwoc_mj.tracking.belief import BeliefTracker

    rows: list[dict] = []
    odds: dict[int, tuple[float, float]] = {}
    command = supervisor.Supervisor.command
    scan = BeliefTracker.scan_deg

    def scanned(self, k):
        psi = scan(self, k)
        odds[len(rows)] = probe_odds(self, psi)
        return psi

    def commanded(self, tick, rate_now_deg):
        u = command(self, tick, rate_now_deg)
        t = self.tracker
        if isinstance(t, BeliefTracker):
            rows.append({"drive": tick.drive, "u": [float(v) for v in u],
                         "phi_hat": [float(t.G[a] - t.mean[a]) for a in range(t.n_axes)],
                         "std": [math.sqrt(v) for v in t.var], "conf": float(t.confidence),
                         "amp": float(t.amplitude_deg), "R": float(t.in_view_deg),
                         "scale": float(t.process_scale)})
        return u

    table = json.loads(json.dumps(table))
    table["estimator"] = {"kind": "belief"}
    table = zoo.apply_sets(table, sets or {}, "loss_causes.py")
    supervisor.Supervisor.command = commanded
    BeliefTracker.scan_deg = scanned
    try:
        result = uwoc_mj.simulate(table)
    finally:
        supervisor.Supervisor.command = command
        BeliefTracker.scan_deg = scan
    for k, row in enumerate(rows):  # the scan sent for period k, asked after period k - 1
        row["p_probe"], row["p_hold"] = odds.get(k, (math.nan, math.nan))
    return rows, result.trace, result.scenario


def probe_odds(tracker, psi) -> tuple[float, float]:
    """(P_probe, P_hold): the posterior's chance that the transmitter is within the in-view
    radius of the detector at the scan's offset ``psi`` (deg, per axis) and of the gimbal's
    axis, at the next sample (the axis G + g, the bearing carried by its rate omega:
    ``BeliefTracker.scan_deg``'s error), from the grid (``in_view_fractions`` at radius 0)."""
    n = tracker.n_axes
    base = [tracker.G[a] + tracker._g_next[a] - tracker.centre[a] - tracker.rates[a].omega
            for a in range(n)]
    probe = [base[a] + float(psi[a]) for a in range(n)]
    p_probe, p_hold = tracker.in_view_fractions(probe, base, amplitude_deg=0.0)
    return float(p_probe), float(p_hold)


def classify(case: dict, sets: dict | None = None) -> dict:
    """The case's lost periods by cause (:data:`CAUSES`) and its posterior's calibration, the
    belief run with ``sets``' dotted keys (:func:`recorded_run`)."""
    from uwoc_mj.tracking.supervisor import COAST, FIT, HELD, HELD_STILL, SEARCH, TRACK

    rows, tr, scenario = recorded_run(case["table"], sets)
    n = len(tr["t_s"])
    seen = tr["pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    lit = zoo.light_at_receiver(tr, scenario)
    state = tr["lock_state"].astype(int)
    phi = np.degrees(tr["phi_rad"])
    tilt = np.degrees(np.nan_to_num(tr["tilt_rad"]))
    axis_off = np.hypot(phi, tilt)
    r_view = rows[-1]["R"] if rows else math.nan
    causes = dict.fromkeys(CAUSES, 0)
    lost = []
    for k in np.flatnonzero(~seen & lit):
        s = state[k]
        cause = ({SEARCH: "search", FIT: "fit", COAST: "coast"}.get(s)
                 or ("axis" if axis_off[k] > r_view else "probe"))
        causes[cause] += 1
        lost.append(int(k))
    z, err, std = [], [], []
    two = case["table"]["receiver"]["axes"] == ["pan", "tilt"]
    for k in range(min(n, len(rows))):
        if state[k] not in (TRACK, HELD, HELD_STILL) or not seen[k]:
            continue
        r = rows[k]
        truth = [phi[k], tilt[k]] if two else [phi[k]]
        zs = [abs(truth[a] - r["phi_hat"][a]) / max(r["std"][a], 1e-12)
              for a in range(len(truth))]
        z.append(max(zs))
        err.append(math.hypot(*[truth[a] - r["phi_hat"][a] for a in range(len(truth))]))
        std.append(max(r["std"]))
    info = case["info"]
    odds = [(rows[k]["p_probe"], rows[k]["p_hold"], bool(seen[k]))
            for k in range(min(n, len(rows)))
            if lit[k] and state[k] in (TRACK, HELD) and math.isfinite(rows[k]["p_probe"])]
    return {"index": info["index"], "family": info["family"], "motion": info["motion"],
            "two_axes": info["two_axes"], "turbulence": info["turbulence"],
            "inside": info["inside"], "half_fov_deg": info["half_fov_deg"],
            "in_view": float(seen.mean()), "light_available": float(lit.mean()),
            "in_view_lit": float(seen[lit].mean()) if lit.any() else None,
            "R_deg": r_view, "causes": causes, "lost": lost,
            "beyond_3_std": float(np.mean(np.array(z) > 3.0)) if z else None,
            "median_std_deg": float(np.median(std)) if std else None,
            "median_error_deg": float(np.median(err)) if err else None,
            "scale_max": max((r["scale"] for r in rows), default=None),
            "odds": odds, "lost_odds": [(rows[k]["p_probe"], rows[k]["p_hold"])
                                        for k in lost if k < len(rows)]}


#: :func:`odds_table`'s bins of P_probe.
ODDS_EDGES = (0.0, 0.5, 0.9, 0.99, 0.999, 1.0)


def odds_table(results: list[dict]) -> str:
    """The cases' lit tracked and held periods (``classify``'s odds) binned by P_probe: how
    many, the mean P_probe and P_hold, the share in view; and the losses expected from
    P_probe against those counted."""
    odds = np.array([o for r in results for o in r["odds"]], dtype=float).reshape(-1, 3)
    out = ["P_probe bin      periods  mean P_probe  in view  mean P_hold"]
    for i, (lo, hi) in enumerate(zip(ODDS_EDGES[:-1], ODDS_EDGES[1:], strict=True)):
        last = i == len(ODDS_EDGES) - 2
        m = (odds[:, 0] >= lo) & ((odds[:, 0] <= hi) if last else (odds[:, 0] < hi))
        if m.any():
            out.append(f"[{lo:.3g}, {hi:.3g}{']' if last else ')'}  {int(m.sum()):9d}  "
                       f"{odds[m, 0].mean():12.4f}  {odds[m, 2].mean():7.4f}  "
                       f"{odds[m, 1].mean():11.4f}")
    out.append(f"expected out of view (sum of 1 - P_probe) {np.sum(1.0 - odds[:, 0]):.1f}, "
               f"counted {int(np.sum(odds[:, 2] == 0.0))}, of {len(odds)} periods")
    return "\n".join(out)


def period_table(case: dict, around: int = 3, sets: dict | None = None) -> str:
    """Each lost period (light there) with ``around`` periods either side: t, lock state,
    the axis's true error and the posterior's (deg, pan; tilt where two), std, confidence,
    the scan's offset and the pointing loss."""
    rows, tr, scenario = recorded_run(case["table"], sets)
    seen = tr["pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    lit = zoo.light_at_receiver(tr, scenario)
    lost = np.flatnonzero(~seen & lit)
    shown = sorted({j for k in lost for j in range(max(k - around, 0),
                                                    min(k + around + 1, len(rows)))})
    phi, tilt = np.degrees(tr["phi_rad"]), np.degrees(np.nan_to_num(tr["tilt_rad"]))
    psi, psi_t = np.degrees(tr["psi_rad"]), np.degrees(np.nan_to_num(tr["psi_tilt_rad"]))
    out = ["   k    t_s st  phi   phi_hat  tilt  tilt_hat  std   conf   amp    psi  psi_t"
           "  loss_dB  u"]
    for k in shown:
        r = rows[k]
        ph = r["phi_hat"] + [0.0]
        out.append(f"{k:4d} {tr['t_s'][k]:6.2f} {int(tr['lock_state'][k]):2d} {phi[k]:6.3f} "
                   f"{ph[0]:6.3f} {tilt[k]:6.3f} {ph[1]:6.3f} {max(r['std']):6.3f} "
                   f"{r['conf']:5.2f} {r['amp']:5.3f} {psi[k]:6.3f} {psi_t[k]:6.3f} "
                   f"{tr['pointing_loss_db'][k]:6.1f} "
                   + " ".join(f"{v:.3f}" for v in r["u"])
                   + ("  <- lost" if k in set(lost.tolist()) else ""))
    return "\n".join(out)


def case_parser(doc: str) -> argparse.ArgumentParser:
    """The command line that names development cases of the zoo (``--zoo-seed``, ``--half``
    tune or all, never the 2026 zoo's report half alone, ``--only`` their numbers), described
    by ``doc``'s first paragraph (``benchmarks/first_light_fits.py`` takes it too)."""
    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    parser.add_argument("--zoo-seed", type=int, default=zoo.ZOO_SEED)
    parser.add_argument("--half", choices=("tune", "all"), default="tune")
    parser.add_argument("--only", type=int, nargs="+", required=True)
    parser.add_argument("--stress", dest="stresses", action="append", default=[],
                        metavar="NAME", help="change every case as benchmarks/zoo.py's "
                        f"--stress does ({', '.join(zoo.STRESSES)}); may be repeated")
    return parser


def main() -> None:
    parser = case_parser(__doc__)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--periods", action="store_true",
                        help="print each lost period with its neighbours")
    parser.add_argument("--json", type=Path, help="write every case's result here")
    parser.add_argument("--odds", action="store_true",
                        help="also print the posterior's in-view odds at the scan's point "
                        "against how often it was in view (odds_table)")
    zoo.add_set_option(parser, "the belief's runs")
    args = parser.parse_args()
    sets = zoo.parse_sets(args.sets, "loss_causes.py")
    cases = zoo.development_cases(args.zoo_seed, args.half, args.only,
                                  zoo.parse_stresses(args.stresses, "loss_causes.py"))
    zoo.check_sets(cases, "belief", sets, "loss_causes.py")
    if args.periods:
        for c in cases:
            print(f"case {c['info']['index']} ({c['info']['family']}, {c['info']['motion']})")
            print(period_table(c, sets=sets))
        return
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(classify, cases, [sets] * len(cases)))
    print("case family         motion      axes turb in_view light lit_in_view R_deg "
          + " ".join(f"{c:>6s}" for c in CAUSES) + "  >3std  std_deg err_deg scale_max")
    for r in results:
        print(f"{r['index']:4d} {r['family']:14s} {r['motion']:11s} {2 if r['two_axes'] else 1}"
              f"    {'y' if r['turbulence'] else 'n'}  {r['in_view']:.3f}  "
              f"{r['light_available']:.2f}  {r['in_view_lit'] or 0:.3f}  {r['R_deg']:.2f} "
              + " ".join(f"{r['causes'][c]:6d}" for c in CAUSES)
              + f"  {r['beyond_3_std'] or 0:.2f}  {r['median_std_deg'] or 0:.3f}"
              f"  {r['median_error_deg'] or 0:.3f}  {r['scale_max'] or 0:.1f}")
    if args.odds:
        print(odds_table(results))
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
