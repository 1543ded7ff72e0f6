"""Each first-light fit of a zoo case's belief run: the still fit, the moving one, which was
taken, against the truth.

Runs zoo cases (``benchmarks/zoo.py``'s draw, 60 s) with the belief tracker, recording each
first-light fit the supervisor finishes (wrapping ``Supervisor._finish_fit``, which the
supervisor's compiled period never calls: the run is the same) and prints per fit: the
period and time, the samples lit, the truth at the last sample (the axis's pointing error
per axis, deg, and the bearing's rate, deg per period: the gimbal is held through a fit, so
omega = -(the error's change over the last period)), the still fit
(``supervisor.fit_first_light``: phi and its score), the moving fit
(``supervisor.fit_moving_light``, where the tracker asks for it and more than
``MOVING_FIT_LIT`` of the turn's samples are lit: phi, the rate, its score), and which one
the tracker started from ("moving" where the still fit's score exceeds the moving one's by more than
``MOVING_FIT_P``'s chi-square quantile and ``MOVING_FIT_F_P``'s F test, and its rate is
fast, ``MOVING_FIT_MIN_FOVS``;
"refit" where the turn was taken again, "recentre" where a glimpse turned the gimbal
towards it for another, "none" where nothing was seen). The 2026
zoo's report half is never run (``--half tune``, or another ``--zoo-seed``).

    PYTHONPATH=$PWD python benchmarks/first_light_fits.py --zoo-seed 2032 --half all --only 61
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import loss_causes  # noqa: E402 - its command line of development cases
import zoo  # noqa: E402 - the zoo's draw and its in-view level


def recorded_fits(table: dict) -> tuple[list[dict], object]:
    """(one row per first-light fit the supervisor finished in the belief run of ``table``,
    the run's trace)."""
    import uwoc_mj
    from uwoc_mj.tracking import supervisor as sv

    rows: list[dict] = []
    tick, finish = sv.Supervisor.tick, sv.Supervisor._finish_fit
    periods = [0]

    def counted(self, *args, **kwargs):
        periods[0] += 1
        return tick(self, *args, **kwargs)

    def finished(self):
        samples = list(self._samples)
        lit = sum(s.v_d > 0.0 for s in samples)
        args = (samples, self.table, self.n_axes, self.half_fov)
        still = (sv.fit_first_light(*args, self.qpd_table, resolution_deg=self.fit_resolution)
                 if lit else None)
        moving = None
        if still is not None and self._fit_rate > 0.0 and lit > sv.MOVING_FIT_LIT * len(samples):
            moving = sv.fit_moving_light(*args, self._fit_rate * self.half_fov,
                                         sv.MOVING_FIT_STEP_FOVS * self.half_fov,
                                         self.qpd_table, resolution_deg=self.fit_resolution)
        refits = self.refits
        started = finish(self)
        taken = ("refit" if self.refits > refits else "moving" if started and moving is not None
                 and self._moving_fit_taken(still, moving, samples)
                 else "still" if started else "recentre" if self.state == sv.FIT else "none")
        rows.append({"k": periods[0] - 1, "lit": lit, "samples": len(samples),
                     "still": still, "moving": moving, "taken": taken})
        return started

    table = json.loads(json.dumps(table))
    table["estimator"] = {"kind": "belief"}
    sv.Supervisor.tick, sv.Supervisor._finish_fit = counted, finished
    try:
        result = uwoc_mj.simulate(table)
    finally:
        sv.Supervisor.tick, sv.Supervisor._finish_fit = tick, finish
    return rows, result.trace


def fit_table(case: dict) -> str:
    rows, tr = recorded_fits(case["table"])
    phi = np.degrees(tr["phi_rad"])
    tilt = np.degrees(np.nan_to_num(tr["tilt_rad"]))
    seen = tr["pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    two = case["table"]["receiver"]["axes"] == ["pan", "tilt"]
    info = case["info"]
    out = [f"case {info['index']} ({info['family']}, {info['motion']}, "
           f"{'two axes' if two else 'one axis'}, half field of view "
           f"{info['half_fov_deg']:.3f} deg): in view {seen.mean():.3f}",
           "   k    t_s lit  truth phi (deg)  omega (deg/period) | still phi   score |"
           " moving phi  omega   score | taken"]

    def pair(v) -> str:
        return f"{v[0]:6.2f} {v[1]:6.2f}" if two else f"{v[0]:6.2f}       "

    for r in rows:
        k = r["k"]
        truth = (phi[k], tilt[k])
        omega = (phi[k - 1] - phi[k], tilt[k - 1] - tilt[k]) if k else (0.0, 0.0)
        s, m = r["still"], r["moving"]
        line = (f"{k:4d} {tr['t_s'][k]:6.2f} {r['lit']}/{r['samples']} {pair(truth)} "
                f"{pair(omega)} | ")
        line += f"{pair(s.phi_deg)} {s.score:7.1f} | " if s else " " * 23 + "| "
        line += (f"{pair(m.phi_deg)} {pair(m.rate_deg)} {m.score:7.1f} | " if m
                 else " " * 43 + "| ")
        out.append(line + r["taken"])
    return "\n".join(out)


def main() -> None:
    args = loss_causes.case_parser(__doc__).parse_args()
    for case in zoo.development_cases(args.zoo_seed, args.half, args.only,
                                      zoo.parse_stresses(args.stresses, "first_light_fits.py")):
        print(fit_table(case))


if __name__ == "__main__":
    main()
