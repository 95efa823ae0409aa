"""Measurement logs read and written: CSV, whitespace-separated text and NumPy ``.npz``,
torques from motor currents or voltages (:func:`read_csv`, :func:`write_csv`).

CSV format (:func:`read_csv`): a header row, then numbers; columns ``t, q1 … qN`` and one of

* ``tau1 … tauN`` — joint torques (``τ1`` is accepted too);
* ``i1 … iN`` — motor currents (A); then τ_k = gear_k · k_t,k · i_k;
* ``u1 … uN`` — voltage across a shunt resistor (V), the report's set-up (ch. 4.2: a 4.7 Ω
  resistor in each motor line): i_k = u_k / R, then as above;
* ``volt1 … voltN`` — motor terminal voltages (V) of DC motors with winding resistance R_k and
  back-EMF constant k_e,k (motor side): i_k = (V_k − k_e,k·G_k·q̇_k)/R_k, then as above; q̇ from
  the ``dq`` columns when given, else from the positions (zero-phase low-pass at the default
  cut-off and central differences).

Optional ``dq1 … dqN`` and ``ddq1 … ddqN`` (measured rates and accelerations) are used when
both families are present; otherwise both are estimated from q.  Other spellings are read too
(:data:`COLUMN_ALIASES`: ``t_s``, ``qdot1``, ``qddot1`` as written by ``simulate --csv``).  The
same columns may come as whitespace-separated text (a header line, ``#`` optional) or as a
NumPy ``.npz`` (one array per column, or (M, N) arrays ``q``, ``tau`` …).
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .._util.errors import UserError
from .._util.inputs import per_joint
from .data import (
    DEFAULT_MAX_GAP,
    DataError,
    Measurements,
    check_times,
    default_cutoff,
    is_uniform,
    lowpass,
    uniform_step,
)

#: The report's shunt resistor (Ω), ch. 4.2.
REPORT_SHUNT_OHM = 4.7
#: Other spellings of the column names (``simulate --csv`` writes ``t_s``, ``qdot``, ``qddot``).
COLUMN_ALIASES = {"t_s": "t", "time": "t", "qdot": "dq", "qddot": "ddq", "qd": "dq", "qdd": "ddq",
                  "torque": "tau"}
#: 2-D arrays accepted in ``.npz`` files, expanded to columns ``name1 … nameN``.
NPZ_FAMILIES = ("q", "dq", "ddq", "tau", "i", "u", "volt", "qdot", "qddot")


#: UR RTDE recorder names (0-based joint index) → the reader's families.
RTDE_FAMILIES = {"actual_q": "q", "actual_qd": "dq", "actual_current": "i", "target_moment": "tau"}


def canonical_column(name: str) -> str:
    """A column name as the reader uses it: stripped, lower case, ``τ`` → ``tau``,
    :data:`COLUMN_ALIASES` applied to the name or to its stem before the joint number, and
    UR RTDE names (``timestamp``, ``actual_q_0`` …, :data:`RTDE_FAMILIES`) to 1-based ones."""
    h = name.strip().lower().replace("τ", "tau")
    if h == "timestamp":
        return "t"
    stem, _, idx = h.rpartition("_")
    if stem in RTDE_FAMILIES and idx.isascii() and idx.isdigit():
        return f"{RTDE_FAMILIES[stem]}{int(idx) + 1}"
    if h in COLUMN_ALIASES:
        return COLUMN_ALIASES[h]
    stem = h.rstrip("0123456789")
    digits = h[len(stem):]
    if digits and digits.isascii() and stem in COLUMN_ALIASES:
        return COLUMN_ALIASES[stem] + digits
    return h


def parse_columns(spec: str) -> list[str]:
    """A ``--columns`` map → one name per file column: comma items ``name`` (``t``, ``q1``),
    ``stemA:B`` (``q1:6`` = q1 … q6) or ``skip[:K]`` (K columns ignored)."""
    out: list[str] = []
    for raw in spec.split(","):
        item = raw.strip().lower()
        if not item:
            raise DataError(f"--columns {spec!r}: an empty item; the form is e.g. t,q1:6,dq1:6,i1:6,skip:12")
        name, colon, count = item.partition(":")
        if name == "skip":
            k = int(count) if count.isascii() and count.isdigit() else (1 if not colon else -1)
            if k < 1:
                raise DataError(f"--columns {spec!r}: 'skip:{count}' needs a whole number of columns >= 1")
            out += ["skip"] * k
            continue
        if not colon:
            out.append(name)
            continue
        stem = name.rstrip("0123456789")
        first = name[len(stem):]
        if not (stem and first.isascii() and first.isdigit() and count.isascii() and count.isdigit()
                and int(count) >= int(first)):
            raise DataError(f"--columns {spec!r}: '{item}' is not of the form stemA:B (e.g. q1:6)")
        out += [f"{stem}{k}" for k in range(int(first), int(count) + 1)]
    named = [c for c in out if c != "skip"]
    dup = sorted({c for c in named if named.count(c) > 1})
    if dup:
        raise DataError(f"--columns {spec!r} names {', '.join(dup)} twice")
    return out


def _is_number_row(cells: list[str]) -> bool:
    try:
        [float(c) for c in cells if c.strip()]
    except ValueError:
        return False
    return bool(cells)


def _cells_to_numbers(header: list[str], body: list[list[str]], row_no: np.ndarray,
                      path: Path, notes: list[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) floats from text cells and the row numbers kept; an empty cell or
    ``nan`` is NaN (missing).  A short or long last row (a logger cut off) is dropped, with a
    note in ``notes``; such a row elsewhere is an error."""
    if body and len(body[-1]) != len(header) and len(body) > 1:
        if notes is not None:
            notes.append(f"{path}: dropped the last row {row_no[-1]} ({len(body[-1])} fields, "
                         f"the others have {len(header)}): a cut-off line")
        body, row_no = body[:-1], row_no[:-1]
    for r, row in enumerate(body):
        if len(row) != len(header):
            raise DataError(f"{path}: row {row_no[r]} has {len(row)} fields, the header has "
                            f"{len(header)}")
    joined = "".join("".join(row) for row in body)
    ascii_only = joined.isascii() and "_" not in joined
    if ascii_only:  # numpy's float() takes '１', '٣' and '1_0' too: only plain ASCII goes fast
        try:
            return np.array(body, dtype=float).reshape(len(body), len(header)), row_no
        except ValueError:
            pass
    data = np.empty((len(body), len(header)))
    for r, row in enumerate(body):
        for c, cell in enumerate(row):
            s = cell.strip()
            try:
                if not s.isascii() or "_" in s:  # ASCII decimal digits only
                    raise ValueError
                data[r, c] = float(s) if s else np.nan
            except ValueError:
                raise DataError(f"{path}: row {row_no[r]}, column '{header[c]}': '{s}' is "
                                "not a number") from None
    return data, row_no


