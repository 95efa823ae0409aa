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
