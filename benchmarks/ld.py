"""Benchmark: derive H, C, G of a general 6R arm with ALL parameters symbolic (LD engine).

Every twist, length, offset, the 60 inertial parameters and gravity are symbols.  Each level
runs in its own child process (so that peak memory is that level's alone), with a time cap
and an address-space cap; ``full`` expansion of a general 6R is expected to hit a cap.

Prints, per level: wall time (s), peak resident memory (MB, ``resource.getrusage``), term
count.  Target: ``semi`` ≤ 120 s.

    python benchmarks/ld.py [--joints 6] [--levels semi,none,full] [--timeout 300] [--mem-gb 6] [--json]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time


def child(level: str, n: int, mem_gb: float) -> None:
    resource.setrlimit(resource.RLIMIT_AS, (int(mem_gb * 2 ** 30), int(mem_gb * 2 ** 30)))
    from linearity.dynamics.ld.chain import general_chain
    from linearity.dynamics.ld.lagrange import derive
    t0 = time.perf_counter()
    ch = general_chain("R" * n)
    eq = derive(ch, "semi" if level == "full" else level)
    t_semi = time.perf_counter() - t0
    out = {"level": level, "derive_s": t_semi}
    if level == "full":
        def progress(msg):
            print(json.dumps({"progress": msg, "t": time.perf_counter() - t0}), flush=True)
        eq = eq.to_full(progress)
    out["seconds"] = time.perf_counter() - t0
    out["terms"] = eq.term_count()
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    out["timings"] = eq.timings
    print(json.dumps(out), flush=True)


def run_level(level: str, n: int, timeout: float, mem_gb: float) -> dict:
    cmd = [sys.executable, os.path.abspath(__file__), "--child", level, "--joints", str(n),
           "--mem-gb", str(mem_gb)]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        stages = [json.loads(ln) for ln in out.splitlines() if ln.strip().startswith("{")]
        return {"level": level, "status": f"timeout after {timeout:g} s",
                "last_progress": stages[-1] if stages else None, "stages": stages}
    lines = [ln for ln in p.stdout.splitlines() if ln.strip()]
    if p.returncode != 0 or not lines or "terms" not in lines[-1]:
        err = (p.stderr.strip().splitlines() or ["?"])[-1]
        return {"level": level, "status": f"failed (exit {p.returncode}): {err}",
                "seconds": time.perf_counter() - t0,
                "last_progress": json.loads(lines[-1]) if lines else None}
    r = json.loads(lines[-1])
    r["status"] = "ok"
    return r


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--joints", type=int, default=6)
    ap.add_argument("--levels", default="semi,none,full")
    ap.add_argument("--timeout", type=float, default=300.0, help="cap per level, s (default 300)")
    ap.add_argument("--mem-gb", type=float, default=6.0, help="address-space cap per level (default 6 GB)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(args.child, args.joints, args.mem_gb)
        return 0
    results = [run_level(lv.strip(), args.joints, args.timeout, args.mem_gb) for lv in args.levels.split(",")]
    if args.json:
        json.dump({"joints": args.joints, "results": results}, sys.stdout, indent=2)
        print()
        return 0
    print(f"LD engine, general {args.joints}R arm, all parameters symbolic (target: semi <= 120 s)")
    for r in results:
        if r["status"] == "ok":
            print(f"  {r['level']:5s}  {r['seconds']:8.1f} s  peak RSS {r['peak_rss_mb']:8.0f} MB  "
                  f"{r['terms']:>10,d} terms  (H {r['timings']['H']:.1f} s, C {r['timings']['C']:.1f} s, "
                  f"G {r['timings']['G']:.1f} s" + (f", full expansion {r['timings']['full']:.1f} s" if 'full' in r['timings'] else "") + ")")
        else:
            lp = r.get("last_progress")
            print(f"  {r['level']:5s}  {r['status']}" + (f"; last: {lp['progress']} at {lp['t']:.0f} s" if lp else ""))
            for st in r.get("stages", []):
                print(f"         {st['t']:8.1f} s  {st['progress']}")
    semi = [r for r in results if r["level"] == "semi" and r["status"] == "ok"]
    if semi:
        print(f"  semi target 120 s: {'met' if semi[0]['seconds'] <= 120 else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