def _split_rows(path: Path, lines: list[tuple[int, str]]) -> list[list[str]]:
    """The fields of each line: comma-separated (the first line has a comma) or whitespace."""
    if "," in lines[0][1]:
        try:
            return list(csv.reader([ln for _, ln in lines]))
        except csv.Error as e:  # a field over csv.field_size_limit(), a NUL byte
            raise DataError(f"data file {path} is not a readable CSV table: {e}") from None
    return [ln.split() for _, ln in lines]


def _read_text(path: Path, columns: list[str] | None = None,
               notes: list[str] | None = None) -> tuple[list[str], np.ndarray, np.ndarray, str]:
    """Header, numbers, file row of each data row and the label 'row': comma-separated (the
    first line has a comma) or whitespace-separated.  Lines starting with ``#`` are comments
    (the last one before the numbers is the header when the file has no other and its field
    count fits); a file whose first row is numbers has no header: ``columns`` names them."""
    from .._util.reading import read_input_text
    from ..dynamics.guard import check_csv_read
    try:  # regular files only, size cap, a memory estimate before the bytes are read
        text = read_input_text(path, "data file", data=True, estimate=lambda size: check_csv_read(path, size))
    except UserError as e:
        raise DataError(str(e)) from None
    every = [(k + 1, ln) for k, ln in enumerate(text.splitlines()) if ln.strip()]
    lines = [(k, ln) for k, ln in every if not ln.lstrip().startswith("#")]
    comments = [(k, ln.lstrip()[1:]) for k, ln in every if ln.lstrip().startswith("#")]
    if not lines:
        raise DataError(f"{path}: needs a header row and at least one row of numbers")
    rows = _split_rows(path, lines)
    numbers = [k for k, _ in lines]
    headerless = _is_number_row(rows[0])
    if headerless and columns is None:
        for k, ln in reversed([c for c in comments if c[0] < numbers[0]]):
            cand = _split_rows(path, [(k, ln)])[0]
            if len(cand) == len(rows[0]) and not _is_number_row(cand):   # a '#'-prefixed header
                rows, numbers, headerless = [cand] + rows, [k] + numbers, False
                break
    if columns is not None:
        width = len(rows[0])
        if len(columns) != width:
            raise DataError(f"{path}: --columns names {len(columns)} columns, the file's rows have "
                            f"{width}: give one name (or skip) per column")
        header = list(columns)
        body, row_no = (rows if headerless else rows[1:]), np.asarray(numbers if headerless else numbers[1:], dtype=int)
    elif headerless:
        raise DataError(f"{path}: no header row (the first row is numbers): name the columns with "
                        f"--columns, e.g. --columns t,q1:6,dq1:6,i1:6,skip:12 for {len(rows[0])} columns")
    else:
        header = [h.strip() for h in rows[0]]
        body, row_no = rows[1:], np.asarray(numbers[1:], dtype=int)
    if not body:
        raise DataError(f"{path}: needs a header row and at least one row of numbers")
    data, row_no = _cells_to_numbers(header, body, row_no, path, notes)
    return header, data, row_no, "row"


