"""Shared figure helpers: a headless pyplot and PNG + PDF output."""

from pathlib import Path


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save(fig, stem, dpi=150):
    """Write ``stem.png`` and ``stem.pdf``, close the figure, return the paths."""
    paths = []
    for ext in ("png", "pdf"):
        p = Path(stem).with_suffix("." + ext)
        fig.savefig(p, dpi=dpi, bbox_inches="tight")
        paths.append(str(p))
    pyplot().close(fig)
    return paths


def loglog_axes(ax, xlabel, ylabel, title=None):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
