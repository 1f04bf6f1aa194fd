"""What every figure shares: the non-interactive backend, new axes and writing the file.

The Agg backend is chosen here, once, before pyplot is imported, so that no figure
module depends on the import order of another and none needs a display.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

#: Resolution of every written picture (dots per inch).
DPI = 110


def subplots(*args: Any, **kwargs: Any) -> tuple[Figure, Any]:
    """A new figure and its axes, as :func:`matplotlib.pyplot.subplots` (Agg backend)."""
    return plt.subplots(*args, **kwargs)


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Lay out, write (creating its folder) and close a figure; the path written."""
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path