def _read_npz(path: Path) -> tuple[list[str], np.ndarray, np.ndarray, str]:
    """Header, numbers, sample indices and the label 'sample' of a NumPy ``.npz``: one 1-D
    array per column (``t``, ``q1`` …), or 2-D (M, N) arrays of :data:`NPZ_FAMILIES`."""
    import io
    import zipfile

    from .._util.reading import read_input
    try:
        raw = read_input(path, "data file", data=True)
    except UserError as e:
        raise DataError(str(e)) from None
    from ..dynamics.guard import ResourceError, check_npz_read
    try:
        check_npz_read(path, raw)   # from the .npy headers, before anything is inflated
    except ResourceError:
        raise
    except UserError as e:          # not an archive of numeric arrays
        raise DataError(str(e)) from None
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as z:
            arrays = {k: np.asarray(z[k]) for k in z.files}
    except FileNotFoundError:
        raise DataError(f"data file {path} not found") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise DataError(f"cannot read {path} as a NumPy .npz file: {e}") from None
    header, columns = [], []
    for key, a in arrays.items():
        if a.dtype.kind not in "iuf":
            raise DataError(f"{path}: array '{key}' holds {a.dtype} values, not numbers")
        if a.ndim == 2 and key.strip().lower() in NPZ_FAMILIES:
            header += [f"{key}{k + 1}" for k in range(a.shape[1])]
            columns += [a[:, k] for k in range(a.shape[1])]
        elif a.ndim == 1:
            header.append(key)
            columns.append(a)
        else:
            raise DataError(f"{path}: array '{key}' has shape {a.shape}; give 1-D columns (t, q1, …) "
                            "or 2-D (samples, joints) arrays q, dq, ddq, tau")
    sizes = {c.size for c in columns}
    if len(sizes) != 1:
        raise DataError(f"{path}: the arrays have different lengths: "
                        + ", ".join(f"{h} {c.size}" for h, c in zip(header, columns)))
    m = sizes.pop()
    return header, np.column_stack(columns).astype(float), np.arange(m), "sample"


def read_table(path, columns: list[str] | None = None,
               notes: list[str] | None = None) -> tuple[list[str], np.ndarray, np.ndarray, str]:
    """``(header, data, row numbers, row label)`` of a data file: ``.npz`` (NumPy), else text,
    comma- or whitespace-separated (:func:`_read_text`; ``columns`` names a headerless file's
    columns, ``notes`` collects what was dropped).  Missing numbers are NaN."""
    path = Path(path)
    if path.suffix.lower() == ".npz":
        header, data, row_no, label = _read_npz(path)
        if columns is not None:
            if len(columns) != len(header):
                raise DataError(f"{path}: --columns names {len(columns)} columns, the file has {len(header)}")
            header = list(columns)
        return header, data, row_no, label
    return _read_text(path, columns, notes)


def _per_joint(value, n: int, what: str) -> np.ndarray:
    from ..model.robot import parse_list
    if value is None:
        raise DataError(f"{what} is needed to convert motor currents or voltages to torques")
    arr = parse_list(value, what) if isinstance(value, str) else value
    return per_joint(arr, n, what, lower=0.0, strict=True, error=DataError)


