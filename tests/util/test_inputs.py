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


def test_read_table_and_check_keys_one_message_style(tmp_path):
    from linearity._util.inputs import check_keys, read_table
    good = tmp_path / "a.toml"
    good.write_text("x = 1\n[t]\ny = 2\n")
    assert read_table(good, "test file") == {"x": 1, "t": {"y": 2}}
    js = tmp_path / "a.json"
    js.write_text('{"x": [1, 2]}')
    assert read_table(js, "test file") == {"x": [1, 2]}
    bad = tmp_path / "b.toml"
    bad.write_text("x = = 1\n")
    with pytest.raises(_Mine, match=r"test file .*b\.toml is not valid TOML"):
        read_table(bad, "test file", error=_Mine)
    deep = tmp_path / "d.json"
    deep.write_text("[" * 100000 + "]" * 100000)
    with pytest.raises(UserError, match="nested too deeply|not valid JSON|nesting"):
        read_table(deep, "test file")
    with pytest.raises(_Mine, match=r"^here: unknown key 'zz'; allowed: a, b$"):
        check_keys({"a": 1, "zz": 2}, ("a", "b"), "here", error=_Mine)
