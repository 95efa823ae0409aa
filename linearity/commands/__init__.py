"""One module per CLI subcommand; see :mod:`linearity.cli`."""
