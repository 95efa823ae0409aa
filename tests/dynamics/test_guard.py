"""The size guard: estimates, refusal as one clean line, --max-memory."""
from __future__ import annotations

import pytest
from _support.chains import random_chain

from linearity._util.errors import UserError
from linearity.cli.main import main
from linearity.dynamics.guard import (
    ResourceError,
    check_dense_sampling,
    default_limit,
    index_estimate,
    machine_memory,
    parse_memory,
)
from linearity.index.le import LinearityIndex


def test_parse_memory():
    assert parse_memory("4G") == 4 * 1024 ** 3
    assert parse_memory("500M") == 500 * 1024 ** 2
    assert parse_memory("2.5GB") == int(2.5 * 1024 ** 3)
    assert parse_memory("1e9") == 10 ** 9
    assert parse_memory(None) is None
    for bad in ("4X", "-1G", "0", "lots"):
        with pytest.raises(UserError):
            parse_memory(bad)


def test_default_limit_is_half_the_machine():
    assert default_limit() == machine_memory() // 2 > 0


def test_estimates_grow_polynomially():
    m10, t10 = index_estimate(random_chain(1, 10))
    m20, t20 = index_estimate(random_chain(1, 20))
    assert m20 / m10 < 2 ** 5 and t20 / t10 < 2 ** 4      # not 5^10
    assert m20 < 1024 ** 3                                  # the 20-joint target: ≤ 2 GB


def test_index_refuses_over_the_limit_with_one_line():
    robot = random_chain(2, 6)
    with pytest.raises(ResourceError) as e:
        LinearityIndex(robot, engine="regressor", max_memory=1e6)
    msg = str(e.value)
    assert "\n" not in msg and "--lock" in msg and "--max-memory" in msg and "MB" in msg


def test_engine_own_sampling_is_guarded():
    robot = random_chain(3, 12, prismatic_prob=0.0)
    with pytest.raises(ResourceError, match="exact grid"):
        check_dense_sampling(robot, 1024 ** 3)


def test_cli_refusal_exits_2(capsys):
    rc = main(["index", "panda", "--max-memory", "1M"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and err[-1].startswith("linearity: error:") and "--max-memory" in err[-1]
    assert main(["index", "panda", "--max-memory", "12Q"]) == 2


def test_round_two_estimates_refuse_with_the_way_out():
    """Issue 23: excitation search, equations, design size and CSV reads are estimated first."""
    from linearity.dynamics import guard as G
    mem, sec = G.excitation_estimate(3, 5, 3)
    assert mem < 1e9 and 1 < sec < 3600  # the default run goes ahead (about 13 s per start measured)
    with pytest.raises(G.ResourceError, match="lower --harmonics or --starts, or add --force"):
        G.check_excitation(3, 100000, 3, force=False)
    G.check_excitation(3, 100000, 3, force=True)  # --force lifts it
    assert G.equations_estimate(5)[1] == pytest.approx(166, rel=0.01)
    with pytest.raises(G.ResourceError, match="--expand semi"):
        G.check_equations(200, force=False)
    with pytest.raises(G.ResourceError, match="200 in all"):
        G.check_design_size(1000, 0, force=False)
    G.check_csv_read("d.csv", 10 ** 6, max_memory=10 ** 9, force=False)
    with pytest.raises(G.ResourceError, match="reading data file d.csv"):
        G.check_csv_read("d.csv", 10 ** 9, max_memory=10 ** 9, force=False)
