"""Identification data: measured (CSV) or synthetic (simulated), and derivative estimation.

Measurements hold samples ``t`` (s), ``q`` (M, N) and joint torques ``tau`` (M, N) (N·m, or N
for prismatic joints), and optionally ``v = q̇`` and ``a = q̈``.  When only positions are
measured (the report's case: encoder pulses) the rates are estimated by
:func:`estimate_derivatives`:

1. a zero-phase low-pass filter (Butterworth, order 4, cut-off ``cutoff`` Hz, applied forward
   and backward with ``scipy.signal.filtfilt``, so no phase lag) on q;
2. central differences (``numpy.gradient``, second order) of the filtered q for q̇, and of q̇
   for q̈;
3. the **same** filter on τ ("parallel filtering"), so that torques and regressor carry the same
   distortion;
4. ``trim`` samples dropped at both ends (filter start-up transients; default 4/cut-off s);
5. decimation to about twice the cut-off frequency (every ``⌊fs/(2 f_c)⌋``-th sample): the
   filtered noise is strongly correlated between neighbouring samples, and keeping them all
   would make the least-squares standard deviations too optimistic (Gautier's "parallel
   decimation").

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
both families are present; otherwise both are estimated from q.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._util.errors import UserError

#: The report's shunt resistor (Ω), ch. 4.2.
REPORT_SHUNT_OHM = 4.7


class DataError(UserError):
    """Identification data that cannot be used (file, columns, numbers)."""


@dataclass
class Measurements:
    """Samples for identification (module docstring). ``v``/``a`` are None when not measured."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    v: np.ndarray | None = None
    a: np.ndarray | None = None
    source: str = ""
    meta: dict = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        return int(self.t.size)

    @property
    def n_joints(self) -> int:
        return int(self.q.shape[1])

    def complete(self, cutoff: float | None = None, trim: int | None = None) -> Measurements:
        """Rates and accelerations available: returned unchanged when measured, else estimated
        by :func:`estimate_derivatives` (τ filtered alike, ends trimmed)."""
        if self.v is not None and self.a is not None:
            return self
        return estimate_derivatives(self, cutoff=cutoff, trim=trim)

    def split(self, fraction: float = 0.75) -> tuple[Measurements, Measurements]:
        """``(first fraction, rest)`` in time: estimation and held-out validation data."""
        k = int(round(fraction * self.n_samples))
        if k < 1 or k >= self.n_samples:
            raise DataError(f"cannot split {self.n_samples} samples at fraction {fraction}")
        return self.take(slice(0, k)), self.take(slice(k, None))

    def take(self, idx) -> Measurements:
        def pick(x: np.ndarray | None) -> np.ndarray | None:
            return None if x is None else x[idx]

        return Measurements(self.t[idx], self.q[idx], self.tau[idx], pick(self.v), pick(self.a),
                            self.source, dict(self.meta))


# --------------------------------------------------------------------------- derivatives
def default_cutoff(dt: float) -> float:
    """Default low-pass cut-off (Hz): 5 Hz, at most a fifth of the Nyquist frequency."""
    return float(min(5.0, 0.2 * 0.5 / dt))


