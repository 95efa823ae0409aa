"""The one helper on Pinocchio's output: the full mass matrix from its upper triangle."""
from __future__ import annotations

import numpy as np

from linearity._util.pin import pin, symmetric
from linearity.model.robot import load_robot


def test_symmetric_fills_the_lower_triangle_from_crba_and_copies():
    model = load_robot("ur5").model
    data = model.createData()
    q = np.random.default_rng(0).uniform(-3, 3, model.nq)
    raw = np.array(pin.crba(model, data, q))
    raw[np.tril_indices(6, -1)] = np.nan          # whatever CRBA leaves below the diagonal
    full = symmetric(raw)
    upper = np.triu(raw)
    assert np.array_equal(full, upper + np.triu(raw, 1).T)
    assert np.isnan(raw[1, 0])                     # the input is not changed
    # against Pinocchio's own full matrix: the ABA-side inverse
    assert np.allclose(full @ pin.computeMinverse(model, data, q), np.eye(6), atol=1e-9)
