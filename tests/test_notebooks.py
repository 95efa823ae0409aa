"""The design notebooks execute (so they cannot rot)."""
from __future__ import annotations

import pytest
from _support import NOTEBOOKS

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")



@pytest.mark.slow
@pytest.mark.parametrize("name", ["planar_3r.ipynb", "odtu_aselsan_design.ipynb", "ur5_balancing.ipynb"])
def test_notebook_executes(name):
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                                     resources={"metadata": {"path": str(NOTEBOOKS)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors
