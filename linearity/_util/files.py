"""The old home of the file helpers, now split by concept; these names are re-exported for the
modules that still import them from here (``present/``, ``design/parts.py``,
``design/pipeline.py``, ``model/springs.py``, ``model/catalogue.py``, ``studies/``).  New code
imports from the module that defines the name:

* :mod:`linearity._util.run`: one command run's state (``run_scope``, ``forced``, …);
* :mod:`linearity._util.reading`: input files read safely, with size caps;
* :mod:`linearity._util.toml_limits`: TOML text with a size and a nesting cap;
* :mod:`linearity._util.paths`: path checks (``check_output``) and safe names;
* :mod:`linearity._util.atomic`: single files written atomically;
* :mod:`linearity._util.locks` and :mod:`linearity._util.folder_swap`: the steps of an output
  folder run;
* :mod:`linearity._util.outputs`: the outputs of one run, loose files or a folder of its own.

Patch a name where it is looked up (its own module), not here: a patch on a re-exported name
changes nothing.
"""
from __future__ import annotations

from .atomic import _atomic, atomic_write, new_file_mode, write_output
from .outputs import STDOUT, Outputs, output_folder, outputs
from .paths import NAME_MAX, PATH_MAX, SAFE_NAME, check_output, safe_name
from .reading import MAX_DATA_BYTES, MAX_TABLE_BYTES, check_input, read_input, read_input_text
from .run import forced, note_input, run_scope, stdout_taken, trusted_xacro
from .toml_limits import MAX_TOML_BYTES, MAX_TOML_DEPTH, check_toml_text

__all__ = [
    "MAX_DATA_BYTES", "MAX_TABLE_BYTES", "MAX_TOML_BYTES", "MAX_TOML_DEPTH", "NAME_MAX", "PATH_MAX",
    "SAFE_NAME", "STDOUT", "Outputs", "_atomic", "atomic_write", "check_input", "check_output",
    "check_toml_text", "forced", "new_file_mode", "note_input", "output_folder", "outputs",
    "read_input", "read_input_text", "run_scope", "safe_name", "stdout_taken", "trusted_xacro",
    "write_output",
]
