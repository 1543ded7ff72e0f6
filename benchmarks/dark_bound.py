"""What a receiver could do while the light is not there: the in view of idealised receivers
that know the truth while lit, on zoo cases whose light is not available (docs/history/zoo.md, "What
a receiver can do in the dark").

Each case is run with the belief tracker (its own in view is printed beside); from its trace's
truth (the transmitter's LED and the receiver's positions, ``zoo.light_at_receiver``'s lit
periods) three idealised receivers are scored by the zoo's in view (the receiver's axis
within the in-view radius of the LED: pointing loss < 10 dB, :func:`view_radius_deg`):

- ``hold``: pointed at the truth while lit, held at the last lit bearing in the dark;
- ``coast``: in the dark pointed at the mean of the walk's prediction (the same model) from
  the last lit state (the truth's position and last two velocities there), not told it is
  dark;
- ``bayes``: in the dark, the posterior of the walk's model (per world axis an AR(2)
  velocity fitted to the truth's own velocity over the run, :func:`fit_walk`: the drift's OU
  force through the hull's dynamics, the model known as a tracker that learnt it would)
  from the last lit state, conditioned at every dark period on being dark (a particle
  filter: each particle's LED position predicts its light by the beam's pattern, the path
  e^(-cd)/d^2 and the margin the truth had at the last lit period; a particle that would be
  lit is dropped), pointed where the posterior puts the most mass within the in-view radius.

``bayes`` bounds what a receiver-side tracker that learns the walk could do in the dark;
``hold`` is about what the supervisor's coast does (docs/zoo.md, rw16). Neither is a bound run
by run: bayes maximises the expected in view under the model, not every draw's. Before the
first lit period every receiver is given the truth at the start. The 2026 zoo's report half is never
run (``--half tune``, or another ``--zoo-seed``).

    PYTHONPATH=$PWD python benchmarks/dark_bound.py --zoo-seed 2026 --half tune --only 6 70
"""

from __future__ import annotations

import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import zoo  # noqa: E402 - the zoo's draw, its in-view level and light

#: Particles of the dark posterior and candidate pointings scored per period.
N_PARTICLES = 2000
N_CANDIDATES = 200
POLICIES = ("hold", "coast", "bayes")


def view_radius_deg(optics, loss_db: float = zoo.IN_VIEW_LOSS_DB) -> float:
    """The largest off-axis angle (deg) whose pointing loss 10 log10(rho(0) / rho(a)) is under
    ``loss_db`` (bisection on the optics' own response; rho falls monotonically off axis)."""
    peak = optics.respond(0.0, 0.0, 1.0).fraction

    def inside(a_deg: float) -> bool:
        a = math.radians(a_deg)
        rho = optics.respond(0.0, math.sin(a), math.cos(a)).fraction
        return rho > 0.0 and 10.0 * math.log10(peak / rho) < loss_db

    lo, hi = 0.0, 89.9
    if inside(hi):
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if inside(mid) else (lo, mid)
    return lo


def directions(rel: np.ndarray) -> np.ndarray:
    """Unit vectors of the rows of ``rel`` (..., 3)."""
    return rel / np.linalg.norm(rel, axis=-1, keepdims=True)


def off_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The angle (deg) between unit vectors a and b (broadcast over leading axes)."""
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def ar_step(rng, pos, vel, prev, ar, noise, period_s):
    """One period of the walk per world axis: the velocity an AR(2) process, v' = a1 v +
    a2 v_prev + noise xi (an OU velocity: a2 = 0), the position moved by the mean of the
    period's two velocities. Rows are particles, columns the axes; returns (pos, v', v)."""
    new = ar[:, 0] * vel + ar[:, 1] * prev + noise * rng.standard_normal(vel.shape)
    return pos + 0.5 * (vel + new) * period_s, new, vel


def ou_walk(tau_s: float, sigma, period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(ar, noise) of :func:`ar_step` for an OU velocity of correlation time ``tau_s`` and
    stationary std ``sigma`` (3,) per axis."""
    a = math.exp(-period_s / tau_s)
    sigma = np.asarray(sigma, float)
    return (np.stack([np.full(3, a), np.zeros(3)], axis=1),
            sigma * math.sqrt(max(1.0 - a * a, 0.0)))


