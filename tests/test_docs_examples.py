"""The docs run as written: every ``linearity …`` line in the README tour and in the docs'
bash blocks runs in a temporary copy of the checkout (errors.md's error examples aside), and
every TOML and CSV example in the docs is read by the toolkit's own loaders."""
from __future__ import annotations

import contextlib
import os
import re
import shutil
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest
from _support import ROOT
from _support.cli_fork import ForkedCli, bash_words, can_fork

DOC_PAGES = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "studies" / "designs" / "README.md",
                                                    ROOT / "models" / "README.md"]
#: pages whose bash blocks are not run: errors.md shows commands that fail on purpose
NOT_RUN = {"errors.md"}


def _blocks(text: str, lang: str) -> list[str]:
    return [textwrap.dedent(b) for b in re.findall(rf"^[ \t]*```{lang}\n(.*?)^[ \t]*```", text,
                                                   flags=re.S | re.M)]


def _linearity_lines(text: str) -> list[str]:
    return [ln.strip() for b in _blocks(text, "bash") for ln in b.splitlines()
            if ln.strip().startswith("linearity ")]


def _readme_tour() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    tour = text.split("## A short tour", 1)[1].split("\n## ", 1)[0]
    return _linearity_lines(tour)


def _readme_setup_job() -> str:
    """The ``linearity …`` part of the README's first set-up command (the main job)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    setup = text.split("## Set up", 1)[1].split("\n## ", 1)[0]
    first = _blocks(setup, "bash")[0].strip()
    return "linearity " + first.split("&& linearity ", 1)[1]


def _checkout_copy(dest: Path) -> Path:
    """The checkout's files as git sees them (tracked and new, not ignored), as a fresh clone
    of the working tree would have them."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT,
                           capture_output=True, check=True).stdout.decode().split("\0")
    for rel in filter(None, files):
        src = ROOT / rel
        if src.is_file() and not rel.startswith(("out/", ".venv/")):
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    return dest


def _files_outside_out(cwd: Path) -> dict[str, int]:
    """Every file of ``cwd`` outside ``out/`` (bytecode caches aside), with its mtime in ns."""
    found = {}
    for folder, dirs, files in os.walk(cwd):
        if Path(folder) == cwd:
            dirs[:] = [d for d in dirs if d != "out"]
        dirs[:] = [d for d in dirs if d not in ("__pycache__", ".pytest_cache")]
        for f in files:
            path = os.path.join(folder, f)
            found[os.path.relpath(path, cwd)] = os.lstat(path).st_mtime_ns
    return found


def _written_outside_out(before: dict[str, int], cwd: Path) -> list[str]:
    """Files created or changed outside ``out/`` since ``before``."""
    after = _files_outside_out(cwd)
    return sorted(f for f, t in after.items() if before.get(f) != t)


