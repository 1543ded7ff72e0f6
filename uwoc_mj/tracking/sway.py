"""A sway's bearing, fitted from the lit periods a tracker was sure of, followed through a loss.

A transmitter on a swaying hull comes back: its bearing from the receiver is, to a fraction of
a per cent over the zoo's swings (under 8 deg: atan(A sin / d) against A sin / d), the hull's
own p0 + A sin(2 pi t / T) (``motion/drift.py``'s "sway"), one period and one phase on every
axis. Where the light is lost on a fast sway, a posterior that carries on at its last rate
(``belief.py``'s rate filters) goes straight on while the transmitter turns back, and a gimbal
held or parked where the light went waits most of a period for it (docs/history/zoo.md, "The sway's
path followed through a loss"). The bearings a posterior was sure of, in the encoder's frame
(the gimbal's angle plus the posterior's offset, ``coasted_bearing``), fitted with

    b_a(k) = c_a + p_a cos(w k) + q_a sin(w k),    w = 2 pi / T,

T (control periods) common to the axes, say where it will be: :func:`fit_sway` solves the
linear least squares of (c, p, q) per axis at each T of a grid (geometric, then refined
around the best) and keeps the T of the least summed squares. :class:`SwayHistory` keeps the
bearings and says whether a fit is one to follow (:meth:`SwayHistory.fit`): it spans at least
:data:`SWAY_MIN_SPAN` of its period with no gap over :data:`SWAY_MAX_GAP` of it, explains
the bearings to :data:`SWAY_MAX_RMS_RADII` of the in-view radius and swings at least that
radius on some axis (a slower or smaller motion is the posterior's to follow, and a random
walk fits no sinusoid over a period to that).

Numbers in, numbers out (the tracking room): degrees and control periods.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uwoc_mj.tracking import belief_native

#: The sway periods tried (control periods): from SWAY_MIN_PERIODS to SWAY_MAX_PERIODS in
#: steps of SWAY_PERIOD_STEP (a ratio), then SWAY_REFINE steps of SWAY_REFINE_STEP (a ratio)
#: either side of the best.
SWAY_MIN_PERIODS = 40.0
SWAY_MAX_PERIODS = 400.0
SWAY_PERIOD_STEP = 1.02
SWAY_REFINE = 10
SWAY_REFINE_STEP = 1.002
#: The bearings kept (control periods back from the newest): a sway of SWAY_MAX_PERIODS over
#: SWAY_MIN_SPAN of its period fits in them.
SWAY_HISTORY_PERIODS = 600
#: A fit is followed only where the bearings it explains span at least SWAY_MIN_SPAN of its
#: period (less, and a period and phase are not told apart from a curve: zoo seed 2032's 75
#: at its first loss, 28 periods of a 129-period sway, fitted T = 398 and missed by 4 deg 20
#: periods on), and ...
SWAY_MIN_SPAN = 0.75
#: ... its residuals' rms is at most SWAY_MAX_RMS_RADII in-view radii (the lens and quadrant
#: fast sways of docs/zoo.md's tuning seeds fit to 0.18-0.22 R once they span a period), and
#: its amplitude on some axis at least one in-view radius.
SWAY_MAX_RMS_RADII = 0.3
#: ... and no gap between the bearings it explains is longer than SWAY_MAX_GAP of its period
#: (the fit is tried from the oldest bearing, then from after each gap over SWAY_MAX_GAP of
#: SWAY_MIN_PERIODS, and the first that makes a sway is the one): two stretches
#: of bearings apart fit sinusoids of other periods through the gap (zoo seed 2032's 91:
#: bearings at 0-1.7 s and 23.3-31.3 s, the sway's period 143 periods, fitted 106 at an rms
#: of 0.13 R).
SWAY_MAX_GAP = 0.5
#: A fit whose period is at an end of the grid (within SWAY_PERIOD_STEP of it) is not a
#: period the bearings resolve but a curve the grid's end fits best, and is not one to follow
#: (the zoo's tune case 92, a random walk: fitted 399 periods at 0.05-0.08 R over 94 bearings
#: with gaps of 161 and 89 periods, followed, and fell from 0.638 to 0.512 in view).
#: The fewest bearings a fit is made from.
SWAY_MIN_POINTS = 24
#: Where no run of bearings makes a sway so (a fast sway past a narrow view leaves lit spells
#: of a quarter of its period, docs/history/zoo.md's lens22 and sway22 sections), the fit is tried
#: again from several spells: bearings spanning at least SWAY_SPELLS_SPAN of the fitted
#: period, in at least SWAY_MIN_SPELLS spells (runs apart by more than SWAY_SPELL_GAP of
#: the period), no gap longer than SWAY_SPELLS_MAX_GAP of it, one period and one phase
#: through them all (the same least squares), residuals' rms at most
#: SWAY_SPELLS_MAX_RMS_RADII in-view radii, the same swing. The span of more than a period
#: across the spells is what tells the period from a curve through two stretches (the
#: SWAY_MAX_GAP case above spans 0.6 of its fitted period); the tighter rms and the four
#: spells are what tell a sway from a random walk seen in spells (a 0.3 deg a period walk lit
#: 15 periods in 50, or 10 in 40, over 600, seeds 0-39: 10 of the 80 taken by this path at
#: 0.3 R and 3 spells, none at 0.2 R and 4 (the runs' path above takes some of them itself:
#: seeds 0, 1, 5, 6, 9 of the first ten at 15 in 50); sways of 4 deg, T 50-270, past a
#: 1.1 deg view held at 0.5-2.5 deg, 0.15 deg of noise: 15 of 18 found by :meth:`fit`
#: either way; sway22, 25 Dec 2026). The zoo's lens sway fitted so, 2030's 76, fits to
#: 0.12 R.
SWAY_SPELLS_SPAN = 1.25
SWAY_MIN_SPELLS = 4
SWAY_SPELL_GAP = 0.1
SWAY_SPELLS_MAX_GAP = 0.75
SWAY_SPELLS_MAX_RMS_RADII = 0.2
#: The spells' fit is tried once more, where neither makes a sway, with gaps of up to
#: SWAY_ALIAS_MAX_GAP of the fitted period, the rest as the spells' (span, spells, rms,
#: swing), where the period is not an alias: the summed squares at the coarse grid's next
#: local minimum at least SWAY_ALIAS_RATIO times the best's (:func:`alias_ratio`). A gap of
#: about a period is what lets a spell a cycle fit a period other than the sway's (T / 2,
#: 2 T, 1 / (1 / T +- 1 / gap)): where it does, that period's squares come near the best's
#: (zoo seed 2030's 90 at its loss at period 540, bearings 4 spells and a 41-period run 297
#: periods later: T 139 fitted, the sway's 98.6 the next minimum at 1.08 times its squares);
#: where the gap leaves one period the bearings fit (2032's 186 at its loss at 200: a gap of
#: 1.07 T, the next minimum 12.5 times the best's, the path within 0.45 deg of the truth for
#: the 30 periods on, as the refused SWAY_SPELLS_MAX_GAP left it to a search; turn23, 25 Dec
#: 2026).
#: The alias test stands for the spells' count there: two spells suffice (2032's 186 at 200
#: has two, 14-37 and 142-185). A 0.3 deg a period random walk seen in spells (15 lit in 50,
#: 10 in 40, 15 in 100, 30 in 120, 20 in 150, 40 in 130; seeds 0-99 each, 600 periods, radius
#: 1.5 deg): this path takes 1 of the 600 the other two leave (they take 107 of them).
SWAY_ALIAS_MAX_GAP = 1.25
SWAY_ALIAS_RATIO = 8.0
SWAY_ALIAS_MIN_SPELLS = 2


@dataclass(frozen=True)
class SwayFit:
    """b_a(k) = c_a + p_a cos(w k) + q_a sin(w k) per axis a (deg), w = 2 pi / period."""

    period: float  # control periods
    c: tuple[float, ...]
    p: tuple[float, ...]
    q: tuple[float, ...]
    rms_deg: float  # the residuals' rms over every axis's bearings
    span: float  # the control periods from the first bearing fitted to the last
    last_k: int  # the last bearing's period

    @property
    def amplitude_deg(self) -> tuple[float, ...]:
        return tuple(math.hypot(p, q) for p, q in zip(self.p, self.q, strict=True))

    def bearing(self, k: float) -> list[float]:
        """The fitted bearing at period ``k`` (deg, per axis)."""
        w = 2.0 * math.pi / self.period
        c, s = math.cos(w * k), math.sin(w * k)
        return [cc + p * c + q * s for cc, p, q in zip(self.c, self.p, self.q, strict=True)]

    def rate(self, k: float) -> list[float]:
        """The fitted bearing's rate at period ``k`` (deg a period, per axis)."""
        w = 2.0 * math.pi / self.period
        c, s = math.cos(w * k), math.sin(w * k)
        return [w * (q * c - p * s) for p, q in zip(self.p, self.q, strict=True)]


