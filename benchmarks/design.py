"""Benchmark: IPOPT time for the ODTÜ-ASELSAN attachment design and for the UR5 counterweight
design (48 variables), target ≤ 2 s each; and for the UR5 springs + counterweights balancing
design (all starts and exchange rounds), target ≤ 5 s.  Q is built once (timed
separately); IPOPT gets exact Hessians from CasADi.

Kinematic designs (``[[lengths]]``): the whole ``solve`` (robot, the index as a polynomial in
the offsets from its exact builds, problem, all starts, exchange rounds), wall seconds and the
ratio to the same design with the lengths fixed (the reference workload, the fixed-length
file, measured in the same run): UR5's two-length designs ≤ 20 s each, the planar 3R ≤ 2 s.

Payload designs (docs/payload.md): the UR5 designs over its rated payload, fixed and adjustable
(``ur5_payload_fixed.toml``, ``ur5_payload_adjustable.toml``), timed whole — loading, the index,
every start and exchange round — in seconds and as a ratio to the reference workload measured
in the same run, the same pipeline on ``ur5_springs_nonadjacent.toml`` (no payload); target
≤ 30 s each.

Buildable designs (geometry limits, docs/springs.md): ``ur5_springs_buildable.toml`` and the
buildable payload designs, fixed and adjustable (1 kN and 1.2 kN), and Panda's two buildable payload
designs (``panda_payload_buildable_{fixed,adjustable}.toml``), timed whole in the same way (all starts and
exchange rounds, the final checks) against the same reference; target ≤ 30 s each.  Run only
them: ``python benchmarks/design.py --buildable``.

Catalogue designs (``planar_3r_catalogue.toml``, ``ur5_payload_catalogue_fixed.toml``,
``ur5_payload_catalogue_layout.toml``): the
whole pipeline with the part search, wall and CPU seconds against the same reference; target
≤ 15 s each (issue 29).  Run only them: ``python benchmarks/design.py --catalogue``.

Run: ``python benchmarks/design.py``.
"""
from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

from linearity.design import load_design
from linearity.design import solve as solve_pipeline
from linearity.design.solve import Solver, solve_design
from linearity.design.variables import build_problem
from linearity.index.le import LinearityIndex
from linearity.model.robot import load_robot

DESIGNS = Path(__file__).resolve().parent.parent / "studies" / "designs"


