"""Presentation, at the end of the data flow: nothing here computes a result.

* :mod:`.tables` — plain fixed-width text tables and matrices;
* :mod:`.jsonable` — numpy values and result objects → JSON-ready Python;
* :mod:`.labels` — names of the entries of H, C, G (``H12``, ``C2(1,3)``, ``G1``);
* :mod:`.text` — readable text of a robot, an index, a set of conditions;
* :mod:`.plots` — generic figures of the index (matplotlib, imported when a figure is drawn);
* :mod:`.simulation_plots` — the simulation study's figures (Fig. 3.4, Fig. 3.5).

The library's result objects call these from their ``__str__`` and ``to_dict``; the command
line, the studies and the notebooks print with them.
"""
from __future__ import annotations

from .jsonable import dumps, jsonable  # (the functions of linearity._util.jsonable)
from .labels import entry_label, entry_labels, pair_label
from .tables import matrix_text, table

__all__ = ["dumps", "jsonable", "entry_label", "entry_labels", "pair_label", "matrix_text", "table"]
