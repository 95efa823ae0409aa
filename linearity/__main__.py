"""``python -m linearity`` is the ``linearity`` command."""
from .cli import main

raise SystemExit(main())
