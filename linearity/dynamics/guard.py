"""Estimates of memory and time before builds that grow with the number of joints, and a
refusal (one line, :class:`ResourceError`) beyond the limit instead of a MemoryError.

The limit defaults to half of the machine's physical memory (``/proc/meminfo`` MemTotal, or
``os.sysconf``); ``max_memory`` (bytes; the CLI's ``--max-memory 4G``) overrides it.

Estimates (calibrated on random chains, see ``benchmarks/scale.py``):

* the exact index (:mod:`linearity.index.gram`): its memory is dominated by one mean vector
  (10N+1 numbers) per entry, O(N⁴) in all; its time grows like N³ (pair sweeps over O(N³)
  C terms, each over at most the tree depth);
* an engine's own coefficients sampled on the exact grid (``coefficients_from="self"``,
  the LD engine): 5^depth grid points per link, the only exponential build left.
"""
from __future__ import annotations

import os
import re

from .._util.errors import UserError


class ResourceError(UserError):
    """A build would exceed the memory limit; the message gives the estimate and the way out."""


def machine_memory() -> int:
    """Physical memory in bytes."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - exotic platforms
        return 8 * 1024 ** 3


def default_limit() -> int:
    """Half of the machine's memory (bytes)."""
    return machine_memory() // 2


#: The largest --max-memory accepted (bytes).
MAX_MEMORY = 1024 ** 5

_UNITS = {"": 1, "B": 1, "K": 1024, "KB": 1024, "M": 1024 ** 2, "MB": 1024 ** 2,
          "G": 1024 ** 3, "GB": 1024 ** 3, "T": 1024 ** 4, "TB": 1024 ** 4}


def parse_memory(text: str | float | None) -> int | None:
    """``"4G"``, ``"500M"``, ``"2.5GB"``, ``"1e9"`` → bytes (None passes through)."""
    if text is None:
        return None
    if isinstance(text, (int, float)):
        v = float(text)
    else:
        m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z]*)\s*", str(text))
        if not m or m.group(2).upper() not in _UNITS:
            raise UserError(f"--max-memory '{text}' is not a size; give e.g. 4G, 500M or 2.5GB")
        v = float(m.group(1)) * _UNITS[m.group(2).upper()]
    if not v > 0:
        raise UserError(f"--max-memory must be positive, got {text}")
    if not v <= MAX_MEMORY:
        raise UserError(f"--max-memory {text} is more than {fmt_bytes(MAX_MEMORY)}; give e.g. 4G")
    return int(v)


def fmt_bytes(b: float) -> str:
    for unit, s in (("PB", 1024 ** 5), ("TB", 1024 ** 4), ("GB", 1024 ** 3), ("MB", 1024 ** 2), ("kB", 1024)):
        if b >= s:
            return f"{b / s:.3g} {unit}"
    return f"{b:.0f} B"


def fmt_seconds(t: float) -> str:
    if t < 120:
        return f"{t:.2g} s"
    if t < 7200:
        return f"{t / 60:.3g} min"
    if t < 2 * 86400:
        return f"{t / 3600:.3g} h"
    return f"{t / 86400:.3g} days"


def _depths(robot) -> list[int]:
    model = robot.model
    return [len(model.supports[k + 1]) - 1 for k in range(robot.n)]


def index_estimate(robot) -> tuple[float, float]:
    """(bytes, seconds) of the exact index build (factored integration).

    Memory: one mean vector of 10N+1 numbers per entry (N + N² + N²(N+1)/2 entries), ~1 kB
    of items and term headers per entry, a few copies of the (10N+1)² result, 30 MB of
    working arrays.  Time: ~2.5e-4 s · N² · depth (measured: 1.2 s for a 20-joint chain)."""
    n = robot.n
    depth = max(_depths(robot))
    entries = n + n * n + n * n * (n + 1) // 2
    ncols = 10 * n + 1
    mem = 8.0 * entries * ncols + 1000.0 * entries + 8.0 * 6 * ncols * ncols + 30e6
    sec = 2.5e-4 * n * n * depth + 0.02
    return mem, sec


