"""The ``linearity`` command line: :func:`main` in :mod:`.main`, one module per subcommand."""
from .main import main

__all__ = ["main"]
