"""The one way the library writes a figure: cropped to what was drawn, atomically, then closed.

``bbox_inches="tight"`` grows or shrinks the saved canvas to the figure's drawn artists, so a long axis
label, a two-line title or a legend placed outside the axes is never cut off at the canvas edge."""

from __future__ import annotations

from pathlib import Path

from tensorsyn.runs import atomic_write

PAD_INCHES = 0.1  # margin around the drawn artists in the saved image


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` to ``path`` (the format from its suffix, PNG without one) and close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    try:
        return atomic_write(path, lambda f: fig.savefig(f, format=path.suffix.lstrip(".") or "png", dpi=dpi,
                                                        bbox_inches="tight", pad_inches=PAD_INCHES))
    finally:
        plt.close(fig)
