"""``--jobs``, ``--scheduler`` and ``--force``: the options of commands that run many
independent tasks (sweep points, design starts).  See ``docs/parallel.md``."""
from __future__ import annotations

import argparse

from .._util.parallel import MIN_TASK_S


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {v}")
    return v


def add_parallel_args(p: argparse.ArgumentParser, what: str) -> None:
    """Register ``--jobs N``, ``--scheduler ADDRESS`` and ``--force`` for ``what`` (e.g. "points")."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--jobs", type=_positive_int, default=1, metavar="N",
                   help=f"run the {what} on N local processes (default 1: in this process); "
                        "the results are those of the serial run, in the same order")
    g.add_argument("--scheduler", metavar="ADDRESS",
                   help=f"run the {what} on an existing Dask cluster, e.g. tcp://host:8786 "
                        "(needs the 'dask' extra)")
    if "--force" not in p._option_string_actions:  # sweep has it from the simulation options too
        p.add_argument("--force", action="store_true",
                       help=f"run more {what} than the documented caps (see docs/parallel.md, docs/simulate.md)")


def parallel_text(stats: dict | None) -> str:
    """One line on a parallel run (docs/parallel.md): workers, tasks and batch size, the
    speed-up against the serial loop and the overhead per task; empty for a serial run.  When
    the work was too short to pay for the workers it ran serially, and the line says so."""
    if not stats:
        return ""
    lines = []
    if stats.get("serial_maps"):
        asked = "the Dask cluster" if stats.get("asked") == "dask" else "the local processes"
        lines.append(f"parallel: not used for {stats['serial_items']} items: about {stats['estimate_s']:.2g} s "
                     f"of work in all, too little to pay for {asked} (docs/parallel.md), so they ran "
                     "serially in this process")
    sp = stats.get("speedup")
    if stats["mode"] != "serial" and sp is not None:
        where = f"{stats['workers']} Dask worker threads" if stats["mode"] == "dask" else \
            f"{stats['workers']} local processes"
        lines.append(f"parallel: {stats['items']} items on {where} in {stats['tasks']} tasks of up to "
                     f"{stats['batch']} (the first one or two in this process); {stats['work_s']:.3g} s of work "
                     f"in {stats['wall_s']:.3g} s: {sp:.2f}x the serial loop; overhead "
                     f"{1e3 * stats['overhead_per_task_s']:.3g} ms per task")
        if stats["tasks"] and sp < 1.2 and stats["work_s"] / stats["tasks"] < MIN_TASK_S:
            lines.append(f"parallel: tasks of {1e3 * stats['work_s'] / stats['tasks']:.3g} ms on average, "
                         f"under {1e3 * MIN_TASK_S:g} ms: the overhead eats the gain; fewer workers or "
                         "a serial run will be as fast")
    return "\n".join(lines)
