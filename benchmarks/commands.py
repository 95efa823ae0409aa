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
regression.  Prints the median over ``--repeat`` runs (identify: once); ``--json`` for
machine output; ``--skip-identify`` for a quick run.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINEARITY = [sys.executable, "-m", "linearity"]


def _wall(cmd: list[str], cwd: Path) -> float:
    env = dict(os.environ, MPLBACKEND="Agg")
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-identify", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="linearity-bench-"))
    try:
        ref = statistics.median(_wall([sys.executable, "-c", "import numpy, pinocchio"], work)
                                for _ in range(args.repeat))
        cases = [("index ur5", LINEARITY + ["index", "ur5"], 1.0, args.repeat)]
        out = work / "ur5_springs"
        design = str(ROOT / "studies" / "designs" / "ur5_springs_nonadjacent.toml")
        cases.insert(0, ("optimize ur5_springs_nonadjacent", LINEARITY + ["optimize", design, "--out", str(out)],
                         1.5, args.repeat))
        if not args.skip_identify:
            cases.append(("identify panda --simulate", LINEARITY + ["identify", "panda", "--simulate"], 60.0, 1))
        rows = []
        for name, cmd, target, reps in cases:
            times = []
            for _ in range(reps):
                shutil.rmtree(out, ignore_errors=True)
                times.append(_wall(cmd, work))
            med = statistics.median(times)
            rows.append({"command": name, "wall_s": med, "ratio_to_reference": med / ref,
                         "target_s": target, "pass": med <= target})
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if args.json:
        print(json.dumps({"reference_s": ref, "reference": "python -c 'import numpy, pinocchio'",
                          "rows": rows}, indent=2))
    else:
        print(f"reference (python -c 'import numpy, pinocchio'): {ref:.3f} s")
        for r in rows:
            print(f"{r['command']:36s} {r['wall_s']:8.2f} s  {r['ratio_to_reference']:7.2f} × reference  "
                  f"target ≤ {r['target_s']:g} s: {'PASS' if r['pass'] else 'FAIL'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
