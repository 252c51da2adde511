"""The one matplotlib set-up of lvs_ros: files only (the Agg backend, no display needed), and
figures saved the same way everywhere."""
from __future__ import annotations

import pathlib


def pyplot():
    """matplotlib.pyplot on the Agg backend (imported on first use: plotting is optional)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save(fig, path, dpi: int = 100, **savefig) -> pathlib.Path:
    """Write the figure to path (its folder made if needed), close it, return the path."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, **savefig)
    pyplot().close(fig)
    return path
