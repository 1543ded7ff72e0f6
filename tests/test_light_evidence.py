"""The light's own evidence for a move (``tracking/light_evidence.py``): the gradient a turn of
the scan measures, its bound under fading, and the rule the supervisor applies with it.

The gradient against the harmonic a turn was built with (trend added); the significance
bound against random and worst-case spreads (the singular vector that attains it); the rule's
three answers.
"""

import math

import numpy as np
import pytest

from uwoc_mj.tracking.light_evidence import LightEvidence

TURN = 8


def _circle(n_axes: int, amplitude_deg: float = 1.5) -> list[tuple[float, ...]]:
    w = [2.0 * math.pi * k / TURN for k in range(TURN)]
    if n_axes == 1:
        return [(amplitude_deg * math.cos(x),) for x in w]
    return [(amplitude_deg * math.cos(x), amplitude_deg * math.sin(x)) for x in w]


def _fed(n_axes: int, logs, start: int = 0) -> LightEvidence:
    light = LightEvidence(n_axes, TURN)
    psi = _circle(n_axes)
    for k, log_v in enumerate(logs):
        light.sample(log_v, psi[(start + k) % TURN])
    return light


@pytest.mark.parametrize("n_axes", [1, 2])
@pytest.mark.parametrize("start", [0, 3])
def test_the_gradient_is_the_turns_harmonic_with_its_trend_taken_out(n_axes, start):
    """log V = 1 + 0.07 j + h . (cos w, sin w) over a turn (any phase to start from): the
    gradient is h to 1e-12, the trend (the transmitter moving, a gain drifting) taken out."""
    h = [0.3, -0.2][:n_axes]
    psi = _circle(n_axes)
    logs = [1.0 + 0.07 * j + sum(h[a] * psi[(start + j) % TURN][a] / 1.5 for a in range(n_axes))
            for j in range(TURN)]
    got = _fed(n_axes, logs, start).gradient()
    assert got == pytest.approx(h, abs=1e-12)
    assert _fed(n_axes, logs[:-1], start).gradient() is None  # not a whole turn yet


def _pinv_rows(n_axes: int) -> np.ndarray:
    """The least-squares fit's rows for h, from numpy's pseudo-inverse of the design [1,
    j - mean j, psi / amplitude] (the oracle the closed form is held to)."""
    j = np.arange(TURN) - 0.5 * (TURN - 1)
    x = np.column_stack([np.ones(TURN), j, np.asarray(_circle(n_axes)) / 1.5])
    return np.linalg.pinv(x)[2:]


@pytest.mark.parametrize("n_axes", [1, 2])
def test_no_spread_of_the_fading_puts_more_than_the_bound_into_the_gradient(n_axes):
    """|h|^2 <= s^2 N V_w for every pattern of the turn's spread (V_w its mean square about
    the turn's mean): the closed form's h and s^2 N match numpy's pseudo-inverse of the
    design; 2000 random patterns stay under the bound, and the worst one (P's leading right
    singular vector) reaches it. s^2 N is 2 (Bessel) without the trend; the trend makes it
    5.72 on two axes, 2.21 on one."""
    p = _pinv_rows(n_axes)
    spread = float(np.linalg.svd(p, compute_uv=False)[0]) ** 2 * TURN
    assert spread == pytest.approx(5.7196 if n_axes == 2 else 2.2105, abs=1e-3)
    rng = np.random.default_rng(0)
    for _ in range(2000):
        r = rng.standard_normal(TURN) * rng.uniform(0.01, 2.0)
        h, got_spread = _fed(n_axes, r.tolist()).fit()
        assert got_spread == pytest.approx(spread, rel=1e-9)
        assert h == pytest.approx((p @ r).tolist(), rel=1e-9, abs=1e-12)
        v_w = float(np.mean((r - r.mean()) ** 2))
        assert float(np.dot(h, h)) <= spread * v_w * (1 + 1e-9)
    worst = np.linalg.svd(p)[2][0]
    h, _ = _fed(n_axes, worst.tolist()).fit()
    assert float(np.dot(h, h)) == pytest.approx(
        spread * float(np.mean((worst - worst.mean()) ** 2)), rel=1e-9)


