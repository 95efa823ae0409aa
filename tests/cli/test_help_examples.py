"""Every subcommand's ``--help`` ends with two or three examples; each is a line of the README
or the docs, as written, and runs (the run is slow: each is a real command)."""
from __future__ import annotations

import argparse
import re
import shlex

import pytest
from _support import ROOT

from linearity.cli._examples import EXAMPLES
from linearity.cli.main import COMMANDS, build_parser, main


def _docs_commands() -> set[str]:
    """Every ``linearity …`` line of the README and the docs (bash blocks), without its comment."""
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), ROOT / "models" / "README.md",
             ROOT / "studies" / "designs" / "README.md"]
    lines = set()
    for page in pages:
        for block in re.findall(r"^[ \t]*```bash\n(.*?)^[ \t]*```", page.read_text(encoding="utf-8"), flags=re.S | re.M):
            for ln in block.splitlines():
                if ln.strip().startswith("linearity "):
                    lines.add(re.sub(r"\s+#.*$", "", ln.strip()))
    return lines


def _help(cmd: str, capsys) -> str:
    with pytest.raises(SystemExit):
        main([cmd, "--help"])
    return capsys.readouterr().out


@pytest.mark.parametrize("cmd", COMMANDS)
def test_help_ends_with_examples_from_the_docs(cmd, capsys):
    examples = EXAMPLES[cmd]
    assert 2 <= len(examples) <= 3
    tail = _help(cmd, capsys).rstrip("\n").splitlines()[-len(examples):]
    assert [ln.strip() for ln in tail] == list(examples)     # the last lines, unwrapped
    docs = _docs_commands()
    missing = [ex for ex in examples if ex not in docs]
    assert not missing, f"not a README/docs line: {missing}"


def test_every_command_has_examples():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert set(sub.choices) == set(EXAMPLES)
    for name, p in sub.choices.items():
        assert p.epilog and p.epilog.startswith("examples"), name
        assert 2 <= len(EXAMPLES[name]) <= 3, name


#: examples that read what an earlier docs line wrote (none today): run after it
_ALL = [(cmd, ex) for cmd in COMMANDS for ex in EXAMPLES[cmd]]


@pytest.mark.slow
@pytest.mark.parametrize("cmd,example", _ALL, ids=[f"{c}-{k}" for c, k in
                                                   ((c, i) for c in COMMANDS for i in range(len(EXAMPLES[c])))])
def test_help_example_runs(cmd, example, tmp_path, monkeypatch, capsys):
    """In a scratch folder with the checkout's models/ and studies/: exit 0, outputs only in out/."""
    for d in ("models", "studies"):
        (tmp_path / d).symlink_to(ROOT / d, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    argv = shlex.split(example)[1:]
    assert main(argv) == 0, capsys.readouterr().err.strip().splitlines()[-1:]
    assert {p.name for p in tmp_path.iterdir()} <= {"models", "studies", "out"}