#: Largest magnitude accepted in a data file (SI units).
MAX_ABS_VALUE = 1e12


def _columns(header: list[str], n: int, path: Path, currents: bool = False) -> tuple[str, list[str]]:
    """The torque family (``tau``, ``i``, ``u`` or ``volt``) and the columns used, in order
    (``t``, ``q*``, the torque family, then ``dq*``, ``ddq*`` when given); a
    :class:`DataError` naming what is missing or ambiguous.  Both currents and torques (a UR
    RTDE log: ``actual_current``, ``target_moment``): the currents when ``currents`` (a
    torque constant is given), else the torques."""
    named = [h for h in header if h != "skip"]
    col = set(named)
    if len(col) != len(named):
        dup = sorted({h for h in named if named.count(h) > 1})
        raise DataError(f"{path}: duplicate column(s) {', '.join(dup)}")

    def family(prefix: str) -> list[int]:
        return sorted(int(h[len(prefix):]) for h in header
                      if h.startswith(prefix) and h[len(prefix):].isascii() and h[len(prefix):].isdigit())

    def names(p: str) -> list[str]:
        return [f"{p}{k}" for k in range(1, n + 1)]

    if "t" not in col:
        raise DataError(f"{path}: no 't' column (time, s); columns are {', '.join(header)}")
    qs = family("q")
    if not qs:
        raise DataError(f"{path}: no position columns q1 … q{n}")
    if qs != list(range(1, len(qs) + 1)):
        raise DataError(f"{path}: position columns must be q1 … qK without gaps, got "
                        + ", ".join(f"q{k}" for k in qs))
    if len(qs) != n:
        raise DataError(f"{path}: the data have {len(qs)} joints (q1 … q{len(qs)}); the robot has {n}")
    present = [(p, ks) for p, ks in ((p, family(p)) for p in ("tau", "i", "u", "volt")) if ks]
    if not present:
        raise DataError(f"{path}: no torque columns: give tau1 … tau{n}, or motor currents "
                        f"i1 … i{n}, or shunt voltages u1 … u{n}, or motor voltages volt1 … volt{n}")
    if len(present) == 2 and {p for p, _ in present} == {"i", "tau"}:
        present = [pk for pk in present if pk[0] == ("i" if currents else "tau")]
    if len(present) > 1:
        raise DataError(f"{path}: give only one of tau*, i*, u*, volt* column families, found "
                        + ", ".join(p for p, _ in present))
    prefix, ks = present[0]
    if ks != list(range(1, n + 1)):
        missing = sorted(set(range(1, n + 1)) - set(ks))
        extra = sorted(set(ks) - set(range(1, n + 1)))
        what = (f"missing {', '.join(f'{prefix}{k}' for k in missing)}" if missing
                else f"extra {', '.join(f'{prefix}{k}' for k in extra)}")
        raise DataError(f"{path}: torque columns must be {prefix}1 … {prefix}{n} ({what})")
    used = ["t"] + names("q") + names(prefix)
    full = list(range(1, n + 1))
    if family("dq") == full:
        used += names("dq")
    if family("dq") == full and family("ddq") == full:
        used += names("ddq")
    return prefix, used


def _check_numbers(data: np.ndarray, used: list[str], row_no: np.ndarray, label: str, path: Path,
                   drop_nan: bool) -> tuple[np.ndarray, np.ndarray, int]:
    """The used columns (``data`` holds exactly them) checked: no inf, no implausible size, and
    NaN (missing) values an error naming the row, or, with ``drop_nan``, their rows dropped.
    Returns ``(data, row numbers, number of rows dropped)``."""
    inf = np.isinf(data)
    if inf.any():
        r, c = map(int, np.argwhere(inf)[0])
        raise DataError(f"{path}: {label} {row_no[r]}, column '{used[c]}' is not finite ({data[r, c]:g})")
    nan_rows = np.isnan(data).any(axis=1)
    dropped = int(nan_rows.sum())
    if dropped and not drop_nan:
        r = int(np.argmax(nan_rows))
        c = int(np.argmax(np.isnan(data[r])))
        more = f" (and {dropped - 1} more rows with missing values)" if dropped > 1 else ""
        raise DataError(f"{path}: {label} {row_no[r]}, column '{used[c]}' is missing (NaN){more}; "
                        "drop such rows with --drop-nan, or fill them in")
    if dropped:
        data, row_no = data[~nan_rows], row_no[~nan_rows]
        if data.shape[0] < 2:
            raise DataError(f"{path}: fewer than two rows are left after dropping {dropped} with "
                            "missing values")
    if data.size and np.abs(data).max() > MAX_ABS_VALUE:  # squares would overflow in the fit
        r, c = map(int, np.argwhere(np.abs(data) > MAX_ABS_VALUE)[0])
        raise DataError(f"{path}: {label} {row_no[r]}, column '{used[c]}': {data[r, c]:g} is "
                        f"implausibly large (|value| ≤ {MAX_ABS_VALUE:g}); check the units")
    return data, row_no, dropped


