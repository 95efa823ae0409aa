import pytest

from linearity.dynamics import pairs
from linearity.present.labels import entry_label, entry_labels, pair_label


@pytest.mark.parametrize("n", [1, 3, 6, 12])
def test_c_labels_follow_the_qd_product_order(n):
    """Column c of C multiplies q̇_i q̇_j with (i, j) = pairs(n)[c]; the label says so."""
    for c, (i, j) in enumerate(pairs(n)):
        assert entry_label("C", (n - 1, c), n) == f"C{n}({i + 1},{j + 1})"


def test_labels_unique_and_complete():
    for n in (2, 3, 7, 11):
        labs = entry_labels(n)
        assert len(labs) == n * n + n * n * (n + 1) // 2 + n
        assert len({lab for _, _, lab in labs}) == len(labs)
    assert [lab for _, _, lab in entry_labels(2, h_upper=True)][:3] == ["H11", "H12", "H22"]


def test_separators_for_ten_joints_or_more():
    assert pair_label(0, 2, 6) == "13"
    assert pair_label(9, 10, 11) == "10,11"
    assert entry_label("H", (0, 10), 11) == "H1,11"
    with pytest.raises(ValueError):
        entry_label("X", (0,), 3)
