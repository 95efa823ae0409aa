import numpy as np

from linearity.present import matrix_text, table


def test_table_aligns_numbers_right_text_left():
    lines = table(["name", "value"], [["a", 1.0], ["long name", np.float64(-12.25)], ["b", "x"]]).split("\n")
    assert lines[0].split() == ["name", "value"]
    assert set(lines[1].replace(" ", "")) == {"-"}
    width = len(lines[1])
    assert lines[2].endswith("1") and len(lines[2]) == width      # numbers right-aligned
    assert lines[3].startswith("long name") and lines[3].endswith("-12.25")
    assert lines[4].endswith("x") and lines[4].index("x") == lines[1].rindex(" ") + 1   # text left-aligned


def test_table_without_rows_and_matrix():
    assert table(["a", "bb"], []).split("\n") == ["a  bb", "-  --"]
    text = matrix_text("H", np.eye(2))
    assert text.split("\n")[0] == "H =" and len(text.split("\n")) == 3
    assert [float(v) for v in text.split("\n")[2].split()] == [0.0, 1.0]


def test_noise_floor_zeroes_rounding_but_keeps_true_small_values():
    """docs/cli.md: below 1e-9 of the largest entry prints as 0; 1e-7 of a 1e-3 scale is a
    value and prints."""
    from linearity.present.tables import DISPLAY_ZERO, display_zero_map, display_zeros
    assert DISPLAY_ZERO == 1e-9
    m = np.array([[1e-3, 1e-10], [-3.7e-12 * 1e-3 / 3, 1e-7]])
    shown = display_zeros(m)
    assert shown[0, 1] == 1e-10 and shown[1, 1] == 1e-7      # 1e-7 and 1e-4 of the largest: kept
    assert shown[1, 0] == 0.0
    text = matrix_text("H", [[3.4, -3.73157e-12], [1e-7 * 3.4, 1.0]])
    row0, row1 = ([float(v) for v in ln.split()] for ln in text.split("\n")[1:])
    assert row0 == [3.4, 0.0] and row1[0] == 3.4e-7
    assert display_zero_map({"H": 21.0, "C": 80.0, "G": 1191.6, "CG": 2.56e-15}) == \
        {"H": 21.0, "C": 80.0, "G": 1191.6, "CG": 0.0}
    assert display_zero_map({"a": 1e-3, "b": 1e-10}) == {"a": 1e-3, "b": 1e-10}
    assert display_zeros([0.0, 0.0]).tolist() == [0.0, 0.0]