def used_columns(path, n: int, columns: list[str] | None = None, currents: bool = False) -> list[str]:
    """The columns :func:`read_csv` would use from ``path`` for an ``n``-joint robot (canonical
    names: ``t``, ``q*``, the torque family, ``dq*``/``ddq*``), without converting anything."""
    header, *_ = read_table(path, columns)
    return _columns([canonical_column(h) for h in header], n, Path(path), currents)[1]


#: ``--time-unit`` → seconds per unit.
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6}
#: Median sampling steps outside this range (s) are implausible for a controller log.
PLAUSIBLE_STEP = (1e-5, 0.1)


def check_step(t: np.ndarray, path, unit: str) -> None:
    """A :class:`DataError` naming ``--time-unit`` when the median step of ``t`` (s) is
    outside :data:`PLAUSIBLE_STEP` (time stamps in ms or µs read as seconds, say)."""
    if t.size < 2:
        return
    med = float(np.median(np.diff(t)))
    lo, hi = PLAUSIBLE_STEP
    if not lo <= med <= hi:
        guess = "ms" if med > hi and med / 1e3 <= hi else ("us" if med > hi else "s")
        raise DataError(f"{path}: the median time step is {med:.4g} s ({1 / med:.4g} Hz if the time "
                        f"stamps are in {unit}), implausible for a controller log (between "
                        f"{lo * 1e6:g} µs and {hi:g} s); give the unit of the t column with "
                        f"--time-unit ms|us|s (perhaps --time-unit {guess})")


def _to_torque(prefix: str, cols, t: np.ndarray, path: Path, n: int, torque_constant, gear_ratio,
               shunt, back_emf, resistance, meta: dict) -> np.ndarray:
    """Joint torques (M, N) from the torque family ``prefix`` (module docstring); the motor
    constants used are recorded in ``meta``.  ``cols(p)`` gives the (M, N) columns p1 … pN."""
    if prefix == "tau":
        return cols("tau")
    if torque_constant is None:
        what = {"i": "motor-current", "u": "shunt-voltage", "volt": "motor-voltage"}[prefix]
        raise DataError(f"{path}: {what} columns {prefix}1 … {prefix}{n} need the motor torque "
                        "constant: give --kt (N·m/A, one number or one per joint), or kt in --actuators")
    kt = _per_joint(torque_constant, n, "the torque constant k_t (N·m/A)")
    gear = np.ones(n) if gear_ratio is None else _per_joint(gear_ratio, n, "the gear ratio")
    cur = cols("i") if prefix == "i" else None
    if prefix == "u":
        if shunt is None or not (np.isfinite(shunt) and shunt > 0):
            raise DataError(f"{path}: shunt-voltage columns u1 … u{n} need the shunt resistance "
                            f"in Ω (the report used {REPORT_SHUNT_OHM})")
        cur = cols("u") / float(shunt)
        meta["shunt_ohm"] = float(shunt)
    if prefix == "volt":
        ke = _per_joint(back_emf, n, "the back-EMF constant ke (V·s/rad, from --actuators)")
        res = _per_joint(resistance, n, "the winding resistance R (Ω, from --actuators)")
        rate = cols("dq")
        if rate is None:
            if not is_uniform(t):
                raise DataError(f"{path}: motor-voltage columns without measured rates dq1 … dq{n} "
                                "need uniformly sampled time stamps; add the rates or resample")
            dt = uniform_step(t)
            rate = np.gradient(lowpass(cols("q"), dt, default_cutoff(dt)), dt, axis=0, edge_order=2)
        cur = (cols("volt") - ke * gear * rate) / res
        meta.update(back_emf=ke.tolist(), resistance=res.tolist())
    meta.update(torque_constant=kt.tolist(), gear_ratio=gear.tolist())
    return cur * kt * gear


