"""Period by period, what the belief tracker's gate saw around one zoo case's lost periods.

Runs one turbulent zoo case (``benchmarks/zoo_turbulence.py``'s draw, 60 s) with the belief
tracker and with the gimbal left still, and prints, for each period within ``--before``
periods of one the tracker is out of view while the still gimbal is in: t (s), the
supervisor's drive, the posterior's pointing error phi = G - b and its std (deg, pan), the
turn's SNR (``BeliefTracker.turn_snr()``) and its SNR against the fading's white part alone
(``white_turn_snr()``: a moving transmitter's walk left out), whether the gimbal is held as
a still gimbal (``held_still``: H), the gate's verdict (``supports_move``: True a
move supported, False held, - not asked), the command u sent (deg per period, eq. 6), the
gimbal's rate in force (deg per period), the axis's true error phi (deg, the trace's
``phi_rad``) and the still gimbal's, the scan's offset psi (deg) and the pointing loss (dB)
of both runs. Below the table, every period the tracker commanded a change of rate.

The gate is read by wrapping ``Supervisor.command`` and ``BeliefTracker.supports_move``
(a wrapped method turns the supervisor's compiled period off: ``supervisor.as_defined``;
the numbers are the same). The 2026 zoo's report half is never run (``--half tune``).

``--set SECTION.KEY=VALUE`` (repeatable, the value TOML: ``estimator.hold_still=false``) sets a
key in the belief's run after its estimator table (``benchmarks/zoo.py``'s ``--set``).

    PYTHONPATH=$PWD python benchmarks/gate_table.py --zoo-seed 2030 --half all --case 128
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import zoo  # noqa: E402 - the zoo's in-view level
import zoo_turbulence  # noqa: E402 - the zoo's turbulent cases, the report half refused


def gate_rows(table: dict, sets: dict | None = None) -> tuple[list[dict], dict]:
    """(one row per supervisor command of the belief tracker's run of ``table``, ``sets``'
    dotted keys set after its estimator table (``zoo.apply_sets``), the run's trace): the
    posterior's pan phi and std (deg), turn_snr and white_turn_snr, whether the gimbal is
    held as a still gimbal, the gate's verdict and u."""
    import uwoc_mj
    from uwoc_mj.tracking import supervisor
    from uwoc_mj.tracking.belief import BeliefTracker

    rows: list[dict] = []
    verdict: list = [None]
    command, supports = supervisor.Supervisor.command, BeliefTracker.supports_move

    def asked(self, u, rate_now_deg):
        verdict[0] = supports(self, u, rate_now_deg)
        return verdict[0]

    def commanded(self, tick, rate_now_deg):
        verdict[0] = None
        u = command(self, tick, rate_now_deg)
        t = self.tracker
        rows.append({"drive": tick.drive, "u": float(u[0]), "rate": float(rate_now_deg[0]),
                     "phi_hat": float(t.G[0] - t.mean[0]), "std": math.sqrt(t.var[0]),
                     "snr": float(t.turn_snr()), "white_snr": float(t.white_turn_snr()),
                     "still": bool(t.held_still), "verdict": verdict[0]})
        return u

    table = json.loads(json.dumps(table))
    table["estimator"] = {"kind": "belief"}
    table = zoo.apply_sets(table, sets or {}, "gate_table.py")
    supervisor.Supervisor.command, BeliefTracker.supports_move = commanded, asked
    try:
        trace = uwoc_mj.simulate(table).trace
    finally:
        supervisor.Supervisor.command, BeliefTracker.supports_move = command, supports
    return rows, trace


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--zoo-seed", type=int, default=zoo_turbulence.REPORT_SEED)
    parser.add_argument("--half", choices=("tune", "all"), default="tune")
    parser.add_argument("--case", type=int, required=True, help="the zoo case's index")
    parser.add_argument("--before", type=int, default=6, help="periods shown before a loss")
    zoo.add_set_option(parser, "the belief's run")
    args = parser.parse_args()
    sets = zoo.parse_sets(args.sets, "gate_table.py")
    cases = zoo_turbulence.chosen_cases(args.zoo_seed, args.half, {args.case})
    if not cases:
        raise SystemExit(f"zoo seed {args.zoo_seed} ({args.half}): no turbulent case "
                         f"{args.case}")
    import uwoc_mj
    from uwoc_mj.scenario import STILL_GIMBAL

    table = cases[0]["table"]
    rows, tr = gate_rows(table, sets)
    still = uwoc_mj.simulate(json.loads(json.dumps(table)), overrides=STILL_GIMBAL).trace
    loss, still_loss = tr["pointing_loss_db"], still["pointing_loss_db"]
    phi, still_phi = np.degrees(tr["phi_rad"]), np.degrees(still["phi_rad"])
    psi = np.degrees(tr["psi_rad"])
    lost = np.flatnonzero((loss >= zoo.IN_VIEW_LOSS_DB) & (still_loss < zoo.IN_VIEW_LOSS_DB))
    shown = sorted({j for k in lost for j in range(max(k - args.before, 0),
                                                    min(k + 3, len(rows)))})
    seen, still_seen = loss < zoo.IN_VIEW_LOSS_DB, still_loss < zoo.IN_VIEW_LOSS_DB
    print(f"zoo seed {args.zoo_seed} case {args.case}: in view {seen.mean():.3f}, still "
          f"{still_seen.mean():.3f}; lost periods {lost.tolist()}")
    print("   k    t_s  drive    phi_hat   std  turn_snr white   H gate      u    rate  phi"
          "  still_phi    psi  loss_dB still_dB")
    for k in shown:
        r = rows[k]
        gate = "-" if r["verdict"] is None else str(r["verdict"])
        print(f"{k:4d} {tr['t_s'][k]:6.2f}  {r['drive']:7s} {r['phi_hat']:7.2f} {r['std']:5.2f}"
              f"  {r['snr']:6.3f} {min(r['white_snr'], 999.0):6.3f}  {'H' if r['still'] else '-'}"
              f" {gate:5s} {r['u']:7.2f} {r['rate']:6.2f} {phi[k]:6.2f}"
              f" {still_phi[k]:7.2f} {psi[k]:7.2f} {loss[k]:7.2f} {still_loss[k]:7.2f}")
    print("periods with a change of rate commanded (u + rate not zero):")
    for k, r in enumerate(rows):
        if r["u"] + r["rate"] != 0.0:
            print(f"  k {k} t {tr['t_s'][k]:.2f} s u {r['u']:.2f} lock_state "
                  f"{tr['lock_state'][k]:.0f} phi {phi[k]:.2f} still {still_phi[k]:.2f} "
                  f"phi_hat {r['phi_hat']:.2f} +- {r['std']:.2f} turn_snr {r['snr']:.3f} "
                  f"gate {r['verdict']}")


if __name__ == "__main__":
    main()