def dense_sampling_estimate(robot) -> tuple[float, float]:
    """(bytes, seconds) of sampling an engine's own functions on the exact grids."""
    n = robot.n
    kinds = robot.joint_types
    model = robot.model
    peak, total, pts = 0.0, 0.0, 0.0
    for k in range(n):
        sup = [s - 1 for s in model.supports[k + 1][1:]]
        h = 1.0
        for d in sup[1:]:
            h *= 5 if kinds[d] == "revolute" else 3
        g = 1.0
        for d in sup:
            g *= 3 if kinds[d] == "revolute" else 2
        peak = max(peak, 8.0 * 10 * n * n * h * 3, 8.0 * 30 * n * g * 3)
        total += 8.0 * 10 * h * len(sup) ** 2 + 8.0 * 30 * g * len(sup)
        pts += h + g
    return peak + total + 50e6, pts * (2e-6 * n * n + 2e-5)


def _refuse(what: str, mem: float, sec: float, limit: int, hint: str) -> None:
    raise ResourceError(f"{what} needs about {fmt_bytes(mem)} and {fmt_seconds(sec)}, over the limit of "
                        f"{fmt_bytes(limit)}; {hint}, or raise the limit with --max-memory")


def check_index_build(robot, dynamics, max_memory: float | None = None) -> tuple[float, float]:
    """Refuse (:class:`ResourceError`) an index build estimated above the memory limit."""
    limit = default_limit() if max_memory is None else int(max_memory)
    mem, sec = index_estimate(robot)
    if mem > limit:
        _refuse(f"the exact Linearity Index of {robot.name} ({robot.n} joints)", mem, sec, limit,
                "lock joints (--lock)")
    if dynamics is not None and dynamics.coefficients_from == "self":
        check_dense_sampling(robot, limit)
    return mem, sec


def check_dense_sampling(robot, max_memory: float | None = None) -> tuple[float, float]:
    limit = default_limit() if max_memory is None else int(max_memory)
    mem, sec = dense_sampling_estimate(robot)
    if mem > limit:
        _refuse(f"sampling the engine's own functions for {robot.name} ({robot.n} joints) on the "
                "exact grid", mem, sec, limit, "use the default coefficients (Pinocchio kinematics), "
                "lock joints (--lock)")
    return mem, sec


# ---------------------------------------------------------------------- work estimates
#: Estimated seconds above which a request is refused without ``--force``.
MAX_WORK_SECONDS = 3600.0


def _forced(force: bool | None) -> bool:
    if force is not None:
        return force
    from .._util.run import forced
    return forced()


def _refuse_work(what: str, mem: float, sec: float, limit: float, hint: str, force: bool | None) -> None:
    if _forced(force):
        return
    if mem > limit or sec > MAX_WORK_SECONDS:
        over = (f"over the memory limit of {fmt_bytes(limit)}" if mem > limit
                else f"over the cap of {fmt_seconds(MAX_WORK_SECONDS)}")
        raise ResourceError(f"{what} needs about {fmt_bytes(mem)} and {fmt_seconds(sec)}, {over}; "
                            f"{hint}, or add --force")


def excitation_estimate(n: int, harmonics: int, starts: int, n_eval: int = 50, n_check: int = 200,
                        maxiter: int = 80) -> tuple[float, float]:
    """(bytes, seconds) of the Fourier excitation search (SLSQP over n(2L+1) coefficients with
    6·n_check·n linear constraints, finite-difference gradients, ``n_eval`` regressor samples
    per objective).  Time calibrated on planar_3r (13 s per start for L = 5) and puma560."""
    nvar = float(n) * (2 * harmonics + 1) + 1
    m = 6.0 * n_check * n
    mem = 8.0 * (4 * m * nvar + 4 * nvar * nvar + 3 * m * nvar) + 50e6
    sec = float(starts) * maxiter * nvar * n_eval * 1e-5 * n ** 2.5
    return mem, sec


