"""The values printed in the MODİSA-4 report (METU 1994), in one place.

These are **reference data**, typed from the report, for the tests and the studies to
compare against (``docs/method.md`` §5.6, §5.7, §4, §6).  Nothing in the package computes
with them; the shipped models are built separately (``models/make_models.py``), so that a
comparison with these numbers is an independent check.

Conventions: SI units, 1-based entry labels as in :mod:`linearity.present.labels`
(``H22``, ``C2(2,3)`` = row 2, the column of ``q̇₂q̇₃``, ``G1``), angles in rad.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

PI = math.pi

# ---------------------------------------------------------------------- ODTÜ-ASELSAN robot
#: gravity magnitude (m/s²), along −z of the base frame
ODTU_G = 9.81
#: modified DH ``(α_hi, a_hi, S_ii)`` per joint (rad, m), report appendix 4
ODTU_DH: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0), (-PI / 2, 0.0, 0.0815), (0.0, 0.300, 0.0))
#: the link length a23 (m)
ODTU_A23 = 0.300
#: the LE region of the report (rad): θ1 ∈ [0, 2π], θ2 ∈ [−π/2, π/4], θ3 ∈ [−5π/4, π/4]
ODTU_REGION: tuple[tuple[float, float], ...] = ((0.0, 2 * PI), (-PI / 2, PI / 4), (-5 * PI / 4, PI / 4))
#: Table 3.1 [Başçuhadar 1989] as printed: per link ``x, y, z`` (mm, centre of mass in B_j),
#: ``m`` (kg), ``XX, XY, YY, YZ, ZZ, XZ`` (kg·mm², about O_j in B_j)
ODTU_TABLE_3_1: dict[int, tuple[float, ...]] = {
    1: (-43.004, -45.763, -15.138, 5.146, 72889.35, 15855.13, 40306.13, -1420.24, 69859.09, 1934.07),
    2: (-40.105, 0.54, 60.94, 4.327, 43147.14, 172.29, 141647.0, -75.70, 102609.79, -17018.70),
    3: (0.74, -15.598, 7.653, 3.296, 46663.89, -723.64, 5908.76, -222.59, 45809.70, -75.23),
}
#: the link-2 mass that eq. 2.50 asks for, ``m2 = −a23 m3 / x2`` (kg), as printed (≈)
ODTU_FULLY_LINEAR_M2 = 24.66


def odtu_table_pi() -> np.ndarray:
    """Table 3.1 as the report-order vector π (30; SI: kg·m², kg·m, kg)."""
    out = []
    for j in (1, 2, 3):
        x, y, z, m, XX, XY, YY, YZ, ZZ, XZ = ODTU_TABLE_3_1[j]
        inertia = np.array([XX, XY, XZ, YY, YZ, ZZ]) * 1e-6
        out.append(np.concatenate([inertia, [m * x * 1e-3, m * y * 1e-3, m * z * 1e-3, m]]))
    return np.concatenate(out)


def _trig(q: Sequence[float]) -> tuple[float, float, float, float]:
    return math.sin(q[1]), math.cos(q[1]), math.sin(q[2]), math.cos(q[2])


def odtu_printed_entries(q: Sequence[float], g: float = ODTU_G) -> dict[str, float]:
    """The entries of H, C, G the report prints in decimals (about 7–9 significant digits),
    evaluated at ``q`` (rad)."""
    s2, c2, s3, c3 = _trig(q)
    c2_23 = -0.00146342 * s3 + 0.0308466 * c3
    return {
        "H22": 0.44505949 + 0.00146342 * c3 + 0.03084660 * s3,
        "H23": 0.0458097 + 0.000731712 * c3 + 0.0154233 * s3,
        "H33": 0.0458097,
        "C2(2,3)": c2_23,
        "C2(3,3)": c2_23 / 2,
        "C3(2,2)": -c2_23 / 2,
        "C1(1,1)": 0.0,
        "G1": 0.0,
        "G2": g * (0.00243904 * s2 * s3 - 0.0514110 * s2 * c3 + 0.00233658 * s2 - 0.0514110 * s3 * c2
                   - 0.00243904 * c2 * c3 - 0.815265665 * c2),
    }


def odtu_appendix_entries(q: Sequence[float], g: float = ODTU_G) -> dict[str, float]:
    """Entries that appendix 4 prints as exact rationals (REDUCE output), at ``q`` (rad).

    ``G3``: the appendix's denominator reads 156250000 in the OCR; its own echo of the inputs
    (``MX3 = 38110/15625000``, ``MY3 = −803297/15625000``) shows one spurious zero, so
    15625000 is used."""
    s2, c2, s3, c3 = _trig(q)
    return {
        "H22": (77116512 * s3 + 3658560 * c3 + 1112648725) / 2500000000,
        "H13": (247962947 * s2 * s3 + 17125735 * s2 * c3 + 17125735 * s3 * c2 - 247962947 * c2 * c3) / 62500000000,
        "H33": 458097 / 10000000,
        "C2(2,3)": 309 * (-370 * s3 + 7799 * c3) / 78125000,
        "C2(3,3)": 309 * (-370 * s3 + 7799 * c3) / 156250000,
        "C3(2,2)": 309 * (370 * s3 - 7799 * c3) / 156250000,
        "C1(2,3)": (-17125735 * s2 * s3 + 247962947 * s2 * c3 + 247962947 * s3 * c2 + 17125735 * c2 * c3)
        / 31250000000,
        "G2": g * (2439040 * s2 * s3 - 51411008 * s2 * c3 + 2336580 * s2 - 51411008 * s3 * c2
                   - 2439040 * c2 * c3 - 815265665 * c2) / 1e9,
        "G3": g * (38110 * s2 * s3 - 803297 * s2 * c3 - 803297 * s3 * c2 - 38110 * c2 * c3) / 15625000,
    }


# ---------------------------------------------------------------------- planar 3R (Fig. 2.3)
#: g = 10 in the plane of motion; region [0, 2π]³; unit weights
PLANAR_3R_G = 10.0
PLANAR_3R_REGION: tuple[tuple[float, float], ...] = ((0.0, 2 * PI),) * 3


def planar_3r_le(a12: float, a23: float, m: Sequence[float], x: Sequence[float], y: Sequence[float]) -> float:
    """Eq. 2.41, the closed-form LE of the planar 3R arm (OCR errors corrected;
    ``docs/method.md`` §5.6): link lengths a12, a23 (m), masses m (kg), centres of mass
    (x_i, y_i) in B_i (m)."""
    m1, m2, m3 = m
    x1, x2, x3 = x
    y1, y2, y3 = y
    return (a12**2 * (50*m2**2 + 100*m2*m3 + 50*m3**2 + 6*a23**2*m3**2 + 12*a23*m2*m3*x2
                      + 6*m2**2*x2**2 + 6*m2**2*y2**2 + 12*m3**2*x3**2 + 12*m3**2*y3**2)
            + 100*a12*m1*x1*(m2 + m3) + a23**2*(100*m3**2 + 22*m3**2*x3**2 + 22*m3**2*y3**2)
            + 200*a23*m2*m3*x2 + 50*m1**2*(x1**2 + y1**2) + 100*m2**2*(x2**2 + y2**2)
            + 150*m3**2*(x3**2 + y3**2))


def planar_3r_linear_masses(a12: float, a23: float, m1: float, x1: float, x2: float) -> tuple[float, float]:
    """Eq. 2.44–2.46: with y1 = y2 = x3 = y3 = 0, LE = 0 exactly when
    ``m2 = m1 x1 a23 / (a12 (x2 − a23))`` and ``m3 = −m1 x1 x2 / (a12 (x2 − a23))`` (kg)."""
    d = a12 * (x2 - a23)
    return m1 * x1 * a23 / d, -m1 * x1 * x2 / d


# ---------------------------------------------------------------------- Lipkin-Duffy sizes (§2.3)
#: ``(terms in LD form, terms expanded)``: kinetic energy of a point mass at O_3 of a general
#: 6R arm (expanded and collected), the same at O_6 (expanded, before collecting), and all the
#: equations of a general 3R arm (LD notation with grouping, and neither)
LD_TERM_COUNTS: dict[str, tuple[int, int]] = {"m3_at_O3": (9, 103), "m6_at_O6": (45, 640306),
                                              "general_3R": (409, 1229)}

# ---------------------------------------------------------------------- base parameters
#: the PUMA 560's 60 inertial parameters reduce to 36 base parameters (eq. 2.18–2.19)
PUMA560_BASE_PARAMETERS = (60, 36)

# ---------------------------------------------------------------------- simulation (ch. 3)
#: the report's step experiment on the ODTÜ-ASELSAN arm: steps from home (deg), PD gains
#: per joint (N·m/rad, N·m·s/rad), run time and output interval (s)
STEP_DEG = (30.0, 45.0, 60.0)
STEP_KP = (10.0, 10.0, 10.0)
STEP_KV = (1.0, 1.0, 1.0)
STEP_T_FINAL = 5.0
STEP_DT = 0.1
#: the m3 sweep of Fig. 3.5: 0 … 10 kg in steps of 0.5 kg
M3_SWEEP_KG = (0.0, 10.0, 0.5)

# ---------------------------------------------------------------------- identification (ch. 4)
#: the shunt resistor through which motor currents were measured (Ω)
SHUNT_OHM = 4.7
