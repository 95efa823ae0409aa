"""Benchmarks: the exact Linearity Index at scale (factored integration).

Prints, in seconds and as ratios to a fixed reference workload measured in the same run
(20 000 products of 10×10 matrices in a Python loop — the pair sweep's kind of work):

* panda exact LE (Q, b, c) from a loaded robot — target ≤ 0.3 s (before: 1.6–2.9 s);
* LE + gradient, one call from Python, panda — target ≤ 15 µs (before: 30–56 µs);
* 10- and 20-joint random chains, exact LE — targets ≤ 10 s / 1 GB and ≤ 60 s / 2 GB
  (before: MemoryError / impossible); memory is the peak resident size of a fresh process
  minus its size before the build;
* baxter, grippers locked (15 joints, a tree) — target ≤ 5 s (before: refused);
* ``dynamics`` at one q of a 30-joint chain — target ≤ 1 s (before: MemoryError);
* a scaling table N = 2…20 with the fitted growth exponent (t ∝ N^k).

Run: ``python benchmarks/scale.py [--json] [--quick]``.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import timeit
import warnings

import numpy as np

warnings.filterwarnings("ignore")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests"))

import linearity as L  # noqa: E402
from linearity.index.le import LinearityIndex  # noqa: E402


def reference() -> float:
    """Seconds of the fixed reference workload (best of 3)."""
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(10, 10)), rng.normal(size=(10, 10))

    def work():
        x = a
        for _ in range(20000):
            x = (x @ b) * 0.1
        return x
    return min(timeit.repeat(work, number=1, repeat=3))


def per_call(fn, min_time=0.3) -> float:
    n, t = 1, 0.0
    while t < min_time:
        n *= 4
        t = timeit.timeit(fn, number=n)
    return min(timeit.repeat(fn, number=n, repeat=3)) / n


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def _peak_mb() -> float:
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def case(spec: str) -> dict:
    """One build in this process: ``chain:N`` or ``baxter``; seconds and memory."""
    from chains import random_chain
    robot = random_chain(int(spec.split(":")[1]), int(spec.split(":")[1]), prismatic_prob=0.2) \
        if spec.startswith("chain:") else L.load_robot(spec)
    base = _rss_mb()
    t0 = time.perf_counter()
    li = LinearityIndex(robot, engine="regressor")
    dt = time.perf_counter() - t0
    return {"case": spec, "n": robot.n, "seconds": dt, "memory_MB": _peak_mb() - base, "LE": li.value()}


def in_subprocess(spec: str) -> dict:
    out = subprocess.run([sys.executable, __file__, "--case", spec], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": ROOT}, timeout=600)
    if out.returncode:
        return {"case": spec, "error": out.stderr.strip().splitlines()[-1:]}
    return json.loads(out.stdout)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--quick", action="store_true", help="scaling table up to N = 12 only")
    ap.add_argument("--case", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case:
        print(json.dumps(case(args.case)))
        return
    ref = reference()
    out: dict = {"reference_s": ref}
    # panda from a loaded robot
    panda = L.load_robot("panda")
    t = min(timeit.repeat(lambda: LinearityIndex(panda), number=1, repeat=3))
    out["panda_build_s"] = t
    li = LinearityIndex(panda)
    pi = panda.pi
    out["panda_le_grad_us"] = per_call(lambda: li.value_and_gradient(pi)) * 1e6
    fun = li.function()
    out["panda_le_grad_casadi_us"] = per_call(lambda: fun(pi)) * 1e6
    # big chains and baxter in fresh processes (peak memory)
    for spec in ("chain:10", "chain:20", "baxter"):
        out[spec] = in_subprocess(spec)
    # dynamics at one q of a 30-joint chain
    from chains import random_chain

    from linearity.dynamics import build_dynamics
    r30 = random_chain(30, 30, prismatic_prob=0.2)
    q = np.random.default_rng(0).uniform(r30.lower, r30.upper)
    t0 = time.perf_counter()
    dyn = build_dynamics(r30)
    dyn.H(q), dyn.C(q), dyn.G(q)
    out["dynamics_30_s"] = time.perf_counter() - t0
    # scaling table
    rows = []
    for n in range(2, (13 if args.quick else 21)):
        r = random_chain(100 + n, n, prismatic_prob=0.2)
        t0 = time.perf_counter()
        LinearityIndex(r, engine="regressor")
        rows.append((n, time.perf_counter() - t0))
    out["scaling"] = rows
    ns = np.array([n for n, _ in rows if n >= 6], float)
    ts = np.array([t for n, t in rows if n >= 6])
    out["growth_exponent"] = float(np.polyfit(np.log(ns), np.log(ts), 1)[0])
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"reference workload (20 000 10×10 products)  {ref:8.4f} s")
    def line(label, s, target, before):
        print(f"{label:44s} {s:10.4g} s  {s / ref:8.2f} × ref   target {target:>10s}   before {before}")
    line("panda exact LE (Q, b, c), loaded robot", out["panda_build_s"], "≤ 0.3 s", "1.6–2.9 s")
    us = out["panda_le_grad_us"]
    print(f"{'panda LE + gradient, one call (numpy)':44s} {us:10.3g} µs {us * 1e-6 / ref:8.2e} × ref   "
          f"target {'≤ 15 µs':>10s}   before 30–56 µs  (CasADi Function: {out['panda_le_grad_casadi_us']:.3g} µs)")
    for spec, target, mem, before in (("chain:10", "≤ 10 s", "≤ 1 GB", "MemoryError"),
                                      ("chain:20", "≤ 60 s", "≤ 2 GB", "impossible"),
                                      ("baxter", "≤ 5 s", "", "refused")):
        c = out[spec]
        if "error" in c:
            print(f"{spec}: failed: {c['error']}")
            continue
        line(f"{spec} ({c['n']} joints) exact LE", c["seconds"], target, before)
        print(f"{'':44s} {c['memory_MB']:10.4g} MB peak above start   {mem}")
    line("dynamics at one q, 30-joint chain", out["dynamics_30_s"], "≤ 1 s", "MemoryError")
    print("\nscaling (random chains, exact LE build):")
    print("   N   seconds   × ref")
    for n, t in rows:
        print(f"  {n:2d}  {t:8.4f}  {t / ref:6.2f}")
    print(f"fitted growth (N ≥ 6): t ∝ N^{out['growth_exponent']:.2f}   (before: ×6.8 per joint)")


if __name__ == "__main__":
    main()
