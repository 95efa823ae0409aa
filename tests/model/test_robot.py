"""The robot models shipped in ``models/``: frames, limits, parameters, consistency, and the
ODTÜ-ASELSAN equations printed in the report (docs/method.md §5.7, report appendix 4).

Everything dynamic here is computed with Pinocchio directly (CRBA, RNEA, generalized
gravity); the expected values come from the report / the cited sources,
not from the generator script.
"""
from __future__ import annotations

import importlib.util
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from _support import assert_same_numbers
from linearity._util.pin import pin
from linearity.model.params import InconsistentInertiaError, PhysicalConsistencyWarning
from linearity.model.names import MODELS_DIR
from linearity.model.robot import load_robot
from linearity.present.labels import entry_labels
from linearity.testing import reference as ref

PI = math.pi
RNG_SEED = 20261213


# ------------------------------------------------------------------ helpers
def _load_clean(name: str):
    """Load a model and fail on any warning (these models must be physically consistent)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return load_robot(name)


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    T = np.eye(4)
    T[0:2, 0:2] = [[c, -s], [s, c]]
    return T


def _tx(a):
    T = np.eye(4)
    T[0, 3] = a
    return T


def _tz(a):
    T = np.eye(4)
    T[2, 3] = a
    return T


def _mdh_chain(dh, q):
    """Frames B_1..B_N in the base: product of RotX(α)·TransX(a)·RotZ(θ)·TransZ(S)."""
    T = np.eye(4)
    out = []
    for (alpha, a, S), th in zip(dh, q):
        T = T @ _rx(alpha) @ _tx(a) @ _rz(th) @ _tz(S)
        out.append(T.copy())
    return out


def _check_frames(robot, dh, n_samples=5):
    """Pinocchio's joint frames are the modified-DH frames B_j, joint angle = θ_j."""
    m = robot.model
    d = m.createData()
    rng = np.random.default_rng(RNG_SEED)
    for q in rng.uniform(-PI, PI, (n_samples, robot.n)):
        pin.forwardKinematics(m, d, q)
        for j, T in enumerate(_mdh_chain(dh, q), start=1):
            np.testing.assert_allclose(d.oMi[j].homogeneous, T, atol=1e-14)


def _H(model, q):
    d = model.createData()
    H = pin.crba(model, d, np.asarray(q, dtype=float))
    return np.triu(H) + np.triu(H, 1).T


def _G(model, q):
    return pin.computeGeneralizedGravity(model, model.createData(), np.asarray(q, dtype=float)).copy()


def _christoffel(model, q):
    """Γ[r, i, j] from RNEA with q̈ = 0 and g = 0 (exact: c(q, v) is a quadratic form in v)."""
    m0 = model.copy()
    m0.gravity = pin.Motion.Zero()
    d0 = m0.createData()
    n = m0.nv
    E = np.eye(n)
    z = np.zeros(n)
    q = np.asarray(q, dtype=float)

    def c(v):
        return pin.rnea(m0, d0, q, v, z).copy()

    gam = np.zeros((n, n, n))
    for i in range(n):
        gam[:, i, i] = c(E[i])
    for i in range(n):
        for j in range(i + 1, n):
            gam[:, i, j] = gam[:, j, i] = 0.5 * (c(E[i] + E[j]) - c(E[i]) - c(E[j]))
    return gam


def _C_report(model, q):
    """The report's C (N × N(N+1)/2): column (i,j), i≤j; 2Γ^r_ij for i<j, Γ^r_ii for i=j."""
    gam = _christoffel(model, q)
    n = model.nv
    cols = []
    for i in range(n):
        for j in range(i, n):
            cols.append(gam[:, i, i] if i == j else 2 * gam[:, i, j])
    return np.column_stack(cols), [(i + 1, j + 1) for i in range(n) for j in range(i, n)]


def _printed_close(value, printed, scale, rel=1e-6):
    """A number printed with ~7–9 significant digits: agree to rel × (size of its terms)."""
    assert abs(value - printed) <= rel * scale, (value, printed, scale)


