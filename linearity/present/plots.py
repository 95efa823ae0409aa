"""Generic figures of the index (matplotlib, Agg backend; files written completely or not at all)."""
from __future__ import annotations

import numpy as np

from .figures import pyplot as _pyplot
from .figures import save_figure
from .labels import pair_label


def contributions_heatmap(contrib: dict[str, np.ndarray], path, title: str = "",
                          label: str = "contribution to LE (grey: none)") -> None:
    """Three panels (H, C, G) of per-entry contributions to LE (log colour scale); ``label``
    names the colour bar (e.g. the torque index's shares, N²·m²)."""
    from matplotlib.colors import LogNorm
    plt = _pyplot()
    H, C, G = contrib["H"], contrib["C"], contrib["G"][:, None]
    allv = np.concatenate([H.ravel(), C.ravel(), G.ravel()])
    pos = allv[allv > 0]
    vmax = pos.max() if pos.size else 1.0
    vmin = max(pos.min() if pos.size else 1e-12, vmax * 1e-8)
    n = H.shape[0]
    fig, axes = plt.subplots(1, 3, figsize=(3 + 0.45 * (n + C.shape[1] + 1), 3 + 0.3 * n),
                             gridspec_kw={"width_ratios": [n, C.shape[1], 1.2]})
    pairs = [(i, j) for i in range(n) for j in range(i, n)]     # the q̇² order of C's columns
    cmap = plt.get_cmap("viridis").with_extremes(bad="#dddddd")  # grey: entries that contribute nothing
    for ax, arr, name in zip(axes, (H, C, G), ("H", "C", "G")):
        shown = np.ma.masked_where(arr <= 0, np.clip(arr, vmin, None))
        im = ax.imshow(shown, norm=LogNorm(vmin=vmin, vmax=vmax), cmap=cmap)
        ax.set_title(name)
        ax.set_yticks(range(n), [str(i + 1) for i in range(n)])
        if name == "C":
            ax.set_xticks(range(len(pairs)), [pair_label(i, j, n) for i, j in pairs], rotation=90, fontsize=7)
        elif name == "H":
            ax.set_xticks(range(n), [str(i + 1) for i in range(n)])
        else:
            ax.set_xticks([])
    fig.colorbar(im, ax=axes, shrink=0.8, label=label)
    if title:
        fig.suptitle(title)
    save_figure(fig, path)
