"""One command language (docs/cli.md): every subcommand spells an option of the same meaning
the same way; an old spelling is a :class:`DeprecatedAlias` that still works, with a note."""
from __future__ import annotations

import argparse

import pytest

from linearity.cli._common import DeprecatedAlias
from linearity.cli.main import build_parser, main

#: the canonical spellings (docs/cli.md) and the metavar each must carry
CANONICAL = {"--duration": ("T",), "--out": ("DIR",), "--output": ("FILE", "FILE.xml", "FILE.png|FILE.html"),
             "--csv": ("FILE", "FILE.csv"), "--plot": ("FILE", "FILE.png")}
#: spellings that mean one of the above: only as deprecated aliases
SYNONYMS = {"--time", "--t-final", "--length", "--run-time", "--save-data", "--save", "--write", "--mjcf",
            "--outdir", "--out-dir", "--output-dir", "--dir", "--folder", "--outfile", "--output-file",
            "--file", "--data-out", "--table", "--figure", "--fig", "--png", "--image", "--chart", "-O"}
#: options whose name says "output" but that are not a file or folder name (flags, formats)
NOT_OUTPUTS = {"--no-plots", "--html", "--json", "--format", "--no-meshes"}
#: old spellings kept for one release: (command, old) → new
DEPRECATED = {("simulate", "--time"): "--duration", ("sweep", "--time"): "--duration",
              ("export", "--mjcf"): "--output", ("view", "--out"): "--output",
              ("identify", "--save-data"): "--csv"}
_OUTPUT_WORDS = {"out", "output", "outfile", "outdir", "save", "write", "plot", "plots", "csv", "fig", "figure",
                 "png", "dump", "export", "mjcf", "file", "dir"}


def _commands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _options():
    for name, cmd in _commands().items():
        for act in cmd._actions:
            for flag in act.option_strings:
                yield name, flag, act


def test_no_new_synonym():
    """A synonym of a canonical option, or any new output-like option, fails here: add it to
    docs/cli.md's vocabulary (or as a deprecated alias) first."""
    bad = []
    for name, flag, act in _options():
        if isinstance(act, DeprecatedAlias):
            assert DEPRECATED.get((name, flag)) == act.new, (name, flag, act.new)
            continue
        if flag in SYNONYMS:
            bad.append(f"{name} {flag}: a synonym; use {DEPRECATED.get((name, flag), 'the canonical name')}")
        elif flag in CANONICAL and act.metavar not in CANONICAL[flag]:
            bad.append(f"{name} {flag} takes {act.metavar}, not {CANONICAL[flag]}")
        elif flag.startswith("--") and flag not in CANONICAL and flag not in NOT_OUTPUTS \
                and _OUTPUT_WORDS & set(flag[2:].split("-")):
            bad.append(f"{name} {flag}: an output option outside the vocabulary (docs/cli.md)")
    assert not bad, bad


def test_output_always_has_the_short_o():
    for name, flag, act in _options():
        if flag == "--output" and not isinstance(act, DeprecatedAlias):
            assert "-o" in act.option_strings, name


def test_deprecated_aliases_are_listed_and_documented():
    from _support import ROOT
    page = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    found = {(n, f) for n, f, a in _options() if isinstance(a, DeprecatedAlias)}
    assert {("simulate", "--time"), ("sweep", "--time"), ("export", "--mjcf"), ("view", "--out")} <= found
    for _, old in found:
        assert f"`{old}`" in page, old


def test_run_length_is_duration_everywhere():
    has = {n for n, f, a in _options() if f == "--duration" and not isinstance(a, DeprecatedAlias)}
    assert {"simulate", "sweep", "identify"} <= has


def test_a_deprecated_spelling_works_with_one_note(capsys):
    """``--time`` is ``--duration`` with a one-line note; the run's numbers are the same."""
    import json
    base = ["simulate", "planar_3r", "--kp", "1,1,1", "--kv", "1,1,1", "--json"]
    assert main(base + ["--time", "0.2"]) == 0
    old = capsys.readouterr()
    assert main(base + ["--duration", "0.2"]) == 0
    new = capsys.readouterr()
    assert old.err.strip().splitlines() == ["linearity: note: --time is deprecated; use --duration"]
    assert "deprecated" not in new.err
    assert json.loads(old.out)["PI"] == pytest.approx(json.loads(new.out)["PI"], rel=1e-12)


def test_deprecated_alias_is_hidden_from_help(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    out = capsys.readouterr().out
    assert "--duration" in out and "--time " not in out


def test_export_needs_an_output(capsys):
    assert main(["export", "planar_3r"]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == \
        "linearity: error: export needs -o/--output FILE.xml: the MJCF file to write"


@pytest.mark.parametrize("value", ["0", "-1", "-3"])
@pytest.mark.parametrize("cmd", [["sweep", "planar_3r", "--param", "M3", "--values", "1,2",
                                  "--kp", "1,1,1", "--kv", "1,1,1"], ["optimize", "x.toml"]])
def test_jobs_below_one_is_one_line(cmd, value, capsys):
    with pytest.raises(SystemExit) as e:
        main(cmd + ["--jobs", value])
    assert e.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert "--jobs" in last and "positive" in last and value in last
