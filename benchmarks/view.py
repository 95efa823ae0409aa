"""Benchmark: ``linearity view panda --out X.png`` with the URDF's visual meshes (target ≤ 3 s,
wall time of the whole command in a fresh process, as a user runs it), the same to an HTML
page, and the time ``optimize --html`` adds: :func:`write_html_report` on the ODTÜ attachment
design (target ≤ 2 s).  Reference workload in the same run: a fresh process that only imports
the toolkit and loads panda (``python -c "load_robot('panda')"``).

Run: ``python benchmarks/view.py``.
"""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _wall(cmd: list[str], repeats: int) -> tuple[float, float]:
    """Median wall time and median CPU time (user + sys of the child) in seconds.  On a shared,
    loaded machine the wall time is several times the CPU time; both are printed."""
    import resource

    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    ts, cs = [], []
    for _ in range(repeats):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env, cwd=ROOT)
        ts.append(time.perf_counter() - t0)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cs.append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
    return statistics.median(ts), statistics.median(cs)


def main(repeats: int = 3) -> None:
    py = sys.executable
    with tempfile.TemporaryDirectory() as tmp:
        ref = _wall([py, "-c", "from linearity.model.robot import load_robot; load_robot('panda')"], repeats)
        png = _wall([py, "-m", "linearity", "view", "panda", "--out", f"{tmp}/p.png"], repeats)
        html = _wall([py, "-m", "linearity", "view", "panda", "--out", f"{tmp}/p.html"], repeats)
        size = Path(f"{tmp}/p.html").stat().st_size
        print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        print(f"reference (fresh process, import + load panda): wall {ref[0]:.2f} s, cpu {ref[1]:.2f} s")
        print(f"view panda -> PNG  (meshes): wall {png[0]:.2f} s, cpu {png[1]:.2f} s  = {png[0] / ref[0]:.2f} x "
              f"reference (wall)   (target <= 3 s)")
        print(f"view panda -> HTML (meshes): wall {html[0]:.2f} s, cpu {html[1]:.2f} s  = {html[0] / ref[0]:.2f} x "
              f"reference (wall)   page {size / 1e3:.0f} kB")
        ref = ref[0]

        import linearity.design as D
        from linearity.cli._common import jsonable
        from linearity.design import load_design
        from linearity.design.report import report_dict
        from linearity.present.view.design_report import write_html_report

        spec = load_design(ROOT / "studies" / "designs" / "odtu_aselsan_attachment.toml")
        spec.multistart = 1
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            res = D.optimize(spec).result
            rep = jsonable(report_dict(res))
            t_opt = time.perf_counter() - t0
            ts = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                write_html_report(rep, res.problem.robot, res.robot_after, Path(tmp) / "report.html", spec=spec)
                ts.append(time.perf_counter() - t0)
        t_html = statistics.median(ts)
        print(f"ODTÜ attachment design, 1 start: solve + report dict {t_opt:.2f} s")
        print(f"write_html_report: {t_html:.3f} s  = {t_html / ref:.2f} x reference   (target: adds <= 2 s)")


if __name__ == "__main__":
    main()