def check_excitation(n: int, harmonics: int, starts: int, max_memory: float | None = None,
                     force: bool | None = None, **kw) -> tuple[float, float]:
    """Refuse a Fourier excitation search estimated above the memory limit or an hour."""
    limit = default_limit() if max_memory is None else int(max_memory)
    mem, sec = excitation_estimate(n, harmonics, starts, **kw)
    _refuse_work(f"the excitation search ({harmonics} harmonics × {starts} starts, {n} joints)", mem, sec,
                 limit, "lower --harmonics or --starts", force)
    return mem, sec


def equations_estimate(n: int, level: str = "full") -> tuple[float, float]:
    """(bytes, seconds) of the closed-form derivation of ``n`` joints: the symbolic expansion
    grows about 5.5× per joint fully multiplied out (3 joints 5 s, 5 joints 170 s on a spatial
    chain), about 3× per joint in LD terms."""
    g, c = (5.5, 1.0) if level == "full" else (3.0, 0.5)
    sec = c * g ** max(n - 2, 0)
    return 150e6 + 2e4 * sec, sec


def check_equations(n: int, level: str = "full", force: bool | None = None) -> tuple[float, float]:
    mem, sec = equations_estimate(n, level)
    _refuse_work(f"the closed-form equations of {n} joints (--expand {level})", mem, sec, default_limit(),
                 "lock joints (--lock)" + (" or use --expand semi" if level == "full" else ""), force)
    return mem, sec


#: Most springs plus bolt-on bodies in one design (each adds variables and terms to the index).
MAX_DESIGN_ITEMS = 200


def check_design_size(springs: int, bodies: int, force: bool | None = None) -> None:
    """Refuse a design with more than :data:`MAX_DESIGN_ITEMS` springs and bodies."""
    if springs + bodies > MAX_DESIGN_ITEMS and not _forced(force):
        raise ResourceError(f"the design has {springs} springs and {bodies} bodies, more than "
                            f"{MAX_DESIGN_ITEMS} in all: every one adds variables to the solve and terms "
                            "to the index (minutes each at this size); split the design, or add --force")


def check_csv_read(path, size: int, max_memory: float | None = None, force: bool | None = None) -> None:
    """Refuse reading a CSV file whose parsed rows are estimated above the memory limit: about
    60 bytes per field once split into Python strings, a field every 10 bytes or so."""
    limit = default_limit() if max_memory is None else int(max_memory)
    mem = 8.0 * size + 30e6
    sec = size / 20e6
    _refuse_work(f"reading data file {path} ({fmt_bytes(size)})", mem, sec, limit,
                 "give fewer rows (resample the data)", force)


def npz_bytes(raw: bytes, path) -> int:
    """The bytes the arrays of the ``.npz`` archive ``raw`` take once loaded, from the
    ``.npy`` headers of its members alone (nothing is inflated); :class:`UserError` for an
    archive that is not one, or a member that is not a plain numeric ``.npy`` array."""
    import io
    import math
    import zipfile

    import numpy as np
    total = 0
    try:
        with zipfile.ZipFile(io.BytesIO(raw)) as z:
            for info in z.infolist():
                with z.open(info) as f:
                    version = np.lib.format.read_magic(f)
                    if version == (1, 0):
                        shape, _, dtype = np.lib.format.read_array_header_1_0(f, max_header_size=10_000)
                    else:
                        shape, _, dtype = np.lib.format.read_array_header_2_0(f, max_header_size=10_000)
                if dtype.hasobject:
                    raise UserError(f"data file {path}: array {info.filename} holds Python objects; "
                                        "save numbers only (allow_pickle is never used)")
                total += math.prod(shape) * dtype.itemsize
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as e:
        raise UserError(f"cannot read {path} as a NumPy .npz file: {e}") from None
    return total


def check_npz_read(path, raw: bytes, max_memory: float | None = None, force: bool | None = None) -> None:
    """Refuse loading an ``.npz`` whose arrays, estimated from their headers (:func:`npz_bytes`),
    exceed the memory limit: the arrays, their columns and the float copies, about 4× their size."""
    limit = default_limit() if max_memory is None else int(max_memory)
    size = npz_bytes(raw, path)
    _refuse_work(f"loading data file {path} ({fmt_bytes(len(raw))} holding {fmt_bytes(size)} of arrays)",
                 4.0 * size + 30e6, size / 200e6, limit, "give fewer samples", force)
