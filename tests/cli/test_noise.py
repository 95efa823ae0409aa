"""Numerical noise is not printed as a value (docs/cli.md); ``--json`` keeps every digit."""
from __future__ import annotations

import json

from linearity.cli.main import main


def test_torque_index_cross_term_prints_zero_and_json_keeps_it(capsys):
    """UR5's velocity×gravity part of LE_τ is 0 analytically (odd in q̇); the quadrature gives
    ~1e-15 against ~1e3: the text prints 0, the JSON the computed number."""
    assert main(["index", "ur5", "--torque", "--amax", "5", "--json"]) == 0
    parts = json.loads(capsys.readouterr().out)["parts"]
    assert abs(parts["CG"]) < 1e-9 * parts["G"]
    assert main(["index", "ur5", "--torque", "--amax", "5"]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("by motion"))
    assert line.endswith("velocity×gravity 0")


def test_dynamics_with_payload_has_no_rounding_entries(capsys):
    assert main(["dynamics", "ur5", "--q", "0,-1,1,0,0,0", "--payload", "2@tool0:0,0,0.05"]) == 0
    out = capsys.readouterr().out
    assert "e-12" not in out and "e-13" not in out and "e-14" not in out and "e-15" not in out
