"""Why a tracker loses, on a link nobody tuned on, what the gimbal left still keeps: a
scenario file run with its tracker and with ``run --still`` (``scenario.STILL_GIMBAL``), same
seed, and every period compared.

For each run: pointed (pointing loss < ``zoo.IN_VIEW_LOSS_DB``: the detector turned where
the light would be, whatever the transmitter's beam does; the comparison's ``view``), in view
(the trace's ``in_view``: the beam on the receiver too, the run summary's), data link up, the
lock states' shares, the gimbal's axis off the transmitter (phi, tilt) and the detector's
(axis plus the scan's offset psi, the trace's ``off_axis_rad``), the pointing loss. Then the
periods the still gimbal has (pointed, or its data link up) and the tracker lost, counted by
the tracker's lock state there and classed: ``axis`` where the tracker's gimbal axis is
farther off than the still one's by more than 0.5 deg, else ``probe`` (the scan's offset
spent it); with the still run's own margin there (the received power over the least power
at which the still run's link is up, dB) and the power the tracker lost against the still
run (dB; ``dark``: none received). A belief tracker's run is recorded per period
(``Supervisor.command`` wrapped, as ``benchmarks/loss_causes.py`` does: the numbers are the
same): the circle's radius, the in-view radius R, the margin angle
(``BeliefTracker.margin_deg``, inf where ``link_margin_db`` is not known or not positive),
the link margin it was told, the confidence, the widest posterior std, ``turn_snr()`` and
whether it was held as a still gimbal. ``--periods N`` prints the first N lost periods.

    PYTHONPATH=$PWD python benchmarks/unseen_vs_still.py FILE.toml --seed 0 [--estimator belief]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import zoo  # noqa: E402 - the zoo's in-view level

AXIS_WORSE_DEG = 0.5


def recorded(path: str, seed: int, overrides: dict) -> tuple[dict, dict]:
    """(the run's trace, {supervisor's order of first command: its belief rows}): the belief
    tracker's state after each command, one list per end (a duplex link has two)."""
    import uwoc_mj
    from uwoc_mj.tracking import supervisor
    from uwoc_mj.tracking.belief import BeliefTracker

    ends: dict[int, list] = {}
    order: dict[int, int] = {}
    command = supervisor.Supervisor.command

    def commanded(self, tick, rate_now_deg):
        u = command(self, tick, rate_now_deg)
        t = self.tracker
        if isinstance(t, BeliefTracker):
            end = order.setdefault(id(self), len(order))
            ends.setdefault(end, []).append({
                "amp": float(t.amplitude_deg), "R": float(t.in_view_deg),
                "M": float(t.margin_deg), "margin_db": t.link_margin_db,
                "conf": float(t.confidence), "std": max(math.sqrt(v) for v in t.var),
                "turn_snr": float(t.turn_snr()), "held_still": bool(t.held_still)})
        return u

    supervisor.Supervisor.command = commanded
    try:
        result = uwoc_mj.simulate(path, seed=seed, overrides=overrides or None)
    finally:
        supervisor.Supervisor.command = command
    return {k: np.asarray(v) for k, v in result.trace.items()}, ends


def axis_deg(tr: dict, prefix: str = "") -> np.ndarray:
    """The gimbal's own axis off the transmitter (deg), pan and tilt together."""
    tilt = tr.get(prefix + "tilt_rad")
    tilt = np.zeros_like(tr[prefix + "phi_rad"]) if tilt is None else np.nan_to_num(tilt)
    return np.degrees(np.hypot(tr[prefix + "phi_rad"], tilt))


