"""Identification data: the measurements (:class:`Measurements`), derivative estimation, time stamps.

Measurements hold samples ``t`` (s), ``q`` (M, N) and joint torques ``tau`` (M, N) (N·m, or N
for prismatic joints), and optionally ``v = q̇`` and ``a = q̈``.  When only positions are
measured (the report's case: encoder pulses) the rates are estimated by
:func:`estimate_derivatives`:

1. a zero-phase low-pass filter (Butterworth, order 4, cut-off ``cutoff`` Hz, applied forward
   and backward with ``scipy.signal.filtfilt``, so no phase lag) on q;
2. central differences (``numpy.gradient``, second order) of the filtered q for q̇, and of q̇
   for q̈;
3. the **same** filter on τ ("parallel filtering"), so that torques and regressor carry the same
   distortion; likewise on sign(q̇), the Coulomb-friction column, which (unlike q̇, q̈) does not
   commute with the filter: the filtered τ holds a filtered friction step, not a sharp one;
4. ``trim`` samples dropped at both ends (filter start-up transients; default 4/cut-off s);
5. decimation to about twice the cut-off frequency (every ``⌊fs/(2 f_c)⌋``-th sample): the
   filtered noise is strongly correlated between neighbouring samples, and keeping them all
   would make the least-squares standard deviations too optimistic (Gautier's "parallel
   decimation").

Logs as recorded (:func:`~linearity.identification.logfiles.read_csv`, :func:`resample`): time
stamps may jitter; they must increase strictly and no step may exceed ``max_gap`` median steps (a gap: split the file).
Before filtering, irregular samples are interpolated linearly onto a uniform grid (one over
the median step, or a given rate); uniform ones pass through untouched.  Missing values (an
empty cell or NaN) are an error naming the row, or their rows are dropped (``drop_nan``).
Several experiments are filtered one by one and then stacked (:func:`stack`).

The files (CSV, text, ``.npz``) are read and written by :mod:`linearity.identification.logfiles`;
simulated measurements come from :mod:`linearity.identification.simulated`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._util.errors import UserError

#: Default ``max_gap``: the longest step accepted, in median steps.
DEFAULT_MAX_GAP = 10.0
#: Steps within this fraction of the median step count as uniform sampling.
UNIFORM_RTOL = 1e-3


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
    #: sign(q̇) low-passed like τ (M, N), for the Coulomb-friction column when the rates were
    #: estimated by filtering (:func:`estimate_derivatives`); None: sign(v) is used.
    sign_v: np.ndarray | None = None
    #: how τ was filtered, for friction columns f(q̇) filtered alike (:meth:`filter_column`):
    #: segments ``(unfiltered q̇ on the uniform grid (M0, N), dt, cut-off, order, indices of the
    #: kept samples)``, one per experiment; None: not filtered.
    filtering: list | None = field(default=None, repr=False)

    def filter_column(self, fn) -> np.ndarray | None:
        """``fn(q̇)`` (an (M, N) friction column) computed on the unfiltered rates and low-passed
        like τ ("parallel filtering": a nonlinear f does not commute with the filter), at the
        kept samples; None when the data were not filtered."""
        if not self.filtering:
            return None
        return np.vstack([lowpass(fn(v0), dt, fc, order)[idx] for v0, dt, fc, order, idx in self.filtering])

    @property
    def n_samples(self) -> int:
        return int(self.t.size)

    @property
    def n_joints(self) -> int:
        return int(self.q.shape[1])

    def complete(self, cutoff: float | None = None, trim: int | None = None,
                 rate: float | None = None, max_gap: float | None = DEFAULT_MAX_GAP,
                 decimate: int | None = None) -> Measurements:
        """Rates and accelerations available: returned unchanged when measured (and no
        ``rate`` asked for), else estimated by :func:`estimate_derivatives` (τ filtered alike,
        ends trimmed; measured q̇ filtered and differentiated for q̈) after :func:`resample`
        onto a uniform grid (``rate`` Hz, default one over the median step; uniformly sampled
        data pass through unchanged).  ``decimate``: keep every k-th filtered sample (default
        1, every sample)."""
        if self.v is not None and self.a is not None and rate is None:
            return self
        m = resample(self, rate=rate, max_gap=max_gap)
        if m.v is not None and m.a is not None:
            return m
        return estimate_derivatives(m, cutoff=cutoff, trim=trim, decimate=decimate)

    def split(self, fraction: float = 0.75) -> tuple[Measurements, Measurements]:
        """``(first fraction, rest)`` in time: estimation and held-out validation data."""
        k = int(round(fraction * self.n_samples))
        if k < 1 or k >= self.n_samples:
            raise DataError(f"cannot split {self.n_samples} samples at fraction {fraction}")
        return self.take(slice(0, k)), self.take(slice(k, None))

    def take(self, idx) -> Measurements:
        def pick(x: np.ndarray | None) -> np.ndarray | None:
            return None if x is None else x[idx]

        filt = None
        if self.filtering is not None and len(self.filtering) == 1:
            v0, dt, fc, order, ix = self.filtering[0]
            filt = [(v0, dt, fc, order, ix[idx])]
        return Measurements(self.t[idx], self.q[idx], self.tau[idx], pick(self.v), pick(self.a),
                            self.source, dict(self.meta), pick(self.sign_v), filt)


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
    """q̇, q̈ from positions (module docstring, steps 1–5), or q̈ from measured q̇ when ``m.v``
    is given (q̇ low-passed like τ, then differentiated).  ``cutoff`` Hz (default
    :func:`default_cutoff`), ``trim`` samples per end (default: 4/cut-off seconds' worth; the
    start-up transients of filtfilt's padding decay over about that long); ``decimate``: keep
    every k-th sample (default 1, every sample; :data:`DECIMATE_REASON` for why one may)."""
    dt = uniform_step(m.t)
    fc = default_cutoff(dt) if cutoff is None else float(cutoff)
    qf = lowpass(m.q, dt, fc, order)
    measured = m.v is not None
    v = np.gradient(qf, dt, axis=0, edge_order=2) if m.v is None else lowpass(m.v, dt, fc, order)
    a = np.gradient(v, dt, axis=0, edge_order=2)
    tf = lowpass(m.tau, dt, fc, order)
    raw_v = v if m.v is None else m.v
    sf = lowpass(np.sign(raw_v), dt, fc, order)   # parallel filtering of the Coulomb column
    k = int(np.ceil(4.0 / (fc * dt))) if trim is None else int(trim)
    if 2 * k >= m.n_samples - 2:
        raise DataError(f"{m.n_samples} samples are too few for filtering at {fc:g} Hz "
                        f"(trimming {k} per end)")
    step = 1 if decimate is None else int(decimate)
    if step < 1:
        raise DataError(f"--decimate must be a whole number >= 1, got {decimate}")
    sl = slice(k, m.n_samples - k, step)
    meta = dict(m.meta, derivatives={"method": ("measured q' filtered, q'' by central differences"
                                                if measured else
                                                "butterworth filtfilt + central differences"),
                                      "cutoff_hz": fc, "order": order, "trim": k, "decimate": step,
                                      "n_in": m.n_samples, "n_out": len(range(*sl.indices(m.n_samples))),
                                      "coulomb_column": "sign(q') filtered like tau"})
    return Measurements(m.t[sl], qf[sl], tf[sl], v[sl], a[sl], m.source, meta, sf[sl],
                        [(raw_v, dt, fc, order, np.arange(m.n_samples)[sl])])


#: Why one might decimate (``--decimate``): the statement printed with it.
DECIMATE_REASON = ("the filtered samples are correlated over about 1/(2 cut-off) s, so keeping "
                   "them all makes the least-squares standard deviations optimistic by about "
                   "sqrt(fs / (2 cut-off)); decimating to twice the cut-off (Gautier's parallel "
                   "decimation) makes them honest but throws most of the data away")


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
        raise DataError(f"sampling is not uniform (steps {d.min():g} … {d.max():g} s); filtering "
                        "needs a constant rate (resample() first)")
    return dt


# --------------------------------------------------------------------------- time stamps


def _sample_label(k: int) -> str:
    return f"sample {k}"


def check_times(t: np.ndarray, max_gap: float | None = DEFAULT_MAX_GAP, where=_sample_label,
                what: str = "the data") -> float:
    """The median step of the time stamps ``t`` (s), after checking that they increase strictly
    and that no step exceeds ``max_gap`` median steps (``None``: any).  ``where(k)`` names the
    k-th sample in errors (a file row, say)."""
    t = np.asarray(t, dtype=float)
    d = np.diff(t)
    if d.size == 0:
        raise DataError(f"{what}: need at least two samples")
    bad = np.flatnonzero(~(d > 0))
    if bad.size:
        k = int(bad[0])
        how = "repeats" if d[k] == 0 else "goes backwards"
        raise DataError(f"{what}: time {how} at {where(k + 1)} (t = {t[k + 1]:.9g} s after "
                        f"{t[k]:.9g} s); times must increase strictly: sort the rows or drop duplicates")
    med = float(np.median(d))
    if max_gap is not None:
        if not (np.isfinite(max_gap) and max_gap >= 1):
            raise DataError(f"--max-gap must be a number of median steps >= 1, got {max_gap:g}")
        gaps = np.flatnonzero(d > max_gap * med)
        if gaps.size:
            k = int(gaps[0])
            more = f" (and {gaps.size - 1} more)" if gaps.size > 1 else ""
            raise DataError(f"{what}: gap of {d[k]:.4g} s between {where(k)} (t = {t[k]:.9g} s) and "
                            f"{where(k + 1)} (t = {t[k + 1]:.9g} s){more}, {d[k] / med:.3g} median steps "
                            f"of {med:.4g} s, longer than --max-gap {max_gap:g}: split the data at the "
                            "gap into separate --data files, or raise --max-gap")
    return med


def is_uniform(t: np.ndarray, rtol: float = UNIFORM_RTOL) -> bool:
    """Are the steps of ``t`` all within ``rtol`` of their median?"""
    d = np.diff(np.asarray(t, dtype=float))
    return bool(d.size) and bool(np.max(np.abs(d - np.median(d))) <= rtol * np.median(d))


def resample(m: Measurements, rate: float | None = None,
             max_gap: float | None = DEFAULT_MAX_GAP) -> Measurements:
    """``m`` on a uniform time grid, for filtering: ``rate`` Hz (default: one over the median
    step), from the first time stamp on, every column linearly interpolated (``numpy.interp``).

    Uniformly sampled data (steps within :data:`UNIFORM_RTOL` of the median) at that rate are
    returned unchanged, the same object.  Time that does not increase, or a step longer than
    ``max_gap`` median steps, is a :class:`DataError` (:func:`check_times`).  The result's
    ``meta["resampled"]`` records the rates and sample counts."""
    what = m.source or "the data"
    med = check_times(m.t, max_gap, what=what)
    if rate is not None and not (np.isfinite(rate) and rate > 0):
        raise DataError(f"--rate must be a positive number of Hz, got {rate:g}")
    step = med if rate is None else 1.0 / float(rate)
    uniform = is_uniform(m.t)
    if uniform and abs(step - med) <= UNIFORM_RTOL * med:
        return m
    n_out = int(np.floor((m.t[-1] - m.t[0]) / step * (1 + 1e-12))) + 1
    if n_out < 2:
        raise DataError(f"{what}: {m.t[-1] - m.t[0]:g} s of data give fewer than two samples at "
                        f"{1 / step:g} Hz; raise --rate")
    grid = m.t[0] + step * np.arange(n_out)

    def on_grid(x: np.ndarray | None) -> np.ndarray | None:
        if x is None:
            return None
        return np.column_stack([np.interp(grid, m.t, x[:, k]) for k in range(x.shape[1])])

    d = np.diff(m.t)
    info = {"method": "linear interpolation onto a uniform grid", "rate_hz": 1.0 / step,
            "irregular": not uniform,
            "n_in": m.n_samples, "n_out": n_out, "step_min_s": float(d.min()),
            "step_median_s": med, "step_max_s": float(d.max()), "source": m.source}
    return Measurements(grid, on_grid(m.q), on_grid(m.tau), on_grid(m.v), on_grid(m.a),  # type: ignore[arg-type]
                        m.source, dict(m.meta, resampled=info))


def stack(parts) -> Measurements:
    """Several experiments (each already filtered, rates present or not) as one data set: rows
    concatenated in order, each experiment's times shifted to continue after the previous one
    (one median step later), so that ``t`` still increases.  ``meta["experiments"]`` keeps the
    experiments' own metadata."""
    parts = list(parts)
    if len(parts) == 1:
        return parts[0]
    if not parts:
        raise DataError("no data")
    if len({p.n_joints for p in parts}) != 1:
        raise DataError("the experiments have different numbers of joints: "
                        + ", ".join(f"{p.source or k}: {p.n_joints}" for k, p in enumerate(parts)))
    ts, t_end = [], None
    for p in parts:
        step = float(np.median(np.diff(p.t))) if p.n_samples > 1 else 0.0
        tk = p.t - p.t[0] + (0.0 if t_end is None else t_end + step)
        ts.append(tk)
        t_end = float(tk[-1])
    rates = all(p.v is not None and p.a is not None for p in parts)

    def cat(get) -> np.ndarray | None:
        return np.vstack([get(p) for p in parts]) if rates else None

    signs = (np.vstack([p.sign_v if p.sign_v is not None else np.sign(p.v) for p in parts])
             if rates and any(p.sign_v is not None for p in parts) else None)

    filt = ([seg for p in parts for seg in (p.filtering or [])]
            if all(p.filtering for p in parts) else None)
    return Measurements(np.concatenate(ts), np.vstack([p.q for p in parts]),
                        np.vstack([p.tau for p in parts]), cat(lambda p: p.v), cat(lambda p: p.a),
                        ", ".join(p.source for p in parts),
                        {"experiments": [dict(p.meta, source=p.source, n_samples=p.n_samples)
                                         for p in parts]}, signs, filt)
