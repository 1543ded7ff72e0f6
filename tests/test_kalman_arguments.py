"""The compiled Kalman kernels' argument parsing (``kalman_module.c``'s ``parse``): the
conversions PyArg_ParseTuple made, and errors that name the function."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

K = importlib.import_module("uwoc_mj.tracking._kalman")


def _paper_args():
    x = np.array([5.0, 0.3, 0.01])
    F = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]])  # noqa: N806
    return [x, np.eye(3) * 0.1, F, np.array([[0.0], [0.0], [1.0]]), np.eye(3) * 1e-4,
            np.eye(2) * 1e-3, 0.01, 1.0, -1.0, 4.9, 4.8, True, True, 0.0174532925, 0.0, 0.0]


def test_paper_step_takes_ints_and_truth_values_as_parse_tuple_did():
    floats, mixed = _paper_args(), _paper_args()
    mixed[6:11] = [0, 1, -1, 4.9, 4.8]  # ints where floats go
    mixed[11:13] = [1, "yes"]  # truth values
    floats[6:9] = [0.0, 1.0, -1.0]
    assert K.paper_step(*floats) == K.paper_step(*mixed)
    assert floats[0].tolist() == mixed[0].tolist()


@pytest.mark.parametrize("change, error", [
    (lambda a: a[:-1], "_kalman.paper_step: expected 16 arguments, got 15"),
    (lambda a: [a[0].copy().view()[::-1]] + a[1:], "_kalman.paper_step: argument 1"),
    (lambda a: a[:6] + ["u"] + a[7:], "must be real number"),
])
def test_paper_step_names_itself_in_its_errors(change, error):
    args = _paper_args()
    args[0].setflags(write=True)
    with pytest.raises(TypeError, match=error):
        K.paper_step(*change(args))


def test_a_read_only_state_is_refused():
    args = _paper_args()
    args[0].setflags(write=False)
    with pytest.raises(TypeError, match="argument 1 must be a writable buffer"):
        K.paper_step(*args)
    with pytest.raises(TypeError, match="_kalman.quadrant_measure: expected 20 arguments, got 0"):
        K.quadrant_measure()
