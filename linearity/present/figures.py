"""Figures: a matplotlib figure saved atomically, an Agg figure without pyplot, and pyplot
with the Agg backend.  The only place outside the drawing modules of ``present`` that starts
matplotlib."""
from __future__ import annotations

import os
from pathlib import Path

from .._util.atomic import _atomic
from .._util.errors import UserError


def save_figure(fig, path: str | os.PathLike, dpi: int = 130, tight: bool = True) -> Path:
    """Save a matplotlib figure to ``path`` atomically (format from the suffix, default png)
    and close it.  ``tight``: crop to the drawn area (``bbox_inches="tight"``, a second draw)."""
    import sys
    path = Path(path)
    suffix = path.suffix or ".png"
    try:
        return _atomic(path, lambda tmp: fig.savefig(tmp, dpi=dpi, bbox_inches="tight" if tight else None,
                                                      format=suffix.lstrip(".")), suffix=suffix)
    except ValueError as e:  # unknown image format
        raise UserError(f"cannot write figure {path}: {e}") from None
    finally:
        plt = sys.modules.get("matplotlib.pyplot")   # a figure() figure is not pyplot's to close
        if plt is not None:
            plt.close(fig)


def figure(figsize: tuple[float, float]):
    """A matplotlib ``Figure`` on an Agg canvas, without importing ``pyplot`` (0.7 s of import
    and its global figure registry: the figure is freed when it is dropped)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def pyplot():
    """matplotlib.pyplot with the non-interactive Agg backend."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt
