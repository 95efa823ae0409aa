"""Benchmarks for the symbolic dynamics and the exact Linearity Index.

Prints, for the 7-DOF Panda arm (fingers locked):
* the time to build H, C, G (each engine), and one evaluation of the CasADi H function next
  to ``pin.crba``;
* the time to build Q over the joint limits from a loaded robot (coefficients included);
  target ≤ 5 s;
* one LE-plus-gradient evaluation; target ≤ 50 µs;
* the Monte-Carlo error reached in the same time as the exact build;
* the torque index LE_τ: building Q_τ against building LE's Q from the same
  loaded dynamics (target ratio ≤ 1.5; best of 3, CPU time and wall time), its lazily built
  contributions, and one LE_τ-plus-gradient evaluation.

Run: ``python benchmarks/dynamics_index.py [--json]``.
"""
from __future__ import annotations

import argparse
import json
import time
import timeit
import warnings

import numpy as np

warnings.filterwarnings("ignore")

import linearity as L  # noqa: E402
from linearity._util.pin import HAVE_CPIN, pin  # noqa: E402
from linearity.dynamics import build_dynamics  # noqa: E402
from linearity.index.le import LinearityIndex  # noqa: E402
from linearity.testing.oracles import le_monte_carlo as monte_carlo  # noqa: E402
from linearity.index.torque import TorqueIndex  # noqa: E402


def per_call(fn, min_time=0.5) -> float:
    n, t = 1, 0.0
    while t < min_time:
        n *= 4
        t = timeit.timeit(fn, number=n)
    return min(timeit.repeat(fn, number=n, repeat=3)) / n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", default="panda")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    robot = L.load_robot(args.model)
    out: dict = {"model": robot.name, "n": robot.n}
    q = np.random.default_rng(0).uniform(robot.lower, robot.upper)
    m, d = robot.model, robot.model.createData()
    out["pin_crba_us"] = per_call(lambda: pin.crba(m, d, q)) * 1e6
    engines = ["regressor"] + (["casadi"] if HAVE_CPIN else [])
    for eng in engines:
        t0 = time.perf_counter()
        dyn = build_dynamics(robot, eng)
        dyn.H_fun, dyn.C_fun, dyn.G_fun  # built lazily: force them
        t_build = time.perf_counter() - t0
        t0 = time.perf_counter()
        build_dynamics(robot, eng, coefficients_from="self").coefficients
        t_coef = time.perf_counter() - t0
        Hf = dyn.H_fun
        pi = robot.pi
        nb = 1000
        Hm = Hf.map(nb)
        Qb = np.tile(q[:, None], (1, nb))
        Pb = np.tile(pi[:, None], (1, nb))
        out[eng] = {"build_HCG_s": t_build, "coefficients_from_own_functions_s": t_coef,
                    "H_eval_us": per_call(lambda: Hf(q, pi)) * 1e6,
                    "H_eval_batched_us": per_call(lambda: Hm(Qb, Pb)) / nb * 1e6}
        t0 = time.perf_counter()
        li = LinearityIndex(robot, dynamics=build_dynamics(robot, eng))
        out[eng]["build_Q_from_robot_s"] = time.perf_counter() - t0
        out[eng]["LE"] = li.value()
    f = li.function()
    pi = robot.pi
    out["LE_grad_eval_us"] = per_call(lambda: f(pi)) * 1e6
    t_budget = out[engines[0]]["build_Q_from_robot_s"]
    # Monte Carlo in the same time: calibrate the sample rate, then run that many samples
    t0 = time.perf_counter()
    monte_carlo(robot, 200, seed=1)
    rate = 200 / (time.perf_counter() - t0)
    n_mc = max(200, int(rate * t_budget))
    mc, se = monte_carlo(robot, n_mc, seed=2)
    out["monte_carlo"] = {"samples": n_mc, "estimate": mc, "standard_error": se,
                          "relative_error": abs(mc - out[engines[0]]["LE"]) / out[engines[0]]["LE"],
                          "relative_standard_error": se / mc}
    out["torque_index"] = torque_benchmark(robot, dyn)
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"{robot.name}: {robot.n} joints")
    print(f"pin.crba                      {out['pin_crba_us']:10.2f} µs")
    for eng in engines:
        e = out[eng]
        print(f"[{eng}] build H, C, G           {e['build_HCG_s']:10.3f} s   (exact coefficients sampled "
              f"from its own functions: {e['coefficients_from_own_functions_s']:.3f} s)")
        print(f"[{eng}] one H_fun evaluation     {e['H_eval_us']:10.2f} µs from Python "
              f"({e['H_eval_batched_us']:.2f} µs each in a batch of 1000, without Python's call overhead)")
        print(f"[{eng}] build Q from the robot   {e['build_Q_from_robot_s']:10.3f} s   (target ≤ 5 s)   LE = {e['LE']:.10g}")
    print(f"LE + gradient evaluation      {out['LE_grad_eval_us']:10.2f} µs   (target ≤ 50 µs)")
    mcd = out["monte_carlo"]
    print(f"Monte Carlo in the same {t_budget:.2f} s: {mcd['samples']} samples, relative standard error "
          f"{mcd['relative_standard_error']:.2e} (actual error {mcd['relative_error']:.2e}); the exact "
          f"index has rounding error only")
    ti = out["torque_index"]
    print(f"[torque] build Q (LE) from loaded dynamics   {ti['build_Q_le_s']:8.3f} s wall, "
          f"{ti['build_Q_le_cpu_s']:.3f} s CPU")
    print(f"[torque] build Q_τ (LE_τ), same dynamics     {ti['build_Q_tau_s']:8.3f} s wall, "
          f"{ti['build_Q_tau_cpu_s']:.3f} s CPU   ratio {ti['ratio_wall']:.2f} wall, {ti['ratio_cpu']:.2f} CPU "
          f"(target ≤ 1.5)")
    print(f"[torque] contributions (built on first use)  {ti['contributions_s']:8.3f} s")
    print(f"[torque] LE_τ + gradient evaluation          {ti['grad_eval_us']:8.2f} µs   "
          f"LE_τ = {ti['LE_tau']:.6g} N²·m² (amax {ti['amax']:g}, vmax = URDF limits)")