def test_the_evidence_says_which_way_the_light_was_measured_or_nothing():
    """Two axes, more light towards +pan: a step that way +1, the other way -1, across it
    (along tilt) -1 (no light gained that way); a gradient within what the fading's spread
    allows 0; without a whole turn nothing (None)."""
    psi = _circle(2)
    logs = [0.5 * p[0] / 1.5 for p in psi]  # h = (0.5, 0)
    light = _fed(2, logs)
    calm = lambda lag: 1e-4  # noqa: E731 - the fading's variance over a turn
    assert light.evidence([0.2, 0.0], calm) == 1
    assert light.evidence([-0.2, 0.1], calm) == -1
    assert light.evidence([0.0, 0.3], calm) == -1
    spread = light.fit()[1]
    # |h|^2 = 0.25: fading whose change over a turn has a mean square above 0.5 / s^2 N can
    # make that gradient itself.
    assert light.evidence([0.2, 0.0], lambda lag: 1.01 * 0.5 / spread) == 0
    assert light.evidence([0.2, 0.0], lambda lag: 0.99 * 0.5 / spread) == 1
    assert _fed(2, logs[:5]).evidence([0.2, 0.0], calm) is None


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_compiled_turn_sums_are_the_python_loops_bit_for_bit(n_axes):
    """belief.c's sums over the turn (``kernel="c"``, a run's) give the Python reference's
    floats exactly (the same sums in the same order), and so the same gradient and bound, on
    random turns: angles, levels and a sign-changing reach."""
    rng = np.random.default_rng(19 + n_axes)
    lights = [LightEvidence(n_axes, TURN, kernel=k) for k in ("c", "python")]
    for _ in range(200):
        for _ in range(int(rng.integers(1, TURN + 3))):
            log_v = float(rng.normal(-1.0, 2.0))
            psi = rng.normal(0.0, 1.5, n_axes).tolist()
            for light in lights:
                light.sample(log_v, psi)
        if len(lights[0]._logs) == TURN:
            assert lights[0]._turn_sums() == lights[1]._turn_sums()
        assert lights[0].fit() == lights[1].fit()


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_compiled_fit_is_the_python_fit_bit_for_bit(n_axes):
    """The whole fit compiled (``turn_fit``, a run's: the sums and the arithmetic on them)
    gives the Python reference's (h, s^2 N) exactly, or None where it does: random turns of
    angles and levels over twelve decades, turns that do not determine h (every angle the
    same, one axis still, the two axes along one line, a reach of 0), not yet whole, and a
    turn of one sample (jj = 0)."""
    rng = np.random.default_rng(29 + n_axes)
    nones = 0
    for trial in range(600):
        turn = 1 if trial % 97 == 0 else TURN
        lights = [LightEvidence(n_axes, turn, kernel=k) for k in ("c", "python")]
        scale = 10.0 ** rng.uniform(-6.0, 6.0)
        kind = trial % 6
        for _ in range(turn if trial % 11 else turn - 1):
            psi = rng.normal(0.0, scale, n_axes)
            if kind == 1:  # every angle the same
                psi = np.full(n_axes, 0.7 * scale)
            elif kind == 2:  # the last axis still
                psi[-1] = 0.0
            elif kind == 3 and n_axes == 2:  # along one line
                psi[1] = -2.0 * psi[0]
            elif kind == 4 and trial % 4 == 0:  # no reach at all
                psi[:] = 0.0
            log_v = float(rng.normal(0.0, 10.0 ** rng.uniform(-3.0, 2.0)))
            for light in lights:
                light.sample(log_v, psi.tolist())
        got, want = lights[0].fit(), lights[1].fit()
        assert repr(got) == repr(want)
        nones += want is None
    assert 60 < nones < 400  # both answers met


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_compiled_evidence_is_the_python_evidence(n_axes):
    """evidence_of compiled (``belief_module.c``'s ``evidence``, a run's) against the Python
    method: random fits and steps (lists, tuples, numpy floats; zero, tiny and across the
    gradient), noises below, at (the bound exactly) and above |h|^2, returned as float, int
    or numpy float; the same answer, and the noise asked once with the turn each time."""
    rng = np.random.default_rng(37 + n_axes)
    lights = [LightEvidence(n_axes, TURN, kernel=k) for k in ("c", "python")]
    answers = set()
    for trial in range(2000):
        h = rng.normal(0.0, 10.0 ** rng.uniform(-4.0, 1.0), n_axes).tolist()
        spread = float(rng.uniform(0.5, 6.0))
        length2 = sum(x * x for x in h) if n_axes == 2 else h[0] * h[0]
        level = [0.5 * length2 / (0.5 * spread), 0.0, 1e3, float(rng.uniform(0.0, 2.0))
                 * length2 / spread][trial % 4]
        kind = trial % 3
        step = rng.normal(0.0, 10.0 ** rng.uniform(-12.0, 1.0), n_axes)
        if trial % 7 == 0:
            step = np.zeros(n_axes)
        if trial % 11 == 0 and n_axes == 2:
            step = np.array([-h[1], h[0]])  # across the gradient
        step = [step.tolist(), tuple(step.tolist()), list(step)][trial % 3]
        said = []
        returned = [level, np.float64(level), int(level)][kind]
        for light in lights:
            asked = []

            def noise(turn, asked=asked, value=returned):
                asked.append(turn)
                return value

            said.append(light.evidence_of((h, spread), step, noise))
            assert asked == [TURN]
        assert said[0] == said[1] and type(said[0]) is int
        answers.add(said[0])
    assert answers == {-1, 0, 1}


def test_an_unknown_kernel_is_refused():
    with pytest.raises(ValueError, match="kernel must be 'c' or 'python'"):
        LightEvidence(2, TURN, kernel="numpy")


@pytest.mark.parametrize("kernel", ["c", "python"])
def test_clearing_forgets_the_turn_and_an_empty_turn_is_kept_as_it_is(kernel):
    """A cleared turn has no sample and fits nothing until a whole turn is sampled again;
    clearing a turn without a sample (every period of a tracker that does not scan) leaves
    its lists as they are instead of making new ones."""
    light = LightEvidence(2, TURN, kernel=kernel)
    psi = _circle(2)
    for k in range(TURN):
        light.sample(0.1 * k, psi[k])
    assert light.fit() is not None
    light.clear()
    assert light._logs == [] and light._psi == [[], []] and light.fit() is None
    logs, angles = light._logs, light._psi
    light.clear()
    assert light._logs is logs and light._psi is angles
    for k in range(TURN - 1):
        light.sample(0.1 * k, psi[k])
    assert light.fit() is None and len(light._logs) == TURN - 1
    light.sample(0.7, psi[TURN - 1])
    assert light.fit() is not None