# ------------------------------------------------------------------ generator in sync
def test_urdfs_are_the_generator_output():
    """The committed URDFs are what models/make_models.py writes (traceability): the same text,
    and the same numbers to 1e-12 relative (their last digit depends on the machine)."""
    spec = importlib.util.spec_from_file_location("make_models", MODELS_DIR / "make_models.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up while the script runs
    try:
        spec.loader.exec_module(mod)
    finally:
        sys.modules.pop(spec.name, None)
    for name, text in mod.build_all().items():
        assert_same_numbers(text, (MODELS_DIR / f"{name}.urdf").read_text(encoding="utf-8"),
                            rtol=1e-12, atol=1e-15, name=name)


def test_same_numbers_tolerates_the_last_digit_only():
    """The comparison above accepts machine-dependent last digits and nothing more."""
    assert_same_numbers('iyy="0.11861829655762499"', 'iyy="0.118618296557625"')
    with pytest.raises(AssertionError):
        assert_same_numbers('iyy="0.1186182966"', 'iyy="0.118618296557625"')
    with pytest.raises(AssertionError):
        assert_same_numbers('ixx="0.118618296557625"', 'iyy="0.118618296557625"')


# ------------------------------------------------------------------ ODTÜ-ASELSAN
#: the report's Table 3.1 and appendix 4 (linearity.testing.reference), independent of the generator
ODTU_TABLE = ref.ODTU_TABLE_3_1
ODTU_DH = list(ref.ODTU_DH)
#: size of each entry's terms (sum of |coefficients|; G for g = 1): printed digits agree to
#: ~1e-6 of it, exact rationals to ~1e-12
ODTU_SCALE = {"H22": 0.4774, "H23": 0.0619, "H33": 0.0458, "H13": 0.0043, "C2(2,3)": 0.0323,
              "C2(3,3)": 0.0162, "C3(2,2)": 0.0162, "C1(2,3)": 0.0085, "G2": 0.923, "G3": 0.1077}


def _odtu_pi_expected() -> np.ndarray:
    return ref.odtu_table_pi()


def test_odtu_joints_and_limits(odtu):
    r = odtu
    assert r.n == 3
    assert r.joint_types == ["revolute"] * 3
    assert r.continuous == [False] * 3
    assert r.link_names == ["link1", "link2", "link3"]
    np.testing.assert_allclose(r.limits(), [[0, 2 * PI], [-PI / 2, PI / 4], [-5 * PI / 4, PI / 4]],
                               rtol=0, atol=1e-15)
    np.testing.assert_array_equal(r.gravity, [0.0, 0.0, -9.81])
    assert np.all(r.model.effortLimit > 0) and np.all(r.model.velocityLimit > 0)


def test_odtu_frames_are_modified_dh(odtu):
    _check_frames(odtu, ODTU_DH)


def test_odtu_parameters_equal_table(odtu):
    r = odtu
    np.testing.assert_allclose(r.pi, _odtu_pi_expected(), rtol=0, atol=1e-12)
    assert r.param_names[:3] == ["XX1", "XY1", "XZ1"]


def test_odtu_link1_inconsistent_others_clean():
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        r = load_robot("odtu_aselsan")
    msgs = [str(w.message) for w in rec if issubclass(w.category, PhysicalConsistencyWarning)]
    assert len(msgs) == 1 and "'link1'" in msgs[0]
    assert "triangle inequality" in msgs[0]
    assert set(r.consistency) == {"link1"}
    with pytest.raises(InconsistentInertiaError, match="link1"):
        load_robot("odtu_aselsan", strict=True)
    # The broken inequality, from the table directly: principal CoM moments of link 1.
    x, y, z, m, XX, XY, YY, YZ, ZZ, XZ = ODTU_TABLE[1]
    c = np.array([x, y, z]) * 1e-3
    io = np.array([[XX, XY, XZ], [XY, YY, YZ], [XZ, YZ, ZZ]]) * 1e-6
    ic = io - m * (c @ c * np.eye(3) - np.outer(c, c))
    i1, i2, i3 = np.linalg.eigvalsh(ic)
    assert i1 > 0                      # positive definite …
    assert i1 + i2 < i3                # … but I1 + I2 >= I3 fails
    for j in (2, 3):                   # links 2 and 3 are physical
        x, y, z, m, XX, XY, YY, YZ, ZZ, XZ = ODTU_TABLE[j]
        c = np.array([x, y, z]) * 1e-3
        io = np.array([[XX, XY, XZ], [XY, YY, YZ], [XZ, YZ, ZZ]]) * 1e-6
        e = np.linalg.eigvalsh(io - m * (c @ c * np.eye(3) - np.outer(c, c)))
        assert e[0] > 0 and e[0] + e[1] >= e[2]


def _odtu_samples(n=6):
    rng = np.random.default_rng(RNG_SEED)
    qs = list(rng.uniform(-PI, PI, (n, 3)))
    qs.append(np.zeros(3))
    return qs


def _scale(label: str) -> float:
    return ODTU_SCALE[label] * (ref.ODTU_G if label.startswith("G") else 1.0)


def _odtu_entries(model, q) -> dict[str, float]:
    """Every entry of H, C, G at q from Pinocchio, by its label (``H22``, ``C2(2,3)``, ``G1``)."""
    C, _ = _C_report(model, q)
    mats = {"H": _H(model, q), "C": C, "G": _G(model, q)}
    return {lab: float(mats[kind][idx]) for kind, idx, lab in entry_labels(3)}


def test_odtu_printed_entries(odtu):
    """docs/method.md §5.7: the report's decimal H, C, G entries to their printed digits."""
    r = odtu
    for q in _odtu_samples():
        ours = _odtu_entries(r.model, q)
        for lab, printed in ref.odtu_printed_entries(q).items():
            if printed == 0.0:                     # C1(1,1) = G1 = 0
                assert abs(ours[lab]) < (1e-15 if lab.startswith("C") else 1e-14), lab
            else:
                _printed_close(ours[lab], printed, _scale(lab))
        # Γ^2_22 = ½∂H22/∂θ2 = 0 and Γ^3_33 = ½∂H33/∂θ3 = 0 (H22, H33 do not depend on θ2, θ3)
        assert abs(ours["C2(2,2)"]) < 1e-15 and abs(ours["C3(3,3)"]) < 1e-15


def test_odtu_appendix_entries_exact(odtu):
    """Report appendix 4: the entries printed as exact rationals, to 1e-12."""
    r = odtu
    for q in _odtu_samples():
        ours = _odtu_entries(r.model, q)
        for lab, exact in ref.odtu_appendix_entries(q).items():
            _printed_close(ours[lab], exact, _scale(lab), rel=1e-12)


def test_odtu_G3_from_the_printed_first_moments(odtu):
    """G3 = the link-3 terms of G2 (the same first moments MX3 = 0.00243904, MY3 = −0.0514110)."""
    r = odtu
    g = ref.ODTU_G
    for q in _odtu_samples():
        s2, c2, s3, c3 = math.sin(q[1]), math.cos(q[1]), math.sin(q[2]), math.cos(q[2])
        g3 = g * (0.00243904 * s2 * s3 - 0.0514110 * s2 * c3 - 0.0514110 * s3 * c2 - 0.00243904 * c2 * c3)
        _printed_close(_odtu_entries(r.model, q)["G3"], g3, _scale("G3"))


# ------------------------------------------------------------------ planar 3R
PLANAR_A = (0.4, 0.3)          # a12, a23 (m), documented in models/README.md
PLANAR_M = (3.0, 2.0, 1.0)      # kg
PLANAR_COM = ((0.2, 0.01), (0.15, -0.01), (0.1, 0.005))  # (x_i, y_i) in B_i, m; z_i = 0
PLANAR_DH = [(PI / 2, 0.0, 0.0), (0.0, 0.4, 0.0), (0.0, 0.3, 0.0)]


def _planar_closed_form(pi, q, g=9.81):
    """Hand-derived H, G of a planar 3R arm (parallel axes z1 = z2 = z3, horizontal) in the
    report's parameters: ZZ_i about O_i, MX_i = m_i x_i, MY_i = m_i y_i; a12, a23 from the
    model.  The plane's "up" is y1 at θ1 = 0 (gravity along −y1 there)."""
    p = np.asarray(pi).reshape(3, 10)
    ZZ = p[:, 5]
    MX, MY, M = p[:, 6], p[:, 7], p[:, 9]
    a12, a23 = PLANAR_A
    q1, q2, q3 = q
    c2, s2 = math.cos(q2), math.sin(q2)
    c3, s3 = math.cos(q3), math.sin(q3)
    c23, s23 = math.cos(q2 + q3), math.sin(q2 + q3)
    k2 = a12 * (MX[1] * c2 - MY[1] * s2)           # link 2 first moment seen from O_1
    k3 = a12 * (MX[2] * c23 - MY[2] * s23)         # link 3 from O_1
    l3 = a23 * (MX[2] * c3 - MY[2] * s3)           # link 3 from O_2
    m3a = a12 * a23 * M[2] * c2                    # point mass m3 at O_3 from O_1
    H = np.empty((3, 3))
    H[2, 2] = ZZ[2]
    H[1, 1] = ZZ[1] + ZZ[2] + M[2] * a23 ** 2 + 2 * l3
    H[1, 2] = ZZ[2] + l3
    H[0, 2] = ZZ[2] + k3 + l3
    H[0, 1] = ZZ[1] + ZZ[2] + M[2] * a23 ** 2 + k2 + k3 + 2 * l3 + m3a
    H[0, 0] = (ZZ.sum() + (M[1] + M[2]) * a12 ** 2 + M[2] * a23 ** 2
               + 2 * (k2 + k3 + l3 + m3a))
    H[1, 0], H[2, 0], H[2, 1] = H[0, 1], H[0, 2], H[1, 2]
    f1, f12, f123 = q1, q1 + q2, q1 + q2 + q3
    G3 = g * (MX[2] * math.cos(f123) - MY[2] * math.sin(f123))
    G2 = G3 + g * ((MX[1] + M[2] * a23) * math.cos(f12) - MY[1] * math.sin(f12))
    G1 = G2 + g * ((MX[0] + (M[1] + M[2]) * a12) * math.cos(f1) - MY[0] * math.sin(f1))
    return H, np.array([G1, G2, G3])


def test_planar_joints_frames_and_plane():
    r = _load_clean("planar_3r")
    assert r.n == 3 and r.joint_types == ["revolute"] * 3
    np.testing.assert_allclose(r.limits(), [[-PI, PI]] * 3, rtol=0, atol=1e-15)
    _check_frames(r, PLANAR_DH)
    # Joint axes horizontal; the plane of motion contains gravity.
    d = r.model.createData()
    pin.forwardKinematics(r.model, d, np.array([0.3, -1.0, 2.0]))
    for j in (1, 2, 3):
        z = d.oMi[j].rotation[:, 2]
        assert abs(z @ r.gravity) < 1e-14  # cos(π/2) rounding in the rpy
        np.testing.assert_allclose(np.abs(z), [0, 1, 0], atol=1e-15)


def test_planar_parameters_as_documented():
    r = _load_clean("planar_3r")
    p = r.pi.reshape(3, 10)
    np.testing.assert_allclose(p[:, 9], PLANAR_M, rtol=0, atol=1e-15)
    np.testing.assert_allclose(p[:, 6:8] / p[:, 9:10], PLANAR_COM, rtol=0, atol=1e-15)
    np.testing.assert_allclose(p[:, 8], 0, atol=1e-15)           # z_i = 0
    np.testing.assert_allclose(p[:, 2], 0, atol=1e-15)           # XZ = YZ = 0: planar bodies
    np.testing.assert_allclose(p[:, 4], 0, atol=1e-15)
    assert r.consistency == {}


def test_planar_H_G_closed_form():
    r = _load_clean("planar_3r")
    rng = np.random.default_rng(RNG_SEED)
    qs = [np.zeros(3)] + list(rng.uniform(-PI, PI, (8, 3)))
    for q in qs:
        Hc, Gc = _planar_closed_form(r.pi, q)
        np.testing.assert_allclose(_H(r.model, q), Hc, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(_G(r.model, q), Gc, rtol=1e-12, atol=1e-13)
    # at q = 0 the arm is stretched horizontally: G1 = g Σ (first moments about O_1)
    H0, G0 = _planar_closed_form(r.pi, np.zeros(3))
    m1, m2, m3 = PLANAR_M
    (x1, _), (x2, _), (x3, _) = PLANAR_COM
    a12, a23 = PLANAR_A
    assert G0[0] == pytest.approx(9.81 * (m1 * x1 + m2 * (a12 + x2) + m3 * (a12 + a23 + x3)), rel=1e-12)


# ------------------------------------------------------------------ PUMA 560
#: Armstrong, Khatib & Burdick (1986) in modified DH, as in Corke's mdl_puma560akb.m:
#: (alpha_{i-1}, a_{i-1}, d_i); masses; CoM; principal inertias about the CoM.
PUMA_DH = [(0, 0, 0), (-PI / 2, 0, 0.2435), (0, 0.4318, -0.0934), (PI / 2, -0.0203, 0.4331),
           (-PI / 2, 0, 0), (PI / 2, 0, 0)]
PUMA_M = (0.0, 17.4, 4.8, 0.82, 0.34, 0.09)
PUMA_R = ((0, 0, 0), (0.068, 0.006, -0.016), (0, -0.070, 0.014), (0, 0, -0.019), (0, 0, 0), (0, 0, 0.032))
PUMA_I = ((0, 0, 0.35), (0.13, 0.524, 0.539), (0.066, 0.0125, 0.066), (1.8e-3, 1.8e-3, 1.3e-3),
          (0.3e-3, 0.3e-3, 0.4e-3), (0.15e-3, 0.15e-3, 0.04e-3))
#: Corke's mdl_puma560.m limits (deg, Paul's standard-DH angles, from Wang & Chen 1991)
PUMA_LIM_STD = ((-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266))
PUMA_STD_DH = [(0, 0, PI / 2), (0, 0.4318, 0), (0.15005, 0.0203, -PI / 2), (0.4318, 0, PI / 2),
               (0, 0, -PI / 2), (0, 0, 0)]  # (d, a, alpha), standard DH


def _puma_akb_pi(m1=0.0, ixx1=0.0):
    out = []
    for j in range(6):
        m = PUMA_M[j] if j else m1
        c = np.array(PUMA_R[j], dtype=float)
        ic = np.diag(PUMA_I[j]).astype(float)
        if j == 0:
            ic[0, 0] = ic[1, 1] = ixx1
        io = ic + m * (c @ c * np.eye(3) - np.outer(c, c))
        out.append([io[0, 0], io[0, 1], io[0, 2], io[1, 1], io[1, 2], io[2, 2], *(m * c), m])
    return np.concatenate(out)


def test_puma_joints_frames_limits():
    r = _load_clean("puma560")
    assert r.n == 6 and r.joint_types == ["revolute"] * 6
    _check_frames(r, PUMA_DH)
    akb = np.array([[-160, 160], [-225, 45], [-45, 225], [-110, 170], [-100, 100], [-266, 266]])
    np.testing.assert_allclose(r.limits(), np.radians(akb), rtol=0, atol=1e-14)


#: Paul's standard DH of the PUMA 560 with AKB's own dimensions (d3 = S22 + S33, a3 = −a34,
#: d4 = S44): the same arm as PUMA_DH, written in the other convention
PUMA_STD_DH_AKB = [(0, 0, PI / 2), (0, 0.4318, 0), (0.2435 - 0.0934, 0.0203, -PI / 2), (0.4331, 0, PI / 2),
                   (0, 0, -PI / 2), (0, 0, 0)]
#: θ_akb = θ_std + PUMA_AKB_OFFSET, with the AKB base yawed by π about the vertical axis 1
PUMA_AKB_OFFSET = np.array([0, PI, PI, 0, 0, 0])


def _std_axis_lines(std_dh, q):
    """Joint axis lines (point, unit direction) of a standard-DH chain: axis i is z_{i−1}."""
    T = np.eye(4)
    lines = []
    for (dd, a, al), th in zip(std_dh, q):
        lines.append((T[:3, 3].copy(), T[:3, 2].copy()))
        T = T @ _rz(th) @ _tz(dd) @ _tx(a) @ _rx(al)
    return lines, T


def _mdh_axis_lines(dh, q, base=np.eye(4)):
    """Joint axis lines of a modified-DH chain: axis i is z_i through O_i."""
    frames = [base @ F for F in _mdh_chain(dh, q)]
    return [(F[:3, 3].copy(), F[:3, 2].copy()) for F in frames], frames[-1]


def _line_gap(l1, l2) -> tuple[float, float]:
    """(|u1 × u2|, distance of l2's point from line l1): both 0 when the lines coincide."""
    (p1, u1), (p2, u2) = l1, l2
    w = p2 - p1
    return float(np.linalg.norm(np.cross(u1, u2))), float(np.linalg.norm(w - (w @ u1) * u1))


def test_puma_angle_map_makes_every_axis_line_coincide():
    """θ_akb = θ_std + (0, π, π, 0, 0, 0) with the AKB base yawed by π: all six joint axis
    lines coincide as lines (point and direction, same sense), and the tool axis too."""
    rng = np.random.default_rng(RNG_SEED)
    for q in rng.uniform(-PI, PI, (20, 6)):
        std, T_std = _std_axis_lines(PUMA_STD_DH_AKB, q)
        akb, T_akb = _mdh_axis_lines(PUMA_DH, q + PUMA_AKB_OFFSET, base=_rz(PI))
        for (ps, us), (pa, ua) in zip(std, akb):
            assert max(_line_gap((ps, us), (pa, ua))) < 1e-12
            assert us @ ua == pytest.approx(1.0, abs=1e-12)         # same sense of rotation
        np.testing.assert_allclose(T_akb[:3, 2:], T_std[:3, 2:], atol=1e-12)   # tool axis and point
        # the flange frames differ by a half-turn about the tool axis only
        np.testing.assert_allclose(T_akb[:3, :3], T_std[:3, :3] @ _rz(PI)[:3, :3], atol=1e-12)
        # Corke's standard-DH numbers (d4 = 0.4318, d3 = 0.15005) differ from AKB's by ≤ 1.3 mm
        for l_std, l_akb in zip(_std_axis_lines(PUMA_STD_DH, q)[0], akb):
            angle, gap = _line_gap(l_std, l_akb)
            assert angle < 1e-12 and gap < 1.4e-3


def test_puma_sign_map_gives_a_mirror_image():
    """The sign map θ_akb = (1, −1, −1, 1, −1, 1)·θ_std aligns the axis *directions* only: the
    lines are up to ~0.3 m apart, because the two arms are then mirror images."""
    s = np.array([1, -1, -1, 1, -1, 1])
    rng = np.random.default_rng(RNG_SEED)
    worst = 0.0
    for q in rng.uniform(-PI, PI, (20, 6)):
        std, _ = _std_axis_lines(PUMA_STD_DH_AKB, q)
        akb, _ = _mdh_axis_lines(PUMA_DH, s * q)
        for l_std, l_akb in zip(std, akb):
            angle, gap = _line_gap(l_std, l_akb)
            assert angle < 1e-12
            worst = max(worst, gap)
    assert worst > 0.25


def test_puma_limits_map_modulo_a_turn():
    """Corke's standard-DH limits shifted by (0, π, π, 0, 0, 0) are the shipped AKB limits,
    θ2's interval moved by one full turn (−2π)."""
    shipped = _load_clean("puma560").limits()
    mapped = np.radians(np.array(PUMA_LIM_STD, dtype=float)) + PUMA_AKB_OFFSET[:, None]
    mapped[1] -= 2 * PI
    np.testing.assert_allclose(shipped, mapped, atol=1e-12)


def test_puma_le_box_unaffected_by_the_angle_map():
    """The LE box does not depend on which map is used: every entry of H, C, G is 2π-periodic
    in each angle (so θ2's interval may move by a turn) and independent of θ1 (so the base yaw
    changes nothing)."""
    from linearity.index.le import LinearityIndex
    r = _load_clean("puma560")
    li = LinearityIndex(r)
    shifted = r.limits().copy()
    shifted[1] += 2 * PI
    assert LinearityIndex(r, region=shifted, dynamics=li.dynamics).value() == pytest.approx(li.value(), rel=1e-12)
    dyn = li.dynamics
    rng = np.random.default_rng(RNG_SEED)
    for q in rng.uniform(-PI, PI, (3, 6)):
        q2 = q.copy()
        q2[0] += rng.uniform(-PI, PI)
        for f in (dyn.H, dyn.C, dyn.G):
            np.testing.assert_allclose(f(q2), f(q), rtol=0, atol=1e-12)
        q3 = q + 2 * PI * np.array([0, 1, -1, 0, 1, 0])
        np.testing.assert_allclose(dyn.H(q3), dyn.H(q), rtol=0, atol=1e-11)


def test_puma_parameters_are_akb():
    r = _load_clean("puma560")
    pi = r.pi.reshape(6, 10)
    # links 2–6 exactly AKB; link 1: ZZ1 = 0.35 about O_1 (the only link-1 number that acts)
    np.testing.assert_allclose(pi[1:], _puma_akb_pi().reshape(6, 10)[1:], rtol=0, atol=1e-12)
    assert pi[0, 5] == pytest.approx(0.35, abs=1e-15)
    np.testing.assert_allclose(pi[0, 6:9], 0, atol=1e-15)        # CoM on axis 1
    assert r.consistency == {}


def test_puma_link1_placeholder_is_dynamically_inert():
    """Link 1's placeholder mass and transverse inertia change no torque: the published
    link 1 (m1 = 0, only Izz = 0.35) gives the same RNEA everywhere."""
    r = _load_clean("puma560")
    model_pub = r.model.copy()           # the AKB/Corke numbers: m1 = 0, Ixx1 = Iyy1 = 0
    for j in range(6):
        model_pub.inertias[j + 1] = pin.Inertia(PUMA_M[j], np.array(PUMA_R[j], dtype=float),
                                                np.diag(PUMA_I[j]).astype(float))
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(5):
        q, v, a = rng.uniform(-PI, PI, (3, 6))
        t1 = pin.rnea(r.model, r.model.createData(), q, v, a)
        t2 = pin.rnea(model_pub, model_pub.createData(), q, v, a)
        np.testing.assert_allclose(t1, t2, rtol=1e-13, atol=1e-12)


def test_every_shipped_model_is_covered():
    assert sorted(p.stem for p in Path(MODELS_DIR).glob("*.urdf")) == ["odtu_aselsan", "planar_3r", "puma560"]


def test_puma_has_36_base_parameters():
    """The classic benchmark (docs/method.md §2): the 60 inertial parameters of the PUMA 560 reduce
    to 36 base parameters = the rank of the stacked joint-torque regressor."""
    r = _load_clean("puma560")
    m, d = r.model, r.model.createData()
    rng = np.random.default_rng(RNG_SEED)
    W = np.vstack([pin.computeJointTorqueRegressor(m, d, *rng.uniform(-PI, PI, (3, 6))).copy()
                   for _ in range(30)])
    sv = np.linalg.svd(W, compute_uv=False)
    assert W.shape[1] == 60
    assert int(np.sum(sv > 1e-9 * sv[0])) == 36


def test_mimic_grippers_are_locked_by_default():
    """baxter and talos_arm: the gripper's driving joint and its mimic followers are locked."""
    from linearity.model.errors import ModelError
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bax = load_robot("baxter")
        tal = load_robot("talos_arm")
    assert bax.n == 15 and not any("gripper" in j for j in bax.joint_names)
    assert {"l_gripper_r_finger_joint", "r_gripper_r_finger_joint"} <= set(bax.locked)
    assert tal.n == 6 and "gripper_left_joint" in tal.locked
    from linearity.model.errors import ModelNote
    with pytest.warns(ModelNote, match="kept as independent joints"):
        assert load_robot("baxter", lock=[]).n == 19    # --lock none keeps every joint
    with pytest.raises(ModelError, match="mimic"):
        load_robot("baxter", lock=[], mimic="couple").require_uncoupled("the index")


def test_known_robot_locks_apply_only_to_its_own_file(tmp_path):
    """An OEM baxter.urdf without example-robot-data's gripper joints loads with nothing
    locked; the known robot, by name or by the path of its own file, keeps its default."""
    from linearity.model.names import default_lock, resolve
    other = tmp_path / "baxter.urdf"
    other.write_text((MODELS_DIR / "planar_3r.urdf").read_text())
    r = load_robot(str(other))
    assert r.n == 3 and r.locked == []
    name, own = resolve("baxter")
    assert default_lock("baxter", own) and default_lock("baxter", other) == ()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert load_robot(str(own)).n == load_robot("baxter").n == 15
