"""Small design files shared by several tests (TOML text, for ``loads_design``)."""

#: planar 3R over 0-2 kg on link 3: s01's stiffness and s13's point on link 1 re-set per level
ADJUSTABLE = """
model = "planar_3r"
name = "lv"
[payload]
mass = [0, 2]
link = 3
point = [0.3, 0.0, 0.0]
levels = 3
[[springs]]
name = "s01"
from = 0
to = 1
stiffness = [0, 5000]
at_from = [0.0, 0.0, 0.1]
at_to = [0.1, 0.0, 0.0]
adjust = "stiffness"
[[springs]]
name = "s13"
from = 1
to = 3
stiffness = [0, 5000]
rail_from = [[0.3, -0.1, 0.0], [0.3, 0.1, 0.0]]
at_to = [0.1, 0.0, 0.0]
adjust = "from"
"""
