import warnings

import pytest

warnings.filterwarnings("ignore", message="to-Python converter for", category=RuntimeWarning)


@pytest.fixture(scope="session")
def odtu():
    """The ODTÜ-ASELSAN robot (its published link 1 is inconsistent: that warning is silenced)."""
    from linearity.models import load_robot
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot("odtu_aselsan")