def read_csv(path, n: int, torque_constant=None, gear_ratio=None, shunt: float | None = None,
             joint_names: list[str] | None = None, back_emf=None, resistance=None,
             drop_nan: bool = False, max_gap: float | None = DEFAULT_MAX_GAP,
             columns: str | list[str] | None = None, time_unit: str | None = None) -> Measurements:
    """Read identification data for an ``n``-joint robot (module docstring for the columns):
    CSV, whitespace-separated text or NumPy ``.npz`` (:func:`read_table`).

    ``torque_constant`` k_t (N·m/A, motor side) and ``gear_ratio`` (motor turns per joint turn,
    default 1): one number or one per joint, needed for current or shunt-voltage columns;
    ``shunt`` (Ω, e.g. :data:`REPORT_SHUNT_OHM`) for ``u`` columns; ``back_emf`` k_e (V·s/rad,
    motor side) and ``resistance`` R (Ω), one or per joint, for ``volt`` columns.  Rows with a
    missing value (empty or NaN) are an error, or dropped with ``drop_nan``; times must
    increase, with no step longer than ``max_gap`` median steps (:func:`check_times`; irregular
    steps are fine, :func:`resample`).  Every problem (missing file or column, wrong joint
    count, a non-number) is a one-line :class:`DataError` naming the row.

    ``columns``: a ``--columns`` map (:func:`parse_columns`) naming the file's columns (a
    headerless log); ``time_unit``: ``s``, ``ms`` or ``us`` for the ``t`` column (default s,
    then a median step outside :data:`PLAUSIBLE_STEP` is an error naming ``--time-unit``).
    A cut-off last row is dropped (``meta["notes"]``)."""
    path = Path(path)
    cmap = parse_columns(columns) if isinstance(columns, str) else columns
    notes: list[str] = []
    raw_header, table, row_no, label = read_table(path, cmap, notes)
    header = [canonical_column(h) for h in raw_header]
    prefix, used = _columns(header, n, path, currents=torque_constant is not None)
    index = {h: k for k, h in enumerate(header)}
    data, row_no, dropped = _check_numbers(table[:, [index[h] for h in used]], used, row_no,
                                           label, path, drop_nan)
    at = {h: k for k, h in enumerate(used)}

    def cols(p: str) -> np.ndarray | None:
        if f"{p}1" not in at:
            return None
        return data[:, [at[f"{p}{k}"] for k in range(1, n + 1)]]

    if time_unit is not None and time_unit not in TIME_UNITS:
        raise DataError(f"--time-unit must be one of {', '.join(TIME_UNITS)}, got {time_unit!r}")
    t = data[:, at["t"]] * TIME_UNITS[time_unit or "s"]
    meta: dict = {"columns": header, "used_columns": used, "torque_from": prefix,
                  "dropped_nan_rows": dropped, "n_rows_read": int(table.shape[0]), "notes": notes,
                  "time_unit": time_unit or "s"}
    tau = _to_torque(prefix, cols, t, path, n, torque_constant, gear_ratio, shunt, back_emf,
                     resistance, meta)
    if t.size > 1:
        check_times(t, max_gap, where=lambda k: f"{label} {row_no[k]}", what=str(path))
        if time_unit is None:
            check_step(t, path, "s")
    return Measurements(t=t, q=cols("q"), tau=tau, v=cols("dq"),  # type: ignore[arg-type]
                        a=cols("ddq") if "dq1" in at else None, source=str(path), meta=meta)


def write_csv(m: Measurements, path) -> Path:
    """Write ``m`` as CSV (t, q*, dq*, ddq* when present, tau*), atomically."""
    from .._util.atomic import atomic_write
    n = m.n_joints
    names = ["t"] + [f"q{k}" for k in range(1, n + 1)]
    blocks = [m.t[:, None], m.q]
    if m.v is not None:
        names += [f"dq{k}" for k in range(1, n + 1)]
        blocks.append(m.v)
        if m.a is not None:
            names += [f"ddq{k}" for k in range(1, n + 1)]
            blocks.append(m.a)
    names += [f"tau{k}" for k in range(1, n + 1)]
    blocks.append(m.tau)
    from .._util.csvtext import numeric_csv
    return atomic_write(path, numeric_csv(names, np.hstack(blocks)))
