"""Help for a newcomer: --version, a top-level help with examples and the docs path, a
description for every command and help text for every option."""
from __future__ import annotations

import argparse
import re

import pytest

from linearity.cli.main import build_parser, main


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert re.fullmatch(r"linearity \d+\.\d+\.\d+\S*\n", capsys.readouterr().out)


def test_top_level_help_has_three_examples_and_the_docs(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    examples = out.split("examples:", 1)[1]
    assert len([ln for ln in examples.splitlines() if ln.strip().startswith("linearity ")]) == 3
    assert "docs/" in out


def test_every_command_and_option_is_described():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert len(sub.choices) >= 12
    for name, cmd in sub.choices.items():
        assert cmd.description, name
        for act in cmd._actions:
            if act.option_strings and act.dest != "help":
                assert act.help, (name, act.option_strings)


def test_step_help_says_degrees(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "DEGREES for revolute joints" in out


@pytest.mark.parametrize("cmd", [["info", "odtu_aselsan"], ["index", "odtu_aselsan"]])
def test_consistency_warning_once_on_stderr(cmd, capsys):
    """ODTÜ-ASELSAN's published link 1 is inconsistent: said once, on stderr, not on stdout."""
    import warnings
    with warnings.catch_warnings():
        warnings.resetwarnings()
        assert main(cmd) == 0
    cap = capsys.readouterr()
    assert "not physically consistent" not in cap.out
    assert cap.err.count("link 'link1' is not physically consistent") == 1
