"""``uwoc-mj paper``: paper.json, report.md and Figs. 4-9 for both readings of the angle unit.

The report puts our numbers beside the paper's and lists every assumption
(``experiments.ASSUMPTIONS``); the figures are redrawn from our runs (``figures.py``).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, replace
from pathlib import Path

from uwoc_mj.paper import figures
from uwoc_mj.paper.experiments import (
    ASSUMPTIONS,
    PAPER_K_LQR,
    PAPER_TABLE2,
    PaperSetup,
    table2,
)
from uwoc_mj.tracking.control import DEFAULT_GAINS, lqr_gain


def reproduce(out_dir: Path, seeds: int = 20, progress=print) -> dict:
    """Write paper.json, report.md and the figures for both angle readings into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    k_lqr = lqr_gain(DEFAULT_GAINS["lqr"]["q_diag"], DEFAULT_GAINS["lqr"]["r"])
    result: dict = {"k_lqr": list(k_lqr), "paper": {"k_lqr": list(PAPER_K_LQR),
                                                    "table2": PAPER_TABLE2}}
    readings = {}
    for unit in ("deg", "rad"):
        setup = PaperSetup(angle_unit=unit)
        progress(f"[paper] angle reading '{unit}': Table 2 over {seeds} seeds")
        consistent = (setup.r_sys, setup.r_sys)
        readings[unit] = {
            "setup": asdict(setup),
            "table2": table2(setup, seeds),
            "table2_r_ekf_consistent": table2(setup, seeds, r_ekf_diag=consistent),
            "run_length_sensitivity": {
                str(n): {k: table2(replace(setup, n_steps=n), seeds)[k]
                         for k in ("lqr", "p", "improvement_pct")}
                for n in (50, 100, 200, 400)
            },
        }
        fig_dir = out_dir if unit == "deg" else out_dir / "radian_reading"
        progress(f"[paper] angle reading '{unit}': figures 4-9 -> {fig_dir}")
        figures.draw_all(setup, fig_dir)
    result["table2"] = readings["deg"]["table2"]
    result["readings"] = readings
    result["assumptions"] = ASSUMPTIONS
    _write_whole(out_dir / "paper.json", json.dumps(result, indent=2) + "\n")
    _write_whole(out_dir / "report.md", report_markdown(result))
    return result


def _write_whole(path: Path, text: str) -> None:
    """``text`` to ``path`` under a .partial name, renamed once written: a stop or an error
    while it is written leaves no half-written file."""
    partial = path.with_name(path.name + ".partial")
    try:
        partial.write_text(text, encoding="utf-8")
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)


def _row(name: str, t: dict) -> str:
    return (f"| {name} | {t['lqr']['x2_rmse']:.4f} | {t['lqr']['x3_rmse']:.4f} | "
            f"{t['p']['x2_rmse']:.4f} | {t['p']['x3_rmse']:.4f} | "
            f"{t['improvement_pct']['x2']:.2f} % | {t['improvement_pct']['x3']:.2f} % |")