def fit_walk(velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ar, noise) of :func:`ar_step` fitted per axis to a velocity series (n, 3) by least
    squares, v_k+1 = a1 v_k + a2 v_k-1 + e (the walk's model as the truth shows it: the
    drift's OU force through the hull's own dynamics); an axis that does not move keeps
    its velocity (a1 = 1) without noise."""
    ar, noise = np.zeros((3, 2)), np.zeros(3)
    for axis in range(3):
        v = velocity[:, axis]
        if v.size < 4 or not np.any(v):
            ar[axis] = (1.0, 0.0)
            continue
        design = np.stack([v[1:-1], v[:-2]], axis=1)
        coef, *_ = np.linalg.lstsq(design, v[2:], rcond=None)
        ar[axis] = coef
        noise[axis] = float(np.std(v[2:] - design @ coef))
    return ar, noise


def bound(t_s, led, rx, lit, margin, log_light, view_deg, ar, noise, seed=0,
          n_particles=N_PARTICLES, n_candidates=N_CANDIDATES) -> dict:
    """Per policy (:data:`POLICIES`) the boolean in view per period of an idealised receiver
    at ``rx`` (n, 3) on the LED at ``led`` (n, 3; m) lit where ``lit`` (n,): the truth while
    lit, in the dark the hold, the coast or the dark-conditioned posterior (module docstring).
    ``log_light(led_rows, rx_row)`` is the log of a position's light up to a constant and
    ``margin`` (n,) the log of the truth's light over the in-view level per period: a
    particle is dark where its light falls below the level the truth's margin at the last lit
    period puts on that scale (the gain and the level held from there); ``ar`` (3, 2) and
    ``noise`` (3,) the walk's velocity model per world axis (:func:`ar_step`); ``view_deg``
    the in-view radius."""
    rng = np.random.default_rng(seed)
    n = len(t_s)
    period = float(t_s[1] - t_s[0]) if n > 1 else 0.1
    truth = directions(led - rx)
    seen = {p: np.ones(n, bool) for p in POLICIES}
    k0 = 0  # the last lit period (the start before any)
    parts = mean = None
    for k in range(n):
        if lit[k]:
            k0, parts = k, None
            continue
        if parts is None:  # the dark begins: the truth's last lit state
            vel0 = (led[k0] - led[k0 - 1]) / period if k0 > 0 else np.zeros(3)
            prev0 = (led[k0 - 1] - led[k0 - 2]) / period if k0 > 1 else vel0
            mean = (led[k0].copy(), vel0.copy(), prev0.copy())
            parts = tuple(np.repeat(m[None], n_particles, 0) for m in mean)
            floor = float(log_light(led[k0][None], rx[k0])[0]) - margin[k0]
        pos, vel, prev = ar_step(rng, *parts, ar, noise, period)
        keep = log_light(pos, rx[k]) < floor  # dark where the particle's light is below
        if keep.any():  # the walk's model can miss a dark the fading made: then unconditioned
            pick = rng.choice(np.flatnonzero(keep), n_particles)
            pos, vel, prev = pos[pick], vel[pick], prev[pick]
        parts = (pos, vel, prev)
        mean = _mean_step(mean, ar, period)
        seen["hold"][k] = off_deg(truth[k], truth[k0]) < view_deg
        seen["coast"][k] = off_deg(truth[k], directions(mean[0] - rx[k])) < view_deg
        dirs = directions(pos - rx[k])
        cand = dirs[rng.choice(n_particles, min(n_candidates, n_particles), replace=False)]
        mass = (off_deg(cand[:, None, :], dirs[None, :, :]) < view_deg).mean(axis=1)
        seen["bayes"][k] = off_deg(truth[k], cand[int(np.argmax(mass))]) < view_deg
    return seen


def _mean_step(mean, ar, period_s):
    """The walk's prediction without noise, one period on (:func:`ar_step`'s mean)."""
    pos, vel, prev = mean
    new = ar[:, 0] * vel + ar[:, 1] * prev
    return pos + 0.5 * (vel + new) * period_s, new, vel


def case_bound(case: dict, seed: int = 0) -> dict:
    """One zoo case: the belief tracker's run and the three idealised receivers' in view."""
    import uwoc_mj
    from uwoc_mj.sim.hardware import build_link

    table = json.loads(json.dumps(case["table"]))
    table["estimator"] = {"kind": "belief"}
    r = uwoc_mj.simulate(table)
    tr, s = r.trace, r.scenario
    seen = tr["pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    lit = zoo.light_at_receiver(tr, s)
    link = build_link(s)
    view = view_radius_deg(link.optics)
    rx = np.stack([tr["rx_x_m"], tr["rx_y_m"], tr["rx_z_m"]], axis=1)
    hull = np.stack([tr["tx_x_m"], tr["tx_y_m"], tr["tx_z_m"]], axis=1)
    led, residual = led_positions(hull, rx, tr["theta_rad"])
    c = s.water.attenuation_at(s.transmitter.wavelength_nm)
    beam, radius = link.beam, link.collecting_radius_m
    axis = led_axis(hull, led, rx, tr["theta_rad"])

    # The beam's pattern on the aperture tabulated over theta at the start's distance (its
    # disc integral moves little with d over a walk); the path exact.
    grid = np.radians(np.linspace(0.0, 89.9, 3600))
    d0 = float(np.linalg.norm(rx[0] - led[0]))
    with np.errstate(divide="ignore"):
        table_log = np.log([beam.effective_pattern(math.cos(g), d0, radius) for g in grid])

    def log_light(pos, rx_row):
        rel = rx_row[None] - pos
        d = np.linalg.norm(rel, axis=1)
        theta = np.arccos(np.clip(np.sum(rel / d[:, None] * axis[None], axis=1), -1.0, 1.0))
        return np.interp(theta, grid, table_log) - c * d - 2.0 * np.log(d)

    signal_v, level_v = zoo.aligned_light(tr, s)
    with np.errstate(divide="ignore"):
        margin = np.log(signal_v) - np.log(level_v)

    ar, noise = fit_walk(np.diff(led, axis=0) / float(tr["t_s"][1] - tr["t_s"][0]))
    out = bound(np.asarray(tr["t_s"]), led, rx, lit, margin, log_light, view, ar, noise, seed)
    info = case["info"]
    return {"index": info["index"], "family": info["family"], "motion": info["motion"],
            "turbulence": info["turbulence"], "half_fov_deg": info["half_fov_deg"],
            "view_deg": view, "light_available": float(lit.mean()),
            "belief": float(seen.mean()),
            "belief_lit": float(seen[lit].mean()) if lit.any() else None,
            **{p: float(out[p].mean()) for p in POLICIES},
            "theta_residual_deg": residual, "walk_ar": ar.tolist(),
            "walk_noise_m_s": noise.tolist()}


def led_positions(hull, rx, theta) -> tuple[np.ndarray, float]:
    """The LED's positions: the hull's plus a fixed world offset along the line to the
    receiver at the start (the LED's site sits ahead of the hull's centre; the hull holds its
    attitude), the offset fitted to the trace's emission angle theta (the LED's axis taken as
    the start's line to the receiver); and the fit's largest residual (deg)."""
    ahead = directions(rx[0] - hull[0])
    best = (math.inf, 0.0)
    for delta in np.linspace(-1.0, 1.0, 401):
        led = hull + delta * ahead
        rel = directions(rx - led)
        err = np.max(np.abs(off_deg(rel, ahead[None]) - np.degrees(theta)))
        best = min(best, (float(err), float(delta)))
    return hull + best[1] * ahead, best[0]


def led_axis(hull, led, rx, theta) -> np.ndarray:
    """The LED's axis (unit, world): the start's line from the LED to the receiver (the
    attitude held; :func:`led_positions` fits the offset with it)."""
    return directions(rx[0] - led[0])


def main() -> None:
    from loss_causes import case_parser

    parser = case_parser(__doc__)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--json", type=Path, help="write every case's result here")
    args = parser.parse_args()
    cases = zoo.development_cases(args.zoo_seed, args.half, args.only,
                                  zoo.parse_stresses(args.stresses, "dark_bound.py"))
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(case_bound, cases))
    print("case family         turb light  belief  lit    hold   coast  bayes  view_deg "
          "theta_res_deg")
    for r in results:
        print(f"{r['index']:4d} {r['family']:14s} {'y' if r['turbulence'] else 'n'}    "
              f"{r['light_available']:.3f}  {r['belief']:.3f}  {r['belief_lit'] or 0:.3f}  "
              f"{r['hold']:.3f}  {r['coast']:.3f}  {r['bayes']:.3f}  {r['view_deg']:.2f}"
              f"  {r['theta_residual_deg']:.3f}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
