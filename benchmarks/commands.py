#!/usr/bin/env python
"""End-to-end wall time of three commands a newcomer runs, as separate processes (imports
included), against the laptop targets:

* ``linearity identify panda --simulate`` (defaults)                     ≤ 60 s
* ``linearity optimize studies/designs/ur5_springs_nonadjacent.toml --out DIR`` (URDF,
  springs file, report and PNGs)                                         ≤ 1.5 s
* ``linearity index ur5``                                                ≤ 1.0 s

The reference workload, measured in the same run, is a process that imports numpy and
Pinocchio and does nothing else (``python -c "import numpy, pinocchio"``): every ratio is
``seconds / reference``, so a busy or slow machine shows as a larger reference, not as a
regression.  The load average is printed with the results (the machine may be shared).

Each command runs from a copy of the package, twice over:

* **first run**: the copy has no bytecode and none is written (``PYTHONDONTWRITEBYTECODE``),
  so every run compiles the package's modules, as the first run after ``pip install -e .`` does;
* **repeat run**: the copy's modules are compiled first (``compileall``), as a later run
  finds them.

No result is cached between runs either way.  The installed dependencies are used as they
are; a warning says when numpy has no compiled bytecode (an install with bytecode writing
off: every run then compiles numpy and matplotlib too, about 1 s; ``python -m compileall``
on the environment fixes it).  Prints the median and the minimum over ``--repeat`` runs (identify:
once), the CPU seconds of all processes of a run, and whether each target is met by the
median of the first run; ``--json`` for machine output; ``--skip-identify`` for a quick run.
"""
from __future__ import annotations

import argparse
import compileall
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINEARITY = [sys.executable, "-m", "linearity"]
REFERENCE = [sys.executable, "-c", "import numpy, pinocchio"]


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _wall(cmd: list[str], cwd: Path, env: dict) -> tuple[float, float]:
    """(wall seconds, CPU seconds of the process and its children)."""
    c0, t0 = _children_cpu(), time.perf_counter()
    subprocess.run(cmd, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0, _children_cpu() - c0


def _copy_package(dest: Path) -> Path:
    """``linearity/`` and ``models/`` without bytecode, in ``dest`` (the commands run there)."""
    skip = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(ROOT / "linearity", dest / "linearity", ignore=skip)
    shutil.copytree(ROOT / "models", dest / "models", ignore=skip)
    return dest


def _without_bytecode() -> list[str]:
    """The dependencies installed without compiled bytecode (``__pycache__`` next to their
    ``__init__.py``): each run compiles their modules again while bytecode writing is off."""
    import importlib.util
    missing = []
    for name in ("numpy", "matplotlib", "casadi", "scipy"):
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.origin and not (Path(spec.origin).parent / "__pycache__").is_dir():
            missing.append(name)
    return missing


def _stats(samples: list[tuple[float, float]]) -> dict:
    walls = [w for w, _ in samples]
    return {"median_s": statistics.median(walls), "min_s": min(walls),
            "cpu_s": statistics.median(c for _, c in samples), "runs": len(walls)}


def _cases(args, out: Path) -> list[tuple[str, list[str], float, int]]:
    design = str(ROOT / "studies" / "designs" / "ur5_springs_nonadjacent.toml")
    cases = [("optimize ur5_springs_nonadjacent", LINEARITY + ["optimize", design, "--out", str(out)], 1.5,
              args.repeat),
             ("index ur5", LINEARITY + ["index", "ur5"], 1.0, args.repeat)]
    if not args.skip_identify:
        cases.append(("identify panda --simulate", LINEARITY + ["identify", "panda", "--simulate"], 60.0, 1))
    return cases


def measure(args) -> dict:
    work = Path(tempfile.mkdtemp(prefix="linearity-bench-"))
    base = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}   # the environment is left as it is
    base["MPLBACKEND"] = "Agg"
    first_env = dict(base, PYTHONDONTWRITEBYTECODE="1")
    try:
        cold = _copy_package(work / "cold")     # never gets bytecode
        warm = _copy_package(work / "warm")
        compileall.compile_dir(str(warm / "linearity"), quiet=1)
        out = work / "out"
        load = [os.getloadavg()[0]]
        refs: list[tuple[float, float]] = []
        rows = []
        for name, cmd, target, reps in _cases(args, out):
            shutil.rmtree(out, ignore_errors=True)
            _wall(cmd, warm, base)             # untimed: caches of the libraries (fonts, models)
            first, repeat = [], []
            for _ in range(reps):               # interleaved, so that a load change hits all alike
                refs.append(_wall(REFERENCE, work, base))
                for samples, cwd, env in ((first, cold, first_env), (repeat, warm, base)):
                    shutil.rmtree(out, ignore_errors=True)
                    samples.append(_wall(cmd, cwd, env))
            rows.append({"command": name, "target_s": target, "first_run": _stats(first),
                         "repeat_run": _stats(repeat)})
        load.append(os.getloadavg()[0])
    finally:
        shutil.rmtree(work, ignore_errors=True)
    ref = _stats(refs)
    for r in rows:
        for k in ("first_run", "repeat_run"):
            r[k]["ratio_to_reference"] = r[k]["median_s"] / ref["median_s"]
        r["pass"] = r["first_run"]["median_s"] <= r["target_s"]
    return {"reference": "python -c 'import numpy, pinocchio'", "reference_s": ref, "rows": rows,
            "load_average_1min": {"start": load[0], "end": load[-1]}, "cpus": os.cpu_count(),
            "without_bytecode": _without_bytecode(), "bytecode_writing": not os.environ.get("PYTHONDONTWRITEBYTECODE")}


def report_text(res: dict) -> str:
    ref = res["reference_s"]
    lines = [f"reference (python -c 'import numpy, pinocchio'): median {ref['median_s']:.3f} s, "
             f"min {ref['min_s']:.3f} s; load average {res['load_average_1min']['start']:.2f} → "
             f"{res['load_average_1min']['end']:.2f} on {res['cpus']} CPUs"]
    if res["without_bytecode"]:
        lines.append(f"warning: {', '.join(res['without_bytecode'])} installed without compiled bytecode"
                     + (" and bytecode writing is off (PYTHONDONTWRITEBYTECODE)" if not res["bytecode_writing"] else "")
                     + ": every run compiles their modules (numpy ~0.2 s, matplotlib ~1 s of CPU); a pip install "
                     "compiles them once, as python -m compileall -q on the environment's site-packages does")
    lines.append(f"{'command':34s} {'run':7s} {'median':>8s} {'min':>7s} {'CPU':>7s} {'× ref':>7s}  target")
    for r in res["rows"]:
        for k, label in (("first_run", "first"), ("repeat_run", "repeat")):
            s = r[k]
            verdict = ""
            if k == "first_run":
                verdict = f"≤ {r['target_s']:g} s: {'PASS' if r['pass'] else 'FAIL'}"
            lines.append(f"{r['command'] if k == 'first_run' else '':34s} {label:7s} {s['median_s']:7.2f}s "
                         f"{s['min_s']:6.2f}s {s['cpu_s']:6.2f}s {s['ratio_to_reference']:7.2f}  {verdict}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-identify", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    res = measure(args)
    print(json.dumps(res, indent=2) if args.json else report_text(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