def torque_benchmark(robot, dyn, amax: float = 5.0, repeat: int = 3) -> dict:
    """Build Q and Q_τ from the same loaded dynamics, interleaved, best of ``repeat``."""
    dyn.coefficients
    LinearityIndex(robot, dynamics=dyn)            # warm caches (transforms) for both
    wall = {"le": [], "tau": []}
    cpu = {"le": [], "tau": []}
    for _ in range(repeat):
        for key, make in (("le", lambda: LinearityIndex(robot, dynamics=dyn)),
                          ("tau", lambda: TorqueIndex(robot, amax=amax, dynamics=dyn))):
            t0, c0 = time.perf_counter(), time.process_time()
            ix = make()
            wall[key].append(time.perf_counter() - t0)
            cpu[key].append(time.process_time() - c0)
    t0 = time.perf_counter()
    ix.contributions()
    t_contrib = time.perf_counter() - t0
    f = ix.function()
    pi = robot.pi
    return {"build_Q_le_s": min(wall["le"]), "build_Q_tau_s": min(wall["tau"]),
            "build_Q_le_cpu_s": min(cpu["le"]), "build_Q_tau_cpu_s": min(cpu["tau"]),
            "ratio_wall": min(wall["tau"]) / min(wall["le"]), "ratio_cpu": min(cpu["tau"]) / min(cpu["le"]),
            "contributions_s": t_contrib, "grad_eval_us": per_call(lambda: f(pi)) * 1e6,
            "LE_tau": ix.value(), "amax": amax}


if __name__ == "__main__":
    main()
