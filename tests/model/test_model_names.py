"""A model name that is not found: the error suggests the known names (case-insensitive)."""
from __future__ import annotations

import pytest

from linearity.model.errors import ModelError
from linearity.model.names import did_you_mean
from linearity.model.robot import load_robot

NAMES = ["odtu_aselsan", "planar_3r", "puma560", "panda", "panda_collision", "ur3", "ur5", "ur5_gripper"]


@pytest.mark.parametrize("spec, expect", [("UR5", " (did you mean 'ur5'?)"), ("Panda", " (did you mean 'panda'?)"),
                                          ("odtu", " (did you mean 'odtu_aselsan'?)"),
                                          ("pumma560", " (did you mean 'puma560'?)"), ("xyzzy", "")])
def test_did_you_mean(spec, expect):
    assert did_you_mean(spec, NAMES) == expect


def test_unknown_model_error_names_the_near_one():
    with pytest.raises(ModelError, match=r"unknown model 'UR5' \(did you mean 'ur5'\?\)"):
        load_robot("UR5")
