"""Saving figures: the one place where the CLI and the report write the ``Figure`` objects that library functions
return (library functions never save, choose a backend or leave a pyplot figure open)."""

from __future__ import annotations

from pathlib import Path

from granwave.files import atomic_write


def save(figures: dict, folder: Path | str) -> list[Path]:
    """Write each ``{file name: Figure}`` into ``folder`` at the figure's own dpi; the paths, in order.

    A figure made through pyplot is closed after it is written, so a long run leaves no figure open."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in figures.items():
        path = folder / name
        atomic_write(path, lambda p, fig=fig: fig.savefig(p, dpi="figure"))
        if fig.canvas.manager is not None:        # a pyplot figure: free it
            import matplotlib.pyplot as plt
            plt.close(fig)
        paths.append(path)
    return paths