def bench(name: str, repeats: int = 3) -> dict:
    spec = load_design(DESIGNS / name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(spec.model, lock=spec.lock)
        t0 = time.perf_counter()
        ix = LinearityIndex(robot, **spec.index_options(robot))
        t_q = time.perf_counter() - t0
        t0 = time.perf_counter()
        pr = build_problem(spec, robot, ix)
        solver = Solver(pr)
        t_build = time.perf_counter() - t0
    per_start, iters = [], []
    for _ in range(repeats):
        o, _ = solver.run(pr.x0)
        per_start.append(o.time_s)
        iters.append(o.iterations)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = solve_pipeline(spec, robot=robot, index=ix) if spec.springs else solve_design(pr)
    t_all = time.perf_counter() - t0
    return {"design": name, "variables": pr.n_vars, "starts": len(res.starts), "Q_build_s": t_q,
            "problem_build_s": t_build, "ipopt_one_start_s": float(np.median(per_start)),
            "iterations": int(np.median(iters)), "ipopt_all_starts_s": t_all, "LE_before": res.le_before,
            "LE_after": res.le_after}


def bench_lengths(name: str, reference: str) -> dict:
    """Wall time of the whole solve of a lengths design and of its fixed-length reference."""
    out = {}
    for key, file in (("lengths", name), ("reference", reference)):
        spec = load_design(DESIGNS / file)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            res = solve_pipeline(spec)
            out[key] = {"s": time.perf_counter() - t0, "starts": len(res.starts), "LE": res.le_after}
    out["ratio"] = out["lengths"]["s"] / out["reference"]["s"]
    return out


LENGTH_DESIGNS = (("planar_3r_lengths.toml", "planar_3r_free.toml", 2.0),
                  ("planar_3r_lengths_moments.toml", "planar_3r_free.toml", 2.0),
                  ("ur5_lengths_counterweights.toml", "ur5_balance_counterweights.toml", 20.0),
                  ("ur5_lengths_springs.toml", "ur5_balance_springs.toml", 20.0))


def main_lengths() -> None:
    print(f"\n{'lengths design':34s} {'starts':>6s} {'wall (s)':>8s} {'reference':34s} {'ref (s)':>7s} "
          f"{'ratio':>6s} {'target':>7s}")
    for name, ref, target in LENGTH_DESIGNS:
        r = bench_lengths(name, ref)
        ok = "ok" if r["lengths"]["s"] <= target else "SLOW"
        print(f"{name:34s} {r['lengths']['starts']:6d} {r['lengths']['s']:8.2f} {ref:34s} "
              f"{r['reference']['s']:7.2f} {r['ratio']:6.2f} {ok:>4s} ≤ {target:g} s   LE {r['lengths']['LE']:.6g}")


def bench_whole(name: str, cpu: list | None = None) -> tuple[float, object]:
    """Wall time (s) of the whole design pipeline for one file (robot, index, all starts);
    ``cpu``: a list that gets the CPU seconds of this process too (the machine may be shared)."""
    from linearity.design import optimize
    t0, c0 = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = optimize(load_design(DESIGNS / name), plots=False)
    if cpu is not None:
        cpu.append(time.process_time() - c0)
    return time.perf_counter() - t0, run


def payload_table() -> None:
    ref, _ = bench_whole("ur5_springs_nonadjacent.toml")
    print(f"\n{'payload design':34s} {'wall (s)':>9s} {'ratio':>6s} {'target':>7s}  "
          f"(reference: ur5_springs_nonadjacent.toml, {ref:.2f} s)")
    for name in ("ur5_payload_fixed.toml", "ur5_payload_adjustable.toml"):
        t, run = bench_whole(name)
        pl = run.report["payload"]
        ok = "ok" if t <= 30.0 else "SLOW"
        print(f"{name:34s} {t:9.2f} {t / ref:6.2f} {ok:>7s}   expected LE {pl['LE_expected_before']:.6g} -> "
              f"{pl['LE_expected_after']:.6g} ({pl['reduction_pct']:.2f} % lower)")


BUILDABLE = ("ur5_springs_buildable.toml", "ur5_payload_buildable_fixed.toml",
             "ur5_payload_buildable_adjustable.toml", "ur5_payload_buildable_adjustable_force.toml",
             "panda_payload_buildable_fixed.toml", "panda_payload_buildable_adjustable.toml")


def buildable_table() -> None:
    """The UR5 and Panda buildable designs (geometry limits: docs/springs.md), timed whole — loading, the
    index, every start and exchange round, the report and its checks — against the reference
    workload (ur5_springs_nonadjacent.toml) measured in the same run; target ≤ 30 s each.

    Recorded on the shared 2-core machine (load 1.3–1.4), wall seconds before (d2fc8ae) → after
    the speed-up of issue 29 (the same results): ur5_springs_buildable 5.05 → 3.12,
    ur5_payload_buildable_fixed 4.65 → 2.20, …_adjustable 9.26 → 2.22, …_adjustable_force
    11.40 → 2.28, panda_payload_buildable_fixed 4.40 → 1.67, …_adjustable 7.63 → 1.74; the
    reference 1.07 → 0.55 s."""
    ref, _ = bench_whole("ur5_springs_nonadjacent.toml")
    print(f"\n{'buildable design':44s} {'wall (s)':>9s} {'ratio':>6s} {'target':>7s} {'rounds':>6s}  "
          f"(reference: ur5_springs_nonadjacent.toml, {ref:.2f} s)")
    from linearity._util.errors import InfeasibleDesignError
    for name in BUILDABLE:
        t0 = time.perf_counter()
        try:
            t, run = bench_whole(name)
        except InfeasibleDesignError as e:   # the corrected geometry (issue 28) may admit no design
            print(f"{name:44s} {time.perf_counter() - t0:9.2f} {'':6s} {'':>7s} {'':6s}  no feasible design: "
                  f"{str(e).split(': ', 2)[-1][:160]}")
            continue
        rep = run.report
        pl, lim = rep.get("payload"), rep["limits_check"]
        le = (f"expected LE {pl['LE_expected_before']:.6g} -> {pl['LE_expected_after']:.6g} "
              f"({pl['reduction_pct']:.2f} % lower; worst level "
              f"{min(lv['reduction_pct'] for lv in pl['levels']):.2f} %)" if pl else
              f"LE {rep['LE_before']:.6g} -> {rep['LE_after']:.6g} ({rep['reduction_pct']:.2f} % lower)")
        ok = "ok" if t <= 30.0 else "SLOW"
        print(f"{name:44s} {t:9.2f} {t / ref:6.2f} {ok:>7s} {lim['exchange'].get('rounds', 0):6d}  {le}; "
              f"{'buildable' if lim['all_hold'] else 'NOT buildable'}")


CATALOGUE = ("planar_3r_catalogue.toml", "ur5_payload_catalogue_fixed.toml", "ur5_payload_catalogue_layout.toml",
             "ur5_payload_catalogue_adjustable.toml")


def catalogue_table() -> None:
    """The catalogue designs (docs/springs.md, "Catalogue parts"), timed whole: the continuous
    solve, the part search, the re-solve with the rates fixed, the bom and the tolerances, in
    wall and CPU seconds and as a ratio to the reference workload (ur5_springs_nonadjacent.toml)
    measured in the same run; target ≤ 15 s wall each (issue 29).

    Recorded for ``ur5_payload_catalogue_fixed.toml`` on the 2-core machine shared with other
    jobs (old and new code run alternately; ranges over runs; CPU seconds include NumPy's
    second BLAS thread; the reference workload took 1.1–1.6 s before, 0.6 s after, as it
    shares the static-torque speed-up):

    ==========================  ==================  ==================
    run                         before (d2fc8ae)    after (issue 29)
    ==========================  ==================  ==================
    this table, in-process,     16.5 s wall,        3.6 s wall,
    load 0.9–1.6                15.8 s CPU          3.8 s CPU
    the same, load 2–4.5        14.9–19.2 s wall,   8.1–10.0 s wall,
                                14.5–14.6 s CPU     7.4–7.7 s CPU
    ``linearity optimize``,     13.2–20.4 s wall,   3.8–9.7 s wall,
    figures (user + sys)        16.1–16.8 s CPU     5.1–9.1 s CPU
    ==========================  ==================  ==================

    The same report to the last digit but the intended wording: the region checks of a spring
    (and of a pair) are kept by their inputs, so the re-solve with the parts' rates does not
    search them again; the dense search set's poses are kept; fixed-point springs skip the
    exchange step's quick search; coal is screened by a tighter bound; one bom entry serves
    the payload levels that share the spring; pulley_summary's generalized-force error and the
    static-torque features take one Pinocchio pass per configuration.

    The layout designs for the pulleys (the same machine, alone; reference 0.57 s):

    ======================================  ==========  =================================
    design                                  before      after (quick geometry search in
                                                        the continuous stage and in the
                                                        first exchange round)
    ======================================  ==========  =================================
    ``ur5_payload_catalogue_layout``        13.4 s      9.2 s
    ``ur5_payload_catalogue_adjustable``    57.7 s      36.3 s (target 15 s: missed; the
                                                        dense checks of 6 levels × 3
                                                        moving anchors)
    ======================================  ==========  ================================="""
    ref_cpu: list = []
    ref, _ = bench_whole("ur5_springs_nonadjacent.toml", ref_cpu)
    print(f"\n{'catalogue design':38s} {'wall (s)':>9s} {'CPU (s)':>8s} {'ratio':>6s} {'target':>7s}  "
          f"(reference: ur5_springs_nonadjacent.toml, {ref:.2f} s wall, {ref_cpu[0]:.2f} s CPU)")
    from linearity._util.errors import InfeasibleDesignError
    for name in CATALOGUE:
        t0 = time.perf_counter()
        cpu: list = []
        try:
            t, run = bench_whole(name, cpu)
        except InfeasibleDesignError as e:   # the corrected geometry (issue 28) may admit no design
            print(f"{name:38s} {time.perf_counter() - t0:9.2f} {'':>7s}  no feasible design: "
                  f"{str(e).split(': ', 2)[-1][:160]}")
            continue
        rep = run.report
        pl = rep.get("payload")
        le = (f"expected LE {pl['LE_expected_before']:.6g} -> {pl['LE_expected_after']:.6g} "
              f"({pl['reduction_pct']:.2f} % lower)" if pl else
              f"LE {rep['LE_before']:.6g} -> {rep['LE_after']:.6g} ({rep['reduction_pct']:.2f} % lower)")
        parts = ", ".join(f"{p['spring']} {p['chosen']['part']} × {p['chosen']['count']}" for p in rep["parts"])
        print(f"{name:38s} {t:9.2f} {cpu[0]:8.2f} {t / ref:6.2f} {'ok' if t <= 15.0 else 'SLOW':>7s}  {le}; "
              f"parts {parts}; {rep['added_mass_parts']:.3g} kg")


def main() -> None:
    print(f"{'design':34s} {'vars':>4s} {'starts':>6s} {'Q (s)':>7s} {'build (s)':>9s} "
          f"{'IPOPT 1 start (s)':>17s} {'iter':>5s} {'all starts (s)':>14s} {'target':>7s}")
    for name, target in (("odtu_aselsan_attachment.toml", 2.0), ("ur5_counterweights.toml", 2.0),
                         ("ur5_balance_both.toml", 5.0)):
        r = bench(name)
        ok = "ok" if r["ipopt_all_starts_s"] <= target else "SLOW"
        print(f"{r['design']:34s} {r['variables']:4d} {r['starts']:6d} {r['Q_build_s']:7.3f} "
              f"{r['problem_build_s']:9.3f} {r['ipopt_one_start_s']:17.4f} {r['iterations']:5d} "
              f"{r['ipopt_all_starts_s']:14.3f} {ok:>7s}   LE {r['LE_before']:.6g} -> {r['LE_after']:.6g}")
    main_lengths()
    payload_table()
    buildable_table()
    catalogue_table()


if __name__ == "__main__":
    import sys
    if "--buildable" in sys.argv[1:]:
        buildable_table()
    elif "--catalogue" in sys.argv[1:]:
        catalogue_table()
    else:
        main()