def report_markdown(result: dict) -> str:
    """report.md: our numbers beside the paper's, and every assumption."""
    deg, rad = result["readings"]["deg"], result["readings"]["rad"]
    seeds = deg["table2"]["seeds"]
    header = ("| setting | LQR x̂2 | LQR x̂3 | P x̂2 | P x̂3 | improvement x̂2 | "
              "improvement x̂3 |\n|---|---|---|---|---|---|---|")
    k = result["k_lqr"]
    lines = [
        "# The paper's Section 4, reproduced in its abstract model",
        "",
        "Alalwan et al., *EKF based LQR control for optical wireless communication alignment*, "
        "IEEE Photonics Journal 12(6), 2020. Made by `uwoc-mj paper`; every number below comes "
        "from this run.",
        "",
        "## K_LQR (eqs. 23-24, Q = diag(30, 1), R = 1000)",
        "",
        f"Ours: [{k[0]:.4f}, {k[1]:.4f}]; Table 1: [{PAPER_K_LQR[0]}, {PAPER_K_LQR[1]}].",
        "",
        f"## Table 2: RMSE of the estimated states against 0, mean over {seeds} seeds",
        "",
        header,
        "| paper (Table 2) | 0.7886 | 0.2416 | 0.9313 | 0.2628 | 18.09 % | 8.77 % |",
        _row("ours, angles in degrees (as stated)", deg["table2"]),
        _row("ours, the same numbers read as radians", rad["table2"]),
        "",
        "Spread over seeds (mean ± std of the per-seed improvement): "
        + "; ".join(
            f"{unit}: x̂2 {r['table2']['spread']['improvement_x2_pct']['mean']:.1f} ± "
            f"{r['table2']['spread']['improvement_x2_pct']['std']:.1f} %, x̂3 "
            f"{r['table2']['spread']['improvement_x3_pct']['mean']:.1f} ± "
            f"{r['table2']['spread']['improvement_x3_pct']['std']:.1f} %"
            for unit, r in (("degrees", deg), ("radians", rad))
        ),
        "",
        "True-state RMSE and the filter's own error (RMSE of x̂2 − x2):",
        "",
        "| reading | controller | x2 true | x3 true | x̂2 − x2 | mean NIS (2 if consistent) "
        "| runs lost |",
        "|---|---|---|---|---|---|---|",
    ]
    for unit, r in (("degrees", deg), ("radians", rad)):
        for kind in ("lqr", "p"):
            t = r["table2"][kind]
            lines.append(f"| {unit} | {kind} | {t['x2_true_rmse']:.4f} | {t['x3_true_rmse']:.4f}"
                         f" | {t['x2_estimation_rmse']:.4f} | {t['mean_nis']:.3f} | "
                         f"{t['runs_lost']} of {seeds} |")
    best_n, best = min(
        rad["run_length_sensitivity"].items(),
        key=lambda item: abs(item[1]["lqr"]["x2_rmse"] - PAPER_TABLE2["lqr"]["x2_rmse"]),
    )
    lines += [
        "",
        "A run is *lost* when its final estimate is more than one radian from the truth "
        "(in the radian reading these are cycle slips: cos cannot tell x2 from x2 ± 2π).",
        "",
        "",
        "With angles in degrees the scan (±10°) changes cos(x2 + ψ) by at most 1.5 %, about "
        "0.075 V on 5 V, while Table 1's process noise moves x1 by 0.05 V per step: the filter "
        "cannot separate x2 from x1, its x̂2 is far from x2, and the loop, acting on x̂2, lets "
        "the true misalignment run away. Read as radians the scan swings the cosine fully, the "
        "filter tracks x2 and the loop regulates it. The radian reading is the one whose "
        "numbers are close to the paper's, which suggests the published simulation took "
        "cosines of the degree values as radians. We did not tune anything to the paper's "
        "numbers; all settings are Table 1's and the choices below. Of the run lengths we "
        f"tried, {best_n} steps comes closest in the radian reading: LQR "
        f"{best['lqr']['x2_rmse']:.4f} / {best['lqr']['x3_rmse']:.4f}, P "
        f"{best['p']['x2_rmse']:.4f} / {best['p']['x3_rmse']:.4f} (paper 0.7886 / 0.2416, "
        "0.9313 / 0.2628); we keep 200 steps as chosen beforehand.",
        "",
        "## R_EKF = I (Table 1) against the consistent R_EKF = R_sys I",
        "",
        "Table 1 sets R_EKF = I while the sensor's noise variance is R_sys = 0.001: the filter "
        "believes its measurements 1000 times noisier than they are, so it leans on the "
        "model. A consistent filter has a mean normalised innovation squared (NIS) equal to "
        "the measurement dimension, 2 (below 2: the filter overstates its uncertainty; above "
        "2: it is overconfident or has lost track).",
        "",
        header,
        _row("degrees, R_EKF = I", deg["table2"]),
        _row("degrees, R_EKF = R_sys I", deg["table2_r_ekf_consistent"]),
        _row("radians, R_EKF = I", rad["table2"]),
        _row("radians, R_EKF = R_sys I", rad["table2_r_ekf_consistent"]),
        "",
        "| reading | R_EKF | controller | x̂2 − x2 RMSE | mean NIS |",
        "|---|---|---|---|---|",
    ]
    for unit, r in (("degrees", deg), ("radians", rad)):
        for label, t in (("I", r["table2"]), ("R_sys I", r["table2_r_ekf_consistent"])):
            for kind in ("lqr", "p"):
                lines.append(f"| {unit} | {label} | {kind} | {t[kind]['x2_estimation_rmse']:.4f}"
                             f" | {t[kind]['mean_nis']:.3f} |")
    lines += [
        "",
        "## Run length",
        "",
        "Table 2's RMSE includes the transient from x̂0, so it shrinks as the run grows:",
        "",
        header,
    ]
    for unit, r in (("degrees", deg), ("radians", rad)):
        for n, t in r["run_length_sensitivity"].items():
            lines.append(_row(f"{unit}, {n} steps", t))
    lines += [
        "",
        "## Figures",
        "",
        "`fig4.png` … `fig9.png` redraw the paper's figures from our runs (seed 0) with angles "
        "in degrees; `radian_reading/` holds the same figures for the radian reading.",
        "",
        "| figure | what |",
        "|---|---|",
        "| fig4 | closed-loop x1, x2, x3, true and estimated, LQR vs P |",
        "| fig5 | LQR with process-noise variances 0.00025, 0.0005, 0.001 |",
        "| fig6 | PI |",
        "| fig7 | PID |",
        "| fig8 | PID with a larger integral gain (overshoot) |",
        "| fig9 | phase portrait x3 against x2 for LQR, PID and P, true and estimated |",
        "",
        "## Assumptions",
        "",
    ]
    lines += [f"- **{key}**: {text}" for key, text in ASSUMPTIONS.items()]
    return "\n".join(lines) + "\n"

