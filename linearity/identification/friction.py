"""Friction models for identification: the ``--friction`` vocabulary and the 1-D searches of
the two nonlinear widths (smooth Coulomb ``v_s``, Stribeck ``v_st``).

``--friction`` terms (comma list): ``viscous`` (Fv·q̇), ``coulomb`` (Fc·sign q̇), ``smooth``
(Fc·tanh(q̇/v_s) instead of sign), ``stribeck`` (Fst·s(q̇)·exp(−(q̇/v_st)²): a static level
Fc + Fst that decays to Fc with |q̇|), ``offset`` (a constant), ``deadband`` (the stiction
rule at rest, :mod:`.validation`) and ``all`` (every one of them, ``smooth`` for the Coulomb
law).

The widths enter nonlinearly; for a given width every parameter is linear, so each width is
found by a golden-section search on log v of the least-squares residual, the linear
parameters projected out (the columns that do not depend on the width are factored once).
One width is shared by all joints.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .._util.errors import UserError
from .regressor import FrictionShape, Regression, actuator_columns

#: ``--friction`` words besides the linear terms.
SHAPE_WORDS = ("smooth", "deadband", "all")
#: ``all`` expands to these.
ALL = ("viscous", "smooth", "stribeck", "offset", "deadband")
#: Search ranges of the widths (rad/s).
WIDTH_RANGE = (1e-4, 1.0)
STRIBECK_RANGE = (1e-3, 2.0)
#: Default deadband rate (rad/s): below it a joint counts as at rest for the stiction rule.
DEADBAND_RATE = 0.01


def parse_friction(text: str | None) -> tuple[list[str], bool, bool]:
    """``--friction`` → (linear terms, smooth?, deadband?); a :class:`UserError` for an
    unknown word."""
    if text is None:
        return [], False, False
    words = [w.strip() for w in text.split(",") if w.strip()]
    if "all" in words:
        words = [w for w in words if w != "all"] + list(ALL)
    known = ("viscous", "coulomb", "smooth", "stribeck", "offset", "deadband")
    bad = [w for w in words if w not in known]
    if "armature" in bad:
        raise UserError("--friction takes viscous, coulomb, smooth, stribeck, offset, deadband, all; "
                        "the armature has its own flag --armature")
    if bad:
        raise UserError(f"unknown --friction term '{bad[0]}'; choose from " + ", ".join(known + ("all",)))
    smooth = "smooth" in words
    deadband = "deadband" in words
    terms = [w for w in words if w in ("viscous", "offset", "stribeck")]
    if smooth or "coulomb" in words or "stribeck" in words or deadband:
        terms.append("coulomb")
    return terms, smooth, deadband


def check_width(width: float | None, what: str = "--friction-width") -> float | None:
    """A positive finite width (rad/s), or None."""
    if width is None:
        return None
    if not (np.isfinite(width) and width > 0):
        raise UserError(f"{what} must be a positive rate in rad/s (the tanh width v_s), got {width:g}")
    return float(width)


def _residual_fn(reg: Regression, data, terms: tuple, cols: list[int]):
    """``f(shape) → residual sum of squares`` of ``reg`` with the width-dependent base
    columns ``cols`` recomputed for ``shape`` (normal equations: the Gram blocks of the fixed
    columns are formed once, each call adds those of the recomputed ones)."""
    fixed = [j for j in range(reg.W.shape[1]) if j not in cols]
    Wf = reg.W[:, fixed]
    Gff, bf, yy = Wf.T @ Wf, Wf.T @ reg.y, float(reg.y @ reg.y)
    n_in = 10 * reg.n_joints
    pos = [int(reg.bp.base_index[j]) - n_in for j in cols]
    cf = data.filter_column if data.filtering else None

    def f(shape: FrictionShape) -> float:
        X = actuator_columns(data.v, data.a, terms, data.sign_v, shape, cf)[:, pos]
        Gfx = Wf.T @ X
        G = np.block([[Gff, Gfx], [Gfx.T, X.T @ X]])
        b = np.concatenate([bf, X.T @ reg.y])
        d = np.sqrt(np.diag(G))
        d[d == 0] = 1.0
        c = np.linalg.lstsq(G / np.outer(d, d), b / d, rcond=None)[0] / d
        return float(yy - b @ c)
    return f


def _golden(f, lo: float, hi: float, iters: int = 14) -> float:
    """Minimiser of ``f(exp(x))`` over ``[log lo, log hi]`` by golden-section search."""
    a, b = np.log(lo), np.log(hi)
    g = (np.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(np.exp(c)), f(np.exp(d))
    for _ in range(iters):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(np.exp(c))
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(np.exp(d))
    return float(np.exp(0.5 * (a + b)))


def search_widths(reg: Regression, data, shape: FrictionShape, smooth: bool,
                  width_given: bool) -> tuple[FrictionShape, dict]:
    """The widths of ``shape`` found from the data (module docstring): v_s when ``smooth``
    and not ``width_given``, v_st when the Stribeck term is identified.  Returns the shape and
    ``{smooth_width, stribeck_velocity, searched}``."""
    terms = tuple(reg.terms)
    n_in = 10 * reg.n_joints
    dep = {"coulomb", "stribeck"}
    cols = [j for j, c in enumerate(reg.bp.base_index) if c >= n_in
            and terms[(int(c) - n_in) // reg.n_joints] in dep]
    searched = []
    if cols and ((smooth and not width_given) or "stribeck" in terms):
        f = _residual_fn(reg, data, terms, cols)
        for _ in range(2 if (smooth and not width_given and "stribeck" in terms) else 1):
            if smooth and not width_given:
                shape = replace(shape, width=_golden(lambda w, s=shape: f(replace(s, width=w)), *WIDTH_RANGE))
                searched.append("smooth_width")
            if "stribeck" in terms:
                shape = replace(shape, stribeck=_golden(lambda w, s=shape: f(replace(s, stribeck=w)),
                                                        *STRIBECK_RANGE))
                searched.append("stribeck_velocity")
    return shape, {**shape.to_dict(), "searched": sorted(set(searched))}