#: The grids' terms at whole periods j = 0..SWAY_HISTORY_PERIODS, made once per grid
#: (:func:`_coarse_table`, :func:`_fine_table`): the rows cos(w_T j), sin(w_T j), their
#: squares and their product, period after period of the grid in each, from the same products
#: w k, the same np.cos / np.sin of them and the same products of those as :func:`_solve`
#: makes where they are computed, gathered (or, with every period kept, sliced) instead of
#: computed again at every fit.
_TABLES: dict[tuple[float, float], list] = {}
#: The refined grids' terms, by (min_periods, max_periods, the coarse grid's best index):
#: (its periods, its terms, which of its columns are made); at most _MAX_FINE of them kept
#: (a run's fits come back to a few of its periods).
_FINE: dict[tuple[float, float, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
_MAX_FINE = 16
#: The whole periods j the tables hold.
_WHOLE = np.arange(SWAY_HISTORY_PERIODS + 1, dtype=float)
#: What a tabled fit's gathers and sums, and every fit's normal equations, are made with:
#: compiled (``belief_native.py``'s ``gather_columns``, ``row_sums`` and ``solve_normal``,
#: the belief tracker's module; a run's where it is built) or "numpy" (the reference:
#: ``take``, a gathered table's sum and ``np.linalg.solve``), the same numbers.
COMPILED, REFERENCE = belief_native.COMPILED, "numpy"
#: The compiled (gather_columns, row_sums, solve_normal), or None where the module is not
#: built (the reference then), looked up at the first compiled fit.
_NATIVE: list = []


def _native_functions():
    """(gather_columns, row_sums, solve_normal) of the belief tracker's compiled module, or
    None where it is not built (a fit then takes numpy's, the same numbers)."""
    if not _NATIVE:
        functions = belief_native.functions() if belief_native.missing() is None else None
        _NATIVE.append(None if functions is None
                       else (functions[27], functions[28], functions[31]))
    return _NATIVE[0]


def _terms(periods: np.ndarray, ks: np.ndarray, rows: bool = False) -> np.ndarray:
    """(5 n_T, n): cos(w_T k), sin(w_T k), cos^2, sin^2 and cos sin, w_T = 2 pi / T, a block
    of n_T rows each (:func:`_solve`'s terms); ``rows``: the same (n, 5 n_T), a row a k
    (k w_T is w_T k, the same product)."""
    w = 2.0 * math.pi / periods
    phase = np.multiply.outer(ks, w) if rows else np.multiply.outer(w, ks)
    cos, sin = np.cos(phase), np.sin(phase)
    return np.concatenate((cos, sin, cos * cos, sin * sin, cos * sin), axis=int(rows))


def _coarse_table(min_periods: float, max_periods: float):
    """[the coarse grid's periods, its :func:`_terms` at j = 0..SWAY_HISTORY_PERIODS a row a
    j, the same a column a j (None until a fit with every period kept needs it:
    :func:`_coarse_columns`)]."""
    key = (min_periods, max_periods)
    table = _TABLES.get(key)
    if table is None:
        steps = int(math.floor(math.log(max_periods / min_periods)
                               / math.log(SWAY_PERIOD_STEP)))
        coarse = min_periods * SWAY_PERIOD_STEP ** np.arange(steps + 1)
        table = _TABLES[key] = [coarse, _terms(coarse, _WHOLE, rows=True), None]
    return table


def _coarse_columns(table: list) -> np.ndarray:
    """The coarse grid's terms a column a j (:func:`_coarse_table`'s last, made once)."""
    if table[2] is None:
        table[2] = np.ascontiguousarray(table[1].T)
    return table[2]


def _fine_periods(best: float, min_periods: float, max_periods: float) -> np.ndarray:
    """The refined grid about the coarse grid's best period, within the grid's ends."""
    fine = best * SWAY_REFINE_STEP ** np.arange(-SWAY_REFINE, SWAY_REFINE + 1)
    return fine[(fine >= min_periods) & (fine <= max_periods)]


def _fine_table(min_periods: float, max_periods: float, best_index: int,
                whole: np.ndarray):
    """(the refined grid about the coarse grid's period ``best_index``, its :func:`_terms` at
    j = 0..SWAY_HISTORY_PERIODS, made at least at the j of ``whole``: a table's columns are
    made as fits first need them, none twice and none a fit does not gather)."""
    key = (min_periods, max_periods, best_index)
    entry = _FINE.get(key)
    if entry is None:
        if len(_FINE) >= _MAX_FINE:
            del _FINE[next(iter(_FINE))]  # the oldest made
        coarse = _coarse_table(min_periods, max_periods)[0]
        fine = _fine_periods(float(coarse[best_index]), min_periods, max_periods)
        entry = _FINE[key] = (fine, np.empty((5 * len(fine), len(_WHOLE))),
                              np.zeros(len(_WHOLE), dtype=bool))
    fine, table, made = entry
    new = whole[~made[whole]]
    if len(new):
        table[:, new] = _terms(fine, _WHOLE[new])
        made[new] = True
    return fine, table


def _normal_matrices(sums, n: float, t: int) -> np.ndarray:
    """The normal equations' matrices (t, 3, 3) of [1, cos, sin] from ``n`` (the bearings)
    and ``sums`` (5 rows of t: the sums of cos, sin, cos^2, sin^2 and cos sin)."""
    m = np.empty((t, 3, 3))
    m[:, 0, 0] = n
    m[:, 0, 1] = m[:, 1, 0] = sums[0]
    m[:, 0, 2] = m[:, 2, 0] = sums[1]
    m[:, 1, 1] = sums[2]
    m[:, 2, 2] = sums[3]
    m[:, 1, 2] = m[:, 2, 1] = sums[4]
    return m


def _solve(ks: np.ndarray, bs: np.ndarray, periods: np.ndarray,
           terms: np.ndarray | None = None,
           columns: np.ndarray | None = None,
           summed: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
           solve=None) -> tuple[np.ndarray, ...]:
    """(coefficients (n_T, 3, n_axes), summed squared residuals (n_T,)) of the fits at each of
    ``periods``, by the normal equations of [1, cos, sin] (3 x 3 each). ``terms``: the
    :func:`_terms` of the phases w_T k already made (a table's columns), each row's sum
    numpy's pairwise one, as where they are computed; ``columns``: the same a row a bearing
    (a row-major table's rows gathered), their sums added bearing after bearing, the order
    numpy adds the columns of ``table[:, index]`` in (laid out down its columns);
    ``summed``: those sums (5, n_T) and the cos and sin rows (n_T, n each), made apart (the
    compiled ``row_sums``: the same additions in the same order); ``solve``: the compiled
    ``solve_normal`` (np.linalg.solve's bits, OpenBLAS's dgesv written out: numpy's solve
    where it declines, a matrix not finite or a pivot near zero), or None (numpy's)."""
    t = len(periods)
    if summed is not None:
        sums, cos, sin = summed
    elif columns is not None:  # the sums in one reduction down the bearings
        cos, sin = columns[:, :t].T, columns[:, t:2 * t].T
        sums = columns.sum(axis=0).reshape(5, t)
    elif terms is not None:  # the same sums, each row's, in one reduction
        cos, sin = terms[:t], terms[t:2 * t]
        sums = terms.sum(axis=1).reshape(5, t)
    else:
        w = 2.0 * math.pi / periods
        phase = np.multiply.outer(w, ks)  # (n_T, n)
        cos, sin = np.cos(phase), np.sin(phase)
        sums = (cos.sum(axis=1), sin.sum(axis=1), (cos * cos).sum(axis=1),
                (sin * sin).sum(axis=1), (cos * sin).sum(axis=1))
    n = float(len(ks))
    rhs = np.empty((t, 3, bs.shape[1]))
    rhs[:, 0, :] = bs.sum(axis=0)
    rhs[:, 1, :] = cos @ bs
    rhs[:, 2, :] = sin @ bs
    coef = None
    if solve is not None:  # the matrices made from the sums and solved in one call
        coef = np.empty((t, 3, bs.shape[1]))
        if not solve(n, np.ascontiguousarray(sums, dtype=float), rhs, coef, bs.shape[1]):
            coef = None
    if coef is None:
        coef = np.linalg.solve(_normal_matrices(sums, n, t), rhs)
    # sum (b - A x)^2 = b.b - x.(A^T b) at the least-squares x
    squares = float((bs * bs).sum()) - np.einsum("tij,tij->t", coef, rhs)
    return coef, squares


def fit_sway(ks: Sequence[float], bearings: Sequence[Sequence[float]],
             min_periods: float = SWAY_MIN_PERIODS,
             max_periods: float = SWAY_MAX_PERIODS,
             kernel: str = COMPILED, coarse_out: list | None = None) -> SwayFit | None:
    """The least-squares sway through ``bearings`` (deg, one row per period of ``ks``, a
    column per axis) over the period grid (module docstring); None with fewer than four
    bearings. The bearings are taken relative to their mean and ks to their first (the
    normal equations then well scaled). ``kernel``: a gapped history's gathers and sums and
    the normal equations' solves compiled ("c", where built) or numpy's ("numpy"), the same
    numbers (tests/test_sway.py). ``coarse_out``: a list the coarse grid's summed squares
    (one a period of the grid, :func:`alias_ratio`'s) are appended to."""
    if kernel not in (COMPILED, REFERENCE):
        raise ValueError(f"kernel must be 'c' or 'numpy', got {kernel!r}")
    native = _native_functions() if kernel == COMPILED else None
    solve = native[2] if native is not None else None
    k = np.asarray(ks, dtype=float)
    b = np.asarray(bearings, dtype=float)
    if b.ndim != 2 or len(k) != len(b) or len(k) < 4:
        return None
    k0, mean = float(k[0]), b.mean(axis=0)
    k_rel, b_rel = k - k0, b - mean
    coarse_table = _coarse_table(min_periods, max_periods)
    coarse = coarse_table[0]
    whole = k_rel.astype(np.intp)
    tabled = (np.array_equal(whole, k_rel) and whole[-1] <= SWAY_HISTORY_PERIODS
              and whole.min() >= 0)
    every = tabled and whole[-1] == len(whole) - 1
    if every:  # every period kept (no gap): the table's first columns, a view
        _, squares = _solve(k_rel, b_rel, coarse,
                            _coarse_columns(coarse_table)[:, : len(whole)], solve=solve)
    elif tabled and native is not None:  # the same, compiled: no whole row gathered
        t = len(coarse)
        sums, heads = np.empty(5 * t), np.empty((len(whole), 2 * t))
        native[1](coarse_table[1], 5 * t, whole, sums, 2 * t, heads)
        _, squares = _solve(k_rel, b_rel, coarse,
                            summed=(sums.reshape(5, t), heads[:, :t].T, heads[:, t:].T),
                            solve=solve)
    elif tabled:  # gathered: their sums down the bearings, as table[:, whole] adds them
        _, squares = _solve(k_rel, b_rel, coarse, columns=coarse_table[1][whole],
                            solve=solve)
    else:  # not whole periods within the table: computed
        _, squares = _solve(k_rel, b_rel, coarse, solve=solve)
    if coarse_out is not None:
        coarse_out.append(squares)
    best_index = int(np.argmin(squares))
    if tabled:
        # The refined grid's terms in rows, as computing them lays them out (each row's sum
        # numpy's pairwise one).
        fine, table = _fine_table(min_periods, max_periods, best_index, whole)
        if every:
            terms = table[:, : len(whole)]
        elif native is not None:  # take's copy, compiled
            terms = np.empty((len(table), len(whole)))
            native[0](table, len(table), whole, terms)
        else:
            terms = table.take(whole, axis=1)
        coef, squares = _solve(k_rel, b_rel, fine, terms, solve=solve)
    else:
        fine = _fine_periods(float(coarse[best_index]), min_periods, max_periods)
        coef, squares = _solve(k_rel, b_rel, fine, solve=solve)
    i = int(np.argmin(squares))
    period = float(fine[i])
    c, p, q = coef[i]
    # Back to absolute k: cos(w (k - k0)) = cos(w k) cos(w k0) + sin(w k) sin(w k0), ...
    w0 = 2.0 * math.pi / period * k0
    cw, sw = math.cos(w0), math.sin(w0)
    p_abs = p * cw - q * sw
    q_abs = p * sw + q * cw
    rms = math.sqrt(max(float(squares[i]), 0.0) / b.size)
    return SwayFit(period=period, c=tuple(float(v) for v in c + mean),
                   p=tuple(float(v) for v in p_abs), q=tuple(float(v) for v in q_abs),
                   rms_deg=rms, span=float(k[-1] - k[0]), last_k=int(k[-1]))


def alias_ratio(squares: np.ndarray) -> float:
    """The summed squares at the period grid's best local minimum other than its least, over
    the least's (``squares``: :func:`fit_sway`'s coarse grid's, one a period); inf where no
    other minimum (a grid of one bowl) or the least is 0."""
    sq = np.asarray(squares, dtype=float)
    best = int(np.argmin(sq))
    inner = np.flatnonzero((sq[1:-1] < sq[:-2]) & (sq[1:-1] <= sq[2:])) + 1
    others = sq[inner[inner != best]]
    if not len(others) or sq[best] <= 0.0:
        return math.inf
    return float(others.min() / sq[best])


class SwayHistory:
    """The bearings a tracker was sure of (period, deg per axis), the newest
    :data:`SWAY_HISTORY_PERIODS` periods of them, and the sway they make where it is one to
    follow (:meth:`fit`). Kept in arrays, a row a bearing, the oldest dropped by moving past
    its row (the rows kept moved to the front when the arrays are full): :meth:`fit` hands
    :func:`fit_sway` views of them, the same numbers as the lists of rows it was handed
    before (a period a float, each bearing's floats)."""

    def __init__(self) -> None:
        self._ks = np.empty(0)  # the bearings' periods, a row each, ...
        self._bs = np.empty((0, 0))  # ... their bearings (deg, a column per axis) ...
        self._end = 0  # ... up to this row: the kept ones the last len(self._kept)
        self._kept: deque[int] = deque()  # the kept bearings' periods, oldest first

    def clear(self) -> None:
        self._kept.clear()
        self._end = 0

    def __len__(self) -> int:
        return len(self._kept)

    def _room(self, n_axes: int) -> None:
        """A free row at the end: the kept rows moved to the front, the arrays made anew (twice
        as long where the rows fill them, or for a history's first bearing or another count
        of axes)."""
        kept, end = len(self._kept), self._end
        first = end - kept
        if kept and n_axes != self._bs.shape[1]:
            raise ValueError(f"a bearing on {n_axes} axes in a sway history on "
                             f"{self._bs.shape[1]}")
        if not kept or kept == len(self._ks):
            size = max(2 * (SWAY_HISTORY_PERIODS + 1), 2 * kept)
            ks, bs = np.empty(size), np.empty((size, n_axes))
            if kept:
                ks[:kept], bs[:kept] = self._ks[first:end], self._bs[first:end]
            self._ks, self._bs = ks, bs
        else:
            self._ks[:kept] = self._ks[first:end].copy()
            self._bs[:kept] = self._bs[first:end].copy()
        self._end = kept

    def add(self, k: int, bearing: Sequence[float]) -> None:
        k, kept = int(k), self._kept
        if self._end == len(self._ks) or not kept or len(bearing) != self._bs.shape[1]:
            self._room(len(bearing))
        end = self._end
        self._ks[end] = k
        self._bs[end] = bearing  # each as float64, as float() makes it
        self._end = end + 1
        kept.append(k)
        oldest = k - SWAY_HISTORY_PERIODS
        while kept[0] < oldest:
            kept.popleft()

    def fit(self, radius_deg: float) -> SwayFit | None:
        """The sway of the kept bearings where its period is inside the grid's ends, it spans
        :data:`SWAY_MIN_SPAN` of its period, fits to :data:`SWAY_MAX_RMS_RADII` of
        ``radius_deg`` (the in-view radius) and swings at least ``radius_deg`` on some axis;
        else None."""
        end = self._end
        first = end - len(self._kept)
        ks, bs = self._ks[first:end], self._bs[first:end]
        n = len(ks)
        if n < SWAY_MIN_POINTS:
            return None
        steps = np.diff(ks)  # steps[i] = ks[i + 1] - ks[i], whole periods
        fits: dict[int, SwayFit | None] = {}  # by the first bearing: made once for both
        got = self._fit_from(ks, bs, steps, radius_deg, SWAY_MAX_GAP, SWAY_MIN_SPAN, 1,
                             SWAY_MAX_RMS_RADII, fits)
        if got is None:  # from several lit spells (SWAY_SPELLS_SPAN)
            got = self._fit_from(ks, bs, steps, radius_deg, SWAY_SPELLS_MAX_GAP,
                                 SWAY_SPELLS_SPAN, SWAY_MIN_SPELLS,
                                 SWAY_SPELLS_MAX_RMS_RADII, fits)
        if got is None:  # ... across gaps of about a period, where no alias fits them
            got = self._fit_from(ks, bs, steps, radius_deg, SWAY_ALIAS_MAX_GAP,
                                 SWAY_SPELLS_SPAN, SWAY_ALIAS_MIN_SPELLS,
                                 SWAY_SPELLS_MAX_RMS_RADII, fits, SWAY_ALIAS_RATIO)
        return got

    @staticmethod
    def _fit_from(ks, bs, steps, radius_deg: float, max_gap: float, min_span: float,
                  min_spells: int, max_rms_radii: float, fits: dict,
                  min_alias: float = 0.0) -> SwayFit | None:
        """:meth:`fit`'s search: from the oldest bearing, else from after each gap a sway of
        the shortest period could hold (``max_gap`` of SWAY_MIN_PERIODS), the longest run of
        bearings that makes a sway with no gap over ``max_gap`` of its own period, spanning
        ``min_span`` of it, in at least ``min_spells`` spells (SWAY_SPELL_GAP), its rms at
        most ``max_rms_radii`` of ``radius_deg``, the next minimum's squares at least
        ``min_alias`` times its own (:func:`alias_ratio`, 0: not asked); ``fits``: the fits
        made, by first bearing, with their coarse grid's squares."""
        n = len(ks)
        starts = [0] + (np.flatnonzero(steps > max_gap * SWAY_MIN_PERIODS) + 1).tolist()
        for first in starts:
            if n - first < SWAY_MIN_POINTS:
                return None
            if first not in fits:
                coarse: list = []
                fits[first] = (fit_sway(ks[first:], bs[first:], coarse_out=coarse), coarse)
            got, coarse = fits[first]
            if got is None or (steps[first:] > max_gap * got.period).any():
                continue
            if not SWAY_MIN_PERIODS * SWAY_PERIOD_STEP < got.period \
                    < SWAY_MAX_PERIODS / SWAY_PERIOD_STEP \
                    or got.span < min_span * got.period \
                    or got.rms_deg > max_rms_radii * radius_deg \
                    or max(got.amplitude_deg) < radius_deg:
                continue
            if min_spells > 1 and 1 + int(
                    (steps[first:] > SWAY_SPELL_GAP * got.period).sum()) < min_spells:
                continue
            if min_alias > 0.0 and alias_ratio(coarse[0]) < min_alias:
                continue
            return got
        return None
