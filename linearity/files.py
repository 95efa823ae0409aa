"""Output files, written completely or not at all: a temporary file in the same folder,
then an atomic rename.  A folder or file that cannot be written is a :class:`UserError`."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import UserError


def atomic_write(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write text (UTF-8) or bytes to ``path`` atomically."""
    path = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    return _atomic(path, lambda tmp: Path(tmp).write_bytes(raw))


def save_figure(fig, path: str | os.PathLike, dpi: int = 130) -> Path:
    """Save a matplotlib figure to ``path`` atomically (format from the suffix, default png)
    and close it."""
    import matplotlib.pyplot as plt
    path = Path(path)
    suffix = path.suffix or ".png"
    try:
        return _atomic(path, lambda tmp: fig.savefig(tmp, dpi=dpi, bbox_inches="tight",
                                                      format=suffix.lstrip(".")), suffix=suffix)
    except ValueError as e:  # unknown image format
        raise UserError(f"cannot write figure {path}: {e}") from None
    finally:
        plt.close(fig)


def pyplot():
    """matplotlib.pyplot with the non-interactive Agg backend."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _atomic(path: Path, write, suffix: str = ".tmp") -> Path:
    folder = path.parent if str(path.parent) else Path(".")
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=suffix)
        os.close(fd)
        write(tmp)
        os.replace(tmp, path)
        tmp = None
    except OSError as e:
        raise UserError(f"cannot write {path}: {e.strerror or e}") from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
    return path
