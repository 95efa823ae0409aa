"""The examples at the end of every subcommand's ``--help``: lines of the README tour and the
docs, as written there (``tests/cli/test_help_examples.py`` checks that each is a docs line
and runs it)."""
from __future__ import annotations

import argparse

#: command → its examples (two or three docs lines, without their comments)
EXAMPLES: dict[str, tuple[str, ...]] = {
    "info": ("linearity info odtu_aselsan",
             "linearity info models/xacro/two_link_description/urdf/two_link.urdf.xacro --xacro-arg tip_mass:=0.5"),
    "dynamics": ("linearity dynamics odtu_aselsan --q -0.5,0.2,1",
                 "linearity dynamics ur5 --q 0,0.1,0.2,0.3,0.4,0.5 --engine ld"),
    "index": ("linearity index odtu_aselsan --plot out/le.png",
              "linearity index ur5 --torque --amax 5",
              "linearity index ur5 --payload 5@6:0,0,0.05"),
    "conditions": ("linearity conditions odtu_aselsan --free 2,3",
                   "linearity conditions planar_3r --free 2,3 --json"),
    "equations": ("linearity equations odtu_aselsan --expand semi --format text",
                  "linearity equations planar_3r --symbolic all --format python -o out/eq.py"),
    "baseparams": ("linearity baseparams puma560",
                   "linearity baseparams planar_3r --json"),
    "optimize": ("linearity optimize studies/designs/odtu_aselsan_attachment.toml --out out/odtu_aselsan --html",
                 "linearity optimize studies/designs/ur5_springs_nonadjacent.toml --out out/ur5_springs --html"),
    "simulate": ("linearity simulate odtu_aselsan --step 30,-45,-60 --kp 10,10,10 --kv 1,1,1 --duration 5 "
                 "--plot out/step.png",
                 "linearity simulate odtu_aselsan --actuators models/odtu_aselsan_actuators.toml --voltage "
                 "1.5,0.5,1.1 --q0 0,-90deg,-225deg --duration 7"),
    "sweep": ("linearity sweep odtu_aselsan --param M3 --values 0:10:0.5 --step 30,-45,-60 --kp 10,10,10 "
              "--kv 1,1,1 --plot out/pi_vs_le.png --jobs 2",
              "linearity sweep planar_3r --param M3 --values 1:3:1 --step 30,30,30 --kp 10,10,10 --kv 1,1,1 "
              "--duration 1"),
    "identify": ("linearity identify odtu_aselsan --simulate --excitation fourier --noise-tau 0.05 --consistent",
                 "linearity identify planar_3r --simulate --positions-only --starts 1 --duration 8 --dt 0.002 "
                 "--seed 1 --csv out/exp1.csv"),
    "view": ("linearity view panda -o out/panda.png",
             "linearity view ur5 --q 0,-pi/4,pi/3,0,pi/2,0 -o out/ur5.html"),
    "export": ("linearity export panda -o out/panda.xml",
               "linearity export models/xacro/two_link_description/urdf/two_link.urdf.xacro -o out/two_link.xml"),
}


def add_examples(name: str, p: argparse.ArgumentParser) -> None:
    """End ``p``'s help with the examples of command ``name`` (kept as written)."""
    lines = EXAMPLES.get(name)
    if lines:
        p.epilog = "examples (README.md, docs/):\n" + "\n".join(f"  {ln}" for ln in lines)
        p.formatter_class = argparse.RawDescriptionHelpFormatter