def lowpass(x: np.ndarray, dt: float, cutoff: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass of the columns of ``x`` (``filtfilt``)."""
    from scipy.signal import butter, filtfilt
    nyq = 0.5 / dt
    if not 0 < cutoff < nyq:
        raise DataError(f"filter cut-off {cutoff:g} Hz must be between 0 and the Nyquist "
                        f"frequency {nyq:g} Hz of the sampling")
    b, a = butter(order, cutoff / nyq)
    padlen = 3 * max(len(a), len(b))
    if x.shape[0] <= padlen:
        raise DataError(f"{x.shape[0]} samples are too few to filter (need > {padlen})")
    return filtfilt(b, a, x, axis=0)


def estimate_derivatives(m: Measurements, cutoff: float | None = None, trim: int | None = None,
                         order: int = 4, decimate: int | None = None) -> Measurements:
    """q̇, q̈ from positions only (module docstring, steps 1–5). ``cutoff`` Hz (default
    :func:`default_cutoff`), ``trim`` samples per end (default: 4/cut-off seconds' worth; the start-up
    transients of filtfilt's padding decay over about that long); ``decimate``: keep every
    k-th sample (default ``⌊fs/(2·cutoff)⌋``: 10 at 100 Hz sampling and a 5 Hz cut-off)."""
    dt = uniform_step(m.t)
    fc = default_cutoff(dt) if cutoff is None else float(cutoff)
    qf = lowpass(m.q, dt, fc, order)
    v = np.gradient(qf, dt, axis=0, edge_order=2)
    a = np.gradient(v, dt, axis=0, edge_order=2)
    tf = lowpass(m.tau, dt, fc, order)
    k = int(np.ceil(4.0 / (fc * dt))) if trim is None else int(trim)
    if 2 * k >= m.n_samples - 2:
        raise DataError(f"{m.n_samples} samples are too few for filtering at {fc:g} Hz "
                        f"(trimming {k} per end)")
    step = max(1, int(np.floor(0.5 / (fc * dt)))) if decimate is None else max(1, int(decimate))
    sl = slice(k, m.n_samples - k, step)
    meta = dict(m.meta, derivatives={"method": "butterworth filtfilt + central differences",
                                      "cutoff_hz": fc, "order": order, "trim": k, "decimate": step})
    return Measurements(m.t[sl], qf[sl], tf[sl], v[sl], a[sl], m.source, meta)


def uniform_step(t: np.ndarray, rtol: float = 1e-3) -> float:
    """The sampling interval of ``t`` (s); a :class:`DataError` if not uniform."""
    d = np.diff(np.asarray(t, dtype=float))
    if d.size == 0:
        raise DataError("need at least two samples")
    if (d <= 0).any():
        k = int(np.argmax(d <= 0))
        raise DataError(f"times must increase strictly (row {k + 2} of the data: t = {t[k + 1]:g} s)")
    dt = float(np.median(d))
    if np.max(np.abs(d - dt)) > rtol * dt:
        raise DataError(f"sampling is not uniform (steps {d.min():g} … {d.max():g} s); positions-only "
                        "data must be sampled at a constant rate (resample them first)")
    return dt


# --------------------------------------------------------------------------- CSV
def _per_joint(value, n: int, what: str) -> np.ndarray:
    from ..model.robot import parse_list
    if value is None:
        raise DataError(f"{what} is needed to convert motor currents or voltages to torques")
    arr = parse_list(value, what) if isinstance(value, str) else np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n or not np.isfinite(arr).all():
        raise DataError(f"{what} needs one number or {n} (one per joint), got {arr.tolist()}")
    if (arr <= 0).any():
        k = int(np.argmax(arr <= 0))
        raise DataError(f"{what} must be > 0, got {arr[k]:g} for joint {k + 1}")
    return arr


#: Largest magnitude accepted in a data file (SI units).
MAX_ABS_VALUE = 1e12


def _csv_rows(path: Path) -> list[list[str]]:
    """The non-blank rows of a CSV file, read through the input opener (regular files, size
    cap, a memory estimate first)."""
    import io

    from .._util.files import read_input_text
    from ..index.guard import check_csv_read
    try:
        text = read_input_text(path, "data file", data=True, estimate=lambda size: check_csv_read(path, size))
        return [r for r in csv.reader(io.StringIO(text, newline="")) if r and any(c.strip() for c in r)]
    except UserError as e:
        raise DataError(str(e)) from None
    except csv.Error as e:  # a field over csv.field_size_limit(), a NUL byte
        raise DataError(f"data file {path} is not a readable CSV table: {e}") from None


def read_csv(path, n: int, torque_constant=None, gear_ratio=None, shunt: float | None = None,
             joint_names: list[str] | None = None, back_emf=None,
             resistance=None) -> Measurements:
    """Read identification data for an ``n``-joint robot (module docstring for the columns).

    ``torque_constant`` k_t (N·m/A, motor side) and ``gear_ratio`` (motor turns per joint turn,
    default 1): one number or one per joint, needed for current or shunt-voltage columns;
    ``shunt`` (Ω, e.g. :data:`REPORT_SHUNT_OHM`) for ``u`` columns; ``back_emf`` k_e (V·s/rad,
    motor side) and ``resistance`` R (Ω), one or per joint, for ``volt`` columns.  Every problem (missing file
    or column, wrong joint count, a non-number) is a one-line :class:`DataError`."""
    path = Path(path)
    rows = _csv_rows(path)
    if len(rows) < 2:
        raise DataError(f"{path}: needs a header row and at least one row of numbers")
    header = [h.strip().lower().replace("τ", "tau") for h in rows[0]]
    col = {h: k for k, h in enumerate(header)}
    if len(col) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise DataError(f"{path}: duplicate column(s) {', '.join(dup)}")

    def family(prefix: str) -> list[int]:
        return sorted(int(h[len(prefix):]) for h in header
                      if h.startswith(prefix) and h[len(prefix):].isascii() and h[len(prefix):].isdigit())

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
    kinds = [(p, family(p)) for p in ("tau", "i", "u", "volt")]
    present = [(p, ks) for p, ks in kinds if ks]
    if not present:
        raise DataError(f"{path}: no torque columns: give tau1 … tau{n}, or motor currents "
                        f"i1 … i{n}, or shunt voltages u1 … u{n}, or motor voltages volt1 … volt{n}")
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

    body = rows[1:]
    data = np.empty((len(body), len(header)))
    for r, row in enumerate(body):
        if len(row) != len(header):
            raise DataError(f"{path}: row {r + 2} has {len(row)} fields, the header has {len(header)}")
        for c, cell in enumerate(row):
            try:  # ASCII decimal digits only: float() also takes '１' and '1_0'
                if not cell.isascii() or "_" in cell:
                    raise ValueError
                data[r, c] = float(cell)
            except ValueError:
                raise DataError(f"{path}: row {r + 2}, column '{header[c]}': '{cell.strip()}' is "
                                "not a number") from None
    if not np.isfinite(data).all():
        r, c = map(int, np.argwhere(~np.isfinite(data))[0])
        raise DataError(f"{path}: row {r + 2}, column '{header[c]}' is not finite")
    if data.size and np.abs(data).max() > MAX_ABS_VALUE:  # squares would overflow in the fit
        r, c = map(int, np.argwhere(np.abs(data) > MAX_ABS_VALUE)[0])
        raise DataError(f"{path}: row {r + 2}, column '{header[c]}': {data[r, c]:g} is implausibly "
                        f"large (|value| ≤ {MAX_ABS_VALUE:g}); check the units")

    def cols(p: str) -> np.ndarray:
        return data[:, [col[f"{p}{k}"] for k in range(1, n + 1)]]

    t = data[:, col["t"]]
    q = cols("q")
    meta: dict = {"columns": header, "torque_from": prefix}
    if prefix == "tau":
        tau = cols("tau")
    else:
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
            if family("dq") == list(range(1, n + 1)):
                rate = cols("dq")
            else:
                t_ = data[:, col["t"]]
                dt = uniform_step(t_)
                rate = np.gradient(lowpass(cols("q"), dt, default_cutoff(dt)), dt, axis=0, edge_order=2)
            cur = (cols("volt") - ke * gear * rate) / res
            meta.update(back_emf=ke.tolist(), resistance=res.tolist())
        tau = cur * kt * gear
        meta.update(torque_constant=kt.tolist(), gear_ratio=gear.tolist())
    v = a = None
    if family("dq") == list(range(1, n + 1)) and family("ddq") == list(range(1, n + 1)):
        v, a = cols("dq"), cols("ddq")
    if t.size > 1:
        d = np.diff(t)
        if (d <= 0).any():
            k = int(np.argmax(d <= 0))
            raise DataError(f"{path}: times must increase strictly (row {k + 3}: t = {t[k + 1]:g} s)")
    return Measurements(t=t, q=q, tau=tau, v=v, a=a, source=str(path),
                        meta=meta)


def write_csv(m: Measurements, path) -> Path:
    """Write ``m`` as CSV (t, q*, dq*, ddq* when present, tau*), atomically."""
    from .._util.files import atomic_write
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
    arr = np.hstack(blocks)
    lines = [",".join(names)] + [",".join(repr(float(x)) for x in row) for row in arr]
    return atomic_write(path, "\n".join(lines) + "\n")


# --------------------------------------------------------------------------- synthetic
def synthetic(robot, reference, duration: float, dt: float = 0.01, noise_tau=0.0, noise_q=0.0,
              seed: int = 0, positions_only: bool = False, kp: float = 100.0, kv: float = 20.0,
              cutoff: float | None = None, rtol: float = 1e-8, atol: float = 1e-10) -> Measurements:
    """Simulated measurements: ``robot`` tracks ``reference`` under computed torque (exact
    model, acceleration gains ``kp`` 1/s², ``kv`` 1/s; :mod:`linearity.simulate`), starting on
    the reference (position and rate), sampled every ``dt`` s for ``duration`` s.

    The sampled (q, q̇, q̈, τ) satisfy the equations of motion to the integrator's accuracy
    (q̈ is the forward dynamics of the applied τ).  Then seeded Gaussian noise is added:
    ``noise_tau`` (N·m, one number or per joint) on τ, ``noise_q`` (rad) on q.  With
    ``positions_only`` the exact rates are discarded and q̇, q̈ estimated from the noisy q by
    :func:`estimate_derivatives` (the report's situation); otherwise the exact q̇, q̈ are kept."""
    from ..simulation import ComputedTorque, simulate
    n = robot.n
    if not (duration > 0 and dt > 0):
        raise UserError(f"duration and dt must be > 0 s, got {duration}, {dt}")
    q0 = reference.start()
    v0 = reference.start_rate() if hasattr(reference, "start_rate") else np.zeros(n)
    ctrl = ComputedTorque(robot, kp=kp, kv=kv)
    res = simulate(robot, ctrl, reference, t_final=float(duration), dt=float(dt), q0=q0, v0=v0,
                   rtol=rtol, atol=atol, watch_limits=False)
    rng = np.random.default_rng(seed)
    s_tau = np.broadcast_to(np.asarray(noise_tau, float), (n,))
    s_q = np.broadcast_to(np.asarray(noise_q, float), (n,))
    if (s_tau < 0).any() or (s_q < 0).any():
        raise UserError("noise levels must be >= 0")
    tau = res.tau + rng.normal(size=res.tau.shape) * s_tau
    q = res.q + rng.normal(size=res.q.shape) * s_q
    meta = {"simulated": True, "controller": ctrl.describe(), "reference": reference.describe(),
            "noise_tau": s_tau.tolist(), "noise_q": s_q.tolist(), "seed": seed, "dt": dt,
            "duration": duration, "max_tracking_error": float(np.abs(res.e).max())}
    m = Measurements(res.t.copy(), q, tau, res.v.copy(), res.a.copy(), source="simulated", meta=meta)
    if positions_only:
        m = estimate_derivatives(Measurements(m.t, m.q, m.tau, source=m.source, meta=meta), cutoff=cutoff)
    return m
