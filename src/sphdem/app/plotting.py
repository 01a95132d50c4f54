"""The one way sphdem writes a figure: save_figure lays it out, writes the PNG and closes it.

Observers (FIGURE_OBSERVERS) see each figure before it is closed: the tests use one to read
what a figure shows (figure_contents: axes labels, the data of each line and scatter) rather
than the size of its file."""
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

#: PNG resolution of every figure [dots per inch]
FIGURE_DPI = 120
#: callables observer(fig, path), called for each figure saved
FIGURE_OBSERVERS: list = []


def save_figure(fig, path) -> Path:
    """Lay out, write `path` (PNG), tell the observers, close; returns the path."""
    path = Path(path)
    if not any(ax.name == "3d" for ax in fig.axes):  # a 3D axes is laid out by its caller
        fig.tight_layout()
    fig.savefig(path, dpi=FIGURE_DPI)
    for observer in FIGURE_OBSERVERS:
        observer(fig, path)
    plt.close(fig)
    return path


def figure_contents(fig) -> list[dict]:
    """Per axes (colour bars left out): its labels and title, each line's (label, x, y), each
    collection's points (a scatter's offsets, one per marker) and its count of shapes (a
    PatchCollection's circles; a scatter has one shape, repeated at its points)."""
    contents = []
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            continue
        lines = [(line.get_label(), np.asarray(line.get_xdata(), float),
                  np.asarray(line.get_ydata(), float)) for line in ax.get_lines()]
        points = [np.asarray(c.get_offsets(), float) for c in ax.collections]
        shapes = [len(c.get_paths()) for c in ax.collections]
        contents.append({"xlabel": ax.get_xlabel(), "ylabel": ax.get_ylabel(),
                         "title": ax.get_title(), "lines": lines, "points": points,
                         "shapes": shapes})
    return contents
