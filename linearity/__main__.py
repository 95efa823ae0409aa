"""``python -m linearity`` is the ``linearity`` command."""
from .cli.main import main

if __name__ == "__main__":
    raise SystemExit(main())