def _run_lines(lines: list[str], cwd: Path, timeout: float = 900) -> None:
    """Each line, in order, in ``cwd``: the first (the set-up job) through bash and the
    ``linearity`` script; the rest as written, each in its own process forked from one with
    the toolkit imported (``_support/cli_fork.py``: bash's words, the script's entry point),
    or through bash where forking is not available or the line is not one simple command.
    A line that writes a file outside ``cwd/out/`` fails (docs/cli.md: outputs go under out/)."""
    env = dict(os.environ, MPLBACKEND="Agg",
               PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", ""))
    with contextlib.ExitStack() as stack:
        forks = stack.enter_context(ForkedCli(env, timeout)) if can_fork() and len(lines) > 1 else None
        for k, line in enumerate(lines):
            before = _files_outside_out(cwd)
            argv = bash_words(line, cwd, env) if forks and k else None
            if argv is not None:
                out, err = cwd.parent / "docs_line.out", cwd.parent / "docs_line.err"   # beside the copy
                rc = forks.run(argv, cwd, out, err)
                stderr = err.read_text(errors="replace")
            else:
                p = subprocess.run(["bash", "-c", line], cwd=cwd, env=env, capture_output=True,
                                   text=True, timeout=timeout, stdin=subprocess.DEVNULL)
                rc, stderr = p.returncode, p.stderr
            last = (stderr.strip().splitlines() or [""])[-1]
            assert rc == 0, f"{line}\n  exit {rc}: {last}"
            stray = _written_outside_out(before, cwd)
            assert not stray, f"{line}\n  wrote outside out/: {', '.join(stray[:5])}"


def test_the_tour_and_the_docs_have_commands():
    """The extraction below finds what it should (a test of the tests)."""
    tour = _readme_tour()
    assert len(tour) >= 15 and tour[0].startswith("linearity info")
    assert _readme_setup_job().startswith("linearity optimize studies/designs/")
    assert any(_linearity_lines(p.read_text(encoding="utf-8")) for p in DOC_PAGES)


def _command(line: str) -> str:
    """A docs line without its trailing ``# comment`` (no docs command quotes a ``#``)."""
    return re.sub(r"\s+#.*$", "", line).strip()


def _docs_lines_beyond_the_tour() -> list[str]:
    """Every ``linearity …`` line of the docs' bash blocks, page by page, except those that
    are, command for command, the set-up job or a tour line: the tour test runs those (in order,
    with what they need before them), so they are not run twice."""
    done = {_command(ln) for ln in [_readme_setup_job()] + _readme_tour()}
    lines = [ln for page in DOC_PAGES if page.name not in NOT_RUN
             for ln in _linearity_lines(page.read_text(encoding="utf-8"))]
    return [ln for ln in lines if _command(ln) not in done]


@pytest.mark.slow
def test_readme_tour_runs_as_written(tmp_path):
    """The set-up job, then every tour line in order, in a copy of the checkout."""
    work = _checkout_copy(tmp_path / "clone")
    _run_lines([_readme_setup_job()] + _readme_tour(), work)


@pytest.mark.slow
def test_docs_commands_run_as_written(tmp_path):
    """Every docs line the tour test does not run, page by page, in a copy of the checkout
    where the README's set-up job has made its design folder."""
    work = _checkout_copy(tmp_path / "clone")
    _run_lines([_readme_setup_job()] + _docs_lines_beyond_the_tour(), work)


def _numbers_close(a, b) -> bool:
    """Two JSON values equal, numbers to 1e-12 relative."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_numbers_close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_numbers_close, a, b))
    if isinstance(a, float) or isinstance(b, float):
        return a == pytest.approx(b, rel=1e-12, abs=1e-300)
    return a == b


@pytest.mark.skipif(not can_fork(), reason="forking is the fast path on Linux only")
def test_a_forked_line_behaves_as_the_script(tmp_path):
    """The fast path of ``_run_lines`` against the installed script through bash: the same
    words (quotes, globs), exit status, last stderr line and JSON output."""
    import json
    (tmp_path / "a.toml").write_text("")
    env = dict(os.environ, MPLBACKEND="Agg",
               PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", ""))
    assert bash_words('linearity index planar_3r --region "*,-pi/2:pi/2,*"  # a # comment', tmp_path, env) \
        == ["index", "planar_3r", "--region", "*,-pi/2:pi/2,*"]
    assert bash_words("linearity info *.toml", tmp_path, env) == ["info", "a.toml"]
    assert bash_words("linearity info ur5 | head", tmp_path, env) is None
    assert bash_words("linearity info ur5 && linearity info ur5", tmp_path, env) is None
    lines = ['linearity index planar_3r --region "*,-pi/2:pi/2,*" --json',
             "linearity dynamics ur5 --q 0,-1,1,0,0,0 --payload 2@tool0:0,0,0.05 --json",
             "linearity index no_such_robot"]
    with ForkedCli(env) as forks:
        for line in lines:
            script = subprocess.run(["bash", "-c", line], cwd=tmp_path, env=env, capture_output=True,
                                    text=True, stdin=subprocess.DEVNULL, timeout=300)
            rc = forks.run(bash_words(line, tmp_path, env), tmp_path, tmp_path / "o", tmp_path / "e")
            out, err = (tmp_path / "o").read_text(), (tmp_path / "e").read_text()
            assert rc == script.returncode and rc in (0, 2), line
            assert err.strip().splitlines()[-1:] == script.stderr.strip().splitlines()[-1:], line
            if rc == 0:
                assert _numbers_close(json.loads(out), json.loads(script.stdout)), line
            else:
                assert "no_such_robot" in err and not out


def test_docs_lines_left_to_the_tour_are_tour_lines():
    """The split above leaves nothing out: each docs line is run by one of the two tests."""
    tour = {_command(ln) for ln in [_readme_setup_job()] + _readme_tour()}
    beyond = set(_docs_lines_beyond_the_tour())
    for page in DOC_PAGES:
        if page.name not in NOT_RUN:
            for ln in _linearity_lines(page.read_text(encoding="utf-8")):
                assert ln in beyond or _command(ln) in tour, ln
    assert len(beyond) >= 20


# ------------------------------------------------------------------ TOML and CSV examples
def _examples(lang: str) -> list[tuple[str, str]]:
    return [(f"{p.relative_to(ROOT)}#{k}", b) for p in DOC_PAGES
            for k, b in enumerate(_blocks(p.read_text(encoding="utf-8"), lang))]


def _load_toml_example(name: str, text: str) -> None:
    """Load a TOML example with the loader of its kind: a design file (or a design fragment,
    on the robot its numbers are for), a ``--springs`` file, an ``--actuators`` file."""
    from linearity.design.spec import parse_design
    from linearity.model.actuators import load_actuators
    from linearity.model.robot import load_robot
    from linearity.model.springs import check_springs, load_springs

    data = tomllib.loads(text)
    if "spring" in data:
        check_springs(load_robot("ur5"), load_springs(data))
    elif "joint" in data or "defaults" in data:
        robot = load_robot("odtu_aselsan")
        act = _load_actuators_text(text, robot, load_actuators)
        assert len(act.gear) == robot.n
    else:
        if "model" not in data:
            data["model"] = "ur5" if "springs" in data else "odtu_aselsan"
            data.setdefault("links", [{"link": 2, "free": ["mass"], "mass": [1, 20]}])
        parse_design(data, source=name, base=ROOT / "studies" / "designs")


def _load_actuators_text(text: str, robot, loader):
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "act.toml"
        p.write_text(text, encoding="utf-8")
        return loader(p, robot.joint_names)


@pytest.mark.parametrize("name,text", _examples("toml"), ids=[n for n, _ in _examples("toml")])
def test_docs_toml_examples_load(name, text, recwarn):
    _load_toml_example(name, text)


@pytest.mark.parametrize("name,text", _examples("csv"), ids=[n for n, _ in _examples("csv")])
def test_docs_csv_examples_read(name, text, tmp_path):
    from linearity.identification import read_csv
    p = tmp_path / "example.csv"
    p.write_text(text, encoding="utf-8")
    n = len([h for h in text.split("\n", 1)[0].split(",") if re.fullmatch(r"q\d+", h.strip())])
    m = read_csv(p, n)
    assert m.n_samples == len(text.strip().splitlines()) - 1 and m.n_joints == n


def test_every_docs_example_kind_is_checked():
    """TOML and CSV examples exist and are all collected (none silently skipped)."""
    assert len(_examples("toml")) >= 6 and len(_examples("csv")) >= 1


def test_dir_of_the_front_door_is_clean():
    """``dir(linearity)``: the catalogue, not the module's own imports."""
    import linearity
    names = [n for n in dir(linearity) if not n.startswith("_")]
    assert not {"Any", "sys", "importlib", "TYPE_CHECKING", "annotations", "np"} & set(names)


def test_a_write_outside_out_is_found(tmp_path):
    """The tour check above (a test of the tests): a new or changed file outside ``out/`` is
    reported, one under ``out/`` or in a bytecode cache is not."""
    (tmp_path / "kept.txt").write_text("a")
    (tmp_path / "out").mkdir()
    before = _files_outside_out(tmp_path)
    (tmp_path / "out" / "fine.png").write_text("x")
    (tmp_path / "__pycache__").mkdir()
    (tmp_path / "__pycache__" / "m.pyc").write_text("x")
    assert _written_outside_out(before, tmp_path) == []
    (tmp_path / "eq.py").write_text("x")
    os.utime(tmp_path / "kept.txt", ns=(1, 1))
    assert _written_outside_out(before, tmp_path) == ["eq.py", "kept.txt"]
