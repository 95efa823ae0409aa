"""The input kit's per-joint values: one number or one per joint, one message style."""
from __future__ import annotations

import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity._util.inputs import per_joint


class _Mine(UserError):
    pass


def test_one_or_one_per_joint():
    assert per_joint(2.5, 3, "--x").tolist() == [2.5, 2.5, 2.5]
    assert per_joint([1, 2, 3], 3, "--x").tolist() == [1.0, 2.0, 3.0]
    assert per_joint(np.array([[0.0], [1.0]]), 2, "--x", lower=0.0).tolist() == [0.0, 1.0]


@pytest.mark.parametrize("values, kw, words", [
    ([1, 2], {}, "--x needs one number or 3 (one per joint), got 2"),
    ("abc", {}, "--x needs one number or 3 (one per joint), got 'abc'"),
    ([1, np.nan, 3], {}, "--x must be finite"),
    ([1, -1, 3], {"lower": 0.0}, "--x must be >= 0, got -1 for joint 2"),
    ([1, 0, 3], {"lower": 0.0, "strict": True}, "--x must be > 0, got 0 for joint 2"),
])
def test_bad_values_name_the_option_and_the_joint(values, kw, words):
    with pytest.raises(_Mine) as err:
        per_joint(values, 3, "--x", error=_Mine, **kw)
    assert words in str(err.value)
