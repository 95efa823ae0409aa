"""Warnings (docs/cli.md): each distinct message once per command, as
``linearity: warning: …``, never with Python's source line."""
from __future__ import annotations

import warnings

from _support import DESIGNS

import linearity.cli.info as info_cmd
from linearity.cli.main import main


def _warns(args) -> int:
    for _ in range(3):
        warnings.warn("the same thing", UserWarning, stacklevel=1)
    warnings.warn("the same thing", RuntimeWarning, stacklevel=1)   # another call site and category
    warnings.warn("another\n  thing", UserWarning, stacklevel=1)
    return 0


def test_each_distinct_warning_once_in_the_toolkit_format(monkeypatch, capsys):
    monkeypatch.setattr(info_cmd, "run", _warns)
    assert main(["info", "planar_3r"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err == ["linearity: warning: the same thing", "linearity: warning: another thing"]


def test_optimize_says_the_inconsistent_link_once(tmp_path, capsys):
    """ODTÜ-ASELSAN's published link 1 is inconsistent: the model load, the design's variables
    and the report each said so (3 times); now the report says it, and stderr does not repeat it."""
    rc = main(["optimize", str(DESIGNS / "odtu_aselsan_attachment.toml"), "--out", str(tmp_path / "d"),
               "--no-plots", "--multistart", "1"])
    assert rc == 0
    cap = capsys.readouterr()
    said = (cap.out + cap.err).count("(0.0149184 + 0.0484055 < 0.0767847 kg·m²)")
    assert said == 1
    assert "warnings.warn" not in cap.err and ".py:" not in cap.err


def test_optimize_json_keeps_the_warning_on_stderr(tmp_path, capsys):
    rc = main(["optimize", str(DESIGNS / "odtu_aselsan_attachment.toml"), "--out", str(tmp_path / "d"),
               "--no-plots", "--multistart", "1", "--json"])
    assert rc == 0
    err = capsys.readouterr().err
    assert err.count("kg·m²)") == 1 and err.startswith("linearity: warning: link 1 (link1)")
