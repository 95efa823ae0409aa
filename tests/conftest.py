import warnings

import pytest

warnings.filterwarnings("ignore", message="to-Python converter for", category=RuntimeWarning)


@pytest.fixture(scope="session")
def odtu():
    """The ODTÜ-ASELSAN robot (its published link 1 is inconsistent: that warning is silenced)."""
    from linearity.model.robot import load_robot
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot("odtu_aselsan")


@pytest.fixture(scope="session")
def design_dir(tmp_path_factory):
    """The ODTÜ attachment design, solved once (one start), with report.html."""
    from _support import DESIGNS

    from linearity.cli.main import main

    out = tmp_path_factory.mktemp("odtu_design")
    rc = main(["optimize", str(DESIGNS / "odtu_aselsan_attachment.toml"), "--out", str(out),
               "--multistart", "1", "--no-plots", "--html", "--json"])
    assert rc == 0
    return out
