"""The design report's text (docs/cli.md): solver rounding is neither a change nor a body."""
from __future__ import annotations

from linearity.present.design_text import _body_mass, changed_parameters


def _p(name, before, after):
    return {"name": name, "before": before, "after": after}


def test_unchanged_rows_are_not_in_the_changed_table():
    """The ODTÜ attachment design: an unused slider of 8.28e-11 kg moves YY3 by 1e-12 and M3 by
    1.7e-10: not changes; a true change of 1e-7 on a 1e-3 quantity is."""
    params = [_p("YY3", 0.00590876, 0.00590876 + 1.2e-12), _p("M3", 3.296, 3.296 + 1.66e-10),
              _p("M2", 4.327, 14.327), _p("XY2", 0.0, 2.0e-17), _p("XX2", 1e-3, 1e-3 + 1e-7),
              _p("XX3", 0.0431471, 0.0431471)]
    assert [p["name"] for p in changed_parameters(params)] == ["M2", "XX2"]


def test_a_body_below_the_mass_floor_is_unused():
    rep = {"bodies": [{"mass_each": 5.0}, {"mass_each": 8.28289e-11}, {"mass_each": 1e-7}],
           "links": [{"mass_after": 14.327}, {"mass_after": 3.296}]}
    assert _body_mass(rep["bodies"][0], rep) == 5.0
    assert _body_mass(rep["bodies"][1], rep) == "0 (unused)"
    assert _body_mass(rep["bodies"][2], rep) == 1e-7      # 7e-9 of the largest mass: a (small) body


def test_static_torque_noise_prints_as_zero_and_small_true_values_do_not():
    from linearity.present.design_text import torque_text
    lv = {"mass": 0.0, "rms_before": [5.7e-16, 36.9, 1e-7], "rms_after": [7.8e-15, 10.3, 2e-6],
          "peak_before": [2.7e-15, 59.2, 3e-7], "peak_after": [4.1e-14, 17.3, 4e-6], "rms_change_pct": -69.1}
    line = torque_text({"static_torque": {"configurations": 256, "levels": [lv]}})[1]
    assert "RMS 0 36.9 1e-07 -> 0 10.3 2e-06" in line        # 1e-7 of a 59 N·m table is a value, 1e-14 is not
    assert "peak 0 59.2 3e-07 -> 0 17.3 4e-06" in line
    small = dict(lv, rms_before=[1e-3, 1e-10], rms_after=[2e-4, 1e-13], peak_before=[1e-3, 1e-10],
                 peak_after=[2e-4, 1e-13])
    line = torque_text({"static_torque": {"configurations": 256, "levels": [small]}})[1]
    assert "RMS 0.001 1e-10 -> 0.0002 0 " in line             # 1e-7 of a 1e-3 scale prints; 1e-10 of it is 0
