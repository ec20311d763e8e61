"""Matplotlib figures from typed results (only :mod:`fts_tool.cli` and
:mod:`fts_tool.workflows` import this package).

Every function returns a ``matplotlib.figure.Figure`` built without pyplot (no global state,
no GUI backend); :func:`figure_bytes` renders one for the output transaction.
"""

from __future__ import annotations

import io
import os
from typing import Any

__all__ = ["figure_bytes", "new_figure", "prepare_matplotlib"]

_PREPARED = False


def prepare_matplotlib() -> None:
    """Import matplotlib so that the environment cannot break or clutter a run.

    - ``MPLBACKEND`` is not read: fts draws on the Agg canvas without pyplot, so no backend
      is used, and an invalid one (``MPLBACKEND=bogus``) made the import fail;
    - matplotlib's log records get a ``NullHandler``: with a read-only or missing HOME or
      MPLCONFIGDIR it logs that it made a temporary cache directory, which Python's
      last-resort handler printed on standard error (lines beside fts's own, even with
      ``-q``). An application that configures logging still receives them.

    Returns
    -------
    None
    """
    global _PREPARED
    if _PREPARED:
        return
    import logging

    logging.getLogger("matplotlib").addHandler(logging.NullHandler())
    backend = os.environ.pop("MPLBACKEND", None)
    try:
        import matplotlib  # noqa: F401
    finally:
        if backend is not None:
            os.environ["MPLBACKEND"] = backend
    _PREPARED = True


def new_figure(**kwargs: Any) -> Any:
    """A ``Figure`` with the Agg canvas (``figsize`` etc. as for ``plt.figure``).

    Parameters
    ----------
    **kwargs
        Keyword arguments of ``matplotlib.figure.Figure`` (``figsize`` in inches, ``dpi``,
        ``layout`` ...).

    Returns
    -------
    matplotlib.figure.Figure
        A figure not registered with pyplot (no GUI backend, no global state).
    """
    prepare_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def figure_bytes(fig: Any, fmt: str = "png") -> bytes:
    """The figure rendered as PNG, SVG or PDF bytes.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (e.g. from :func:`new_figure`).
    fmt : {"png", "svg", "pdf"}
        The file format; raster images at 120 dpi.

    Returns
    -------
    bytes
        The rendered file.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=120)
    return buf.getvalue()