def summary(tr: dict, prefix: str = "") -> dict:
    seen = tr[prefix + "pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    psi_t = tr.get(prefix + "psi_tilt_rad")
    psi = np.degrees(np.hypot(tr[prefix + "psi_rad"],
                              0.0 if psi_t is None else np.nan_to_num(psi_t)))
    states = tr[prefix + "lock_state"].astype(int)
    return {"in_view": float(seen.mean()),
            "beam_in_view": float(np.mean(tr[prefix + "in_view"] > 0)),
            "up": float(np.mean(tr[prefix + "link_up"] > 0)),
            "axis_deg": float(np.mean(axis_deg(tr, prefix))), "psi_deg": float(np.mean(psi)),
            "detector_deg": float(np.degrees(np.mean(tr[prefix + "off_axis_rad"]))),
            "loss_db": float(np.mean(tr[prefix + "pointing_loss_db"])),
            "states": {int(s): round(float(np.mean(states == s)), 3)
                       for s in np.unique(states)}}


def compare(trk: dict, still: dict, prefix: str = "") -> dict:
    """The periods the still run has and the tracker lost, by cause, with the still run's
    margin and the power the tracker lost there (dB)."""
    p_trk, p_still = trk[prefix + "received_power_w"], still[prefix + "received_power_w"]
    up_s, up_t = still[prefix + "link_up"] > 0, trk[prefix + "link_up"] > 0
    seen_s = still[prefix + "pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    seen_t = trk[prefix + "pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    worse_axis = axis_deg(trk, prefix) > axis_deg(still, prefix) + AXIS_WORSE_DEG
    states = trk[prefix + "lock_state"].astype(int)
    out = {}
    for name, have_s, have_t in (("view", seen_s, seen_t), ("up", up_s, up_t)):
        lost = np.flatnonzero(have_s & ~have_t)
        out[name] = {"lost": int(lost.size), "gained": int(np.sum(~have_s & have_t)),
                     "axis": int(np.sum(worse_axis[lost])),
                     "probe": int(np.sum(~worse_axis[lost])), "periods": lost,
                     "states": {int(v): int(np.sum(states[lost] == v))
                                for v in np.unique(states[lost])}}
    if up_s.any():
        floor = float(np.min(p_still[up_s]))
        lost = out["up"]["periods"]
        with np.errstate(divide="ignore"):
            margin = 10.0 * np.log10(p_still / floor)
            spent = 10.0 * np.log10(p_still / np.maximum(p_trk, 1e-300))
        out["up"]["still_margin_db"] = margin[lost]
        out["up"]["dark"] = int(np.sum(p_trk[lost] <= 0.0))
        out["up"]["spent_db"] = spent[lost][p_trk[lost] > 0.0]
        near = up_s & (margin < np.median(spent[up_s & (spent > 0)]) if np.any(
            up_s & (spent > 0)) else up_s)
        out["up"]["still_up_within_spent"] = int(np.sum(near))
        out["up"]["spent_median_db"] = float(np.median(spent[up_s])) if up_s.any() else None
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration-s", type=float)
    parser.add_argument("--estimator", help="override estimator.kind for the tracker's run")
    zoo.add_set_option(parser, "the tracker's run", after="--estimator")
    parser.add_argument("--periods", type=int, default=0)
    args = parser.parse_args()
    from uwoc_mj import scenario as sc
    over: dict = {}
    if args.duration_s:
        over["duration_s"] = args.duration_s
    if args.estimator:
        over["estimator.kind"] = args.estimator
    over |= zoo.parse_sets(args.sets, "unseen_vs_still.py")
    zoo.check_overrides(args.scenario, over, "unseen_vs_still.py")
    trk, ends = recorded(args.scenario, args.seed, over)
    still_over = {k: v for k, v in over.items() if k == "duration_s"} | sc.STILL_GIMBAL
    still, _ = recorded(args.scenario, args.seed, still_over)
    prefixes = [""] + (["uplink_"] if "uplink_link_up" in trk
                       and np.isfinite(trk["uplink_lock_state"]).all() else [])
    for prefix in prefixes:
        print(f"== {prefix or 'downlink '}(seed {args.seed})")
        for name, tr in (("tracker", trk), ("still", still)):
            s = summary(tr, prefix)
            print(f"  {name:8s} pointed {s['in_view']:.3f} in view {s['beam_in_view']:.3f} "
                  f"up {s['up']:.3f} axis "
                  f"{s['axis_deg']:.2f} deg, scan offset {s['psi_deg']:.2f}, detector "
                  f"{s['detector_deg']:.2f}, loss {s['loss_db']:.3f} dB, states {s['states']}")
        c = compare(trk, still, prefix)
        for name in ("view", "up"):
            v = c[name]
            extra = ""
            if name == "up" and "still_margin_db" in v and v["lost"]:
                spent = (f"{np.median(v['spent_db']):.3f} dB below still there"
                         if v["spent_db"].size else "")
                extra = (f"; still's margin there median {np.median(v['still_margin_db']):.3f}"
                         f" dB (max {np.max(v['still_margin_db']):.3f}), the tracker dark in "
                         f"{v['dark']}, else {spent}; still's up periods: the tracker "
                         f"{v['spent_median_db']:.3f} dB below (median), "
                         f"{v['still_up_within_spent']} of them within that of the floor")
            print(f"  {name}: still has, tracker lost {v['lost']} (axis {v['axis']}, probe "
                  f"{v['probe']}; the tracker's lock states there {v['states']}), tracker "
                  f"has, still "
                  f"lost {v['gained']}{extra}")
    for end, rows in sorted(ends.items()):
        amp = np.array([r["amp"] for r in rows])
        print(f"  belief end {end}: circle radius mean {amp.mean():.2f} deg (max {amp.max():.2f}),"
              f" R {rows[-1]['R']:.2f}, margin angle {rows[-1]['M']:.2f} deg for "
              f"link_margin_db {rows[-1]['margin_db']}, conf mean "
              f"{np.mean([r['conf'] for r in rows]):.3f}, std median "
              f"{np.median([r['std'] for r in rows]):.2f} deg, turn_snr median "
              f"{np.median([r['turn_snr'] for r in rows]):.2f}, held still "
              f"{np.mean([r['held_still'] for r in rows]):.3f}")
    if args.periods:
        lost = compare(trk, still)["up"]["periods"][:args.periods]
        rows = ends.get(0, [])
        print("   k    t_s st axis_t axis_s  psi   loss_t loss_s  ber_t    ber_s    amp   conf")
        for k in lost:
            r = rows[k] if k < len(rows) else {"amp": math.nan, "conf": math.nan}
            print(f"{k:4d} {trk['t_s'][k]:6.2f} {int(trk['lock_state'][k]):2d} "
                  f"{axis_deg(trk)[k]:6.2f} {axis_deg(still)[k]:6.2f} "
                  f"{np.degrees(trk['off_axis_rad'][k]):6.2f} "
                  f"{trk['pointing_loss_db'][k]:6.3f} {still['pointing_loss_db'][k]:6.3f} "
                  f"{trk['ber'][k]:.2e} {still['ber'][k]:.2e} {r['amp']:5.2f} {r['conf']:5.2f}")


if __name__ == "__main__":
    main()
