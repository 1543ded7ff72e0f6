"""Figs. 4-9 of the paper, redrawn from our runs of the abstract model (seed 0)."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from uwoc_mj.paper.experiments import FIG5_VARIANCES, PaperSetup, run_one  # noqa: E402
from uwoc_mj.tracking.abstract import PaperRun  # noqa: E402
from uwoc_mj.tracking.control import DEFAULT_GAINS, PID_OVERSHOOT_GAINS  # noqa: E402

COLORS = {"lqr": "tab:blue", "p": "tab:orange", "pi": "tab:green", "pid": "tab:red"}


def _labels(setup: PaperSetup) -> tuple[str, str, str]:
    unit = "deg" if setup.angle_unit == "deg" else "rad"
    return ("x1 (V)", f"x2 = φ ({unit})", f"x3 = Δφ per step ({unit})")


def _time(setup: PaperSetup) -> np.ndarray:
    return np.arange(setup.n_steps) * setup.period_s


def _states(axes, t, run: PaperRun, label: str, color: str, rows=(0, 1, 2)) -> None:
    for ax, i in zip(axes, rows, strict=True):
        ax.plot(t, run.x[:, i], color=color, lw=1.4, label=f"{label} true")
        ax.plot(t, run.x_hat[:, i], color=color, lw=1.0, ls="--", label=f"{label} estimated")


def _finish(fig, axes, setup: PaperSetup, rows, title: str, path: Path) -> None:
    labels = _labels(setup)
    for ax, i in zip(axes, rows, strict=True):
        ax.set_ylabel(labels[i])
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel(f"time (s), one step = {setup.period_s} s")
    axes[0].legend(fontsize=7, ncol=2, loc="upper right")
    fig.suptitle(f"{title} (angles read as {setup.angle_unit})", fontsize=10)
    fig.tight_layout()
    _save(fig, path)


def _save(fig, path: Path) -> None:
    """``fig`` to ``path``: drawn under a .partial name and renamed, so a stop or an error
    while it is drawn leaves no half-written PNG; the figure is closed."""
    partial = path.with_name(f"{path.stem}.partial{path.suffix}")
    try:
        fig.savefig(partial, dpi=110)
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)
        plt.close(fig)


def _state_figure(setup, runs: dict[str, tuple[PaperRun, str]], rows, title, path) -> None:
    fig, axes = plt.subplots(len(rows), 1, figsize=(7, 2.2 * len(rows) + 0.6), sharex=True)
    axes = np.atleast_1d(axes)
    t = _time(setup)
    for label, (run, color) in runs.items():
        _states(axes, t, run, label, color, rows)
    _finish(fig, axes, setup, rows, title, path)


def draw_all(setup: PaperSetup, out_dir: Path, seed: int = 0) -> list[Path]:
    """Write fig4.png ... fig9.png into ``out_dir``; return their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = {kind: run_one(setup, kind, seed) for kind in ("lqr", "p", "pi", "pid")}
    overshoot = run_one(setup, "pid", seed, gains=PID_OVERSHOOT_GAINS)
    paths = [out_dir / f"fig{n}.png" for n in range(4, 10)]
    _state_figure(setup, {"LQR": (runs["lqr"], COLORS["lqr"]), "P": (runs["p"], COLORS["p"])},
                  (0, 1, 2), "Fig. 4: closed-loop states, EKF-LQR vs EKF-P", paths[0])
    sens = {f"σ² = {v}": (run_one(replace(setup, q_sys_diag=(v, v, v)), "lqr", seed), c)
            for v, c in zip(FIG5_VARIANCES, ("tab:blue", "tab:purple", "tab:brown"), strict=True)}
    _state_figure(setup, sens, (0, 1, 2),
                  "Fig. 5: EKF-LQR with process-noise variance σ²", paths[1])
    _state_figure(setup, {f"PI {DEFAULT_GAINS['pi']}": (runs["pi"], COLORS["pi"])}, (1, 2),
                  "Fig. 6: EKF-PI", paths[2])
    _state_figure(setup, {f"PID {DEFAULT_GAINS['pid']}": (runs["pid"], COLORS["pid"])}, (1, 2),
                  "Fig. 7: EKF-PID", paths[3])
    _state_figure(setup, {f"PID {PID_OVERSHOOT_GAINS}": (overshoot, "tab:pink")}, (1, 2),
                  "Fig. 8: EKF-PID with a larger integral gain (overshoot)", paths[4])
    _phase_portrait(setup, {k.upper(): runs[k] for k in ("lqr", "pid", "p")}, paths[5])
    return paths


def _phase_portrait(setup: PaperSetup, runs: dict[str, PaperRun], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 5))
    for label, run in runs.items():
        color = COLORS[label.lower()]
        ax.plot(run.x[:, 1], run.x[:, 2], color=color, lw=1.3, label=f"{label} true")
        ax.plot(run.x_hat[:, 1], run.x_hat[:, 2], color=color, lw=0.9, ls="--",
                label=f"{label} estimated")
        ax.plot(run.x[0, 1], run.x[0, 2], "o", color=color, ms=4)
    labels = _labels(setup)
    ax.set_xlabel(labels[1])
    ax.set_ylabel(labels[2])
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"Fig. 9: phase portrait (angles read as {setup.angle_unit}); dots: start",
                 fontsize=10)
    fig.tight_layout()
    _save(fig, path)
