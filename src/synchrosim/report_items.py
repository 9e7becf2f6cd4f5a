"""Building blocks of a report: the item, and the writing of its figure, data and table.

A report item is made in three steps, so that other front ends (the explorer)
can share the first two: ``<item>_data(params)`` computes what the item shows
(a dict or DataFrame, SI or the units named in its keys), ``draw_<item>(data)``
draws it into a matplotlib Figure, and the report's writer saves the figure and
the data with :func:`save_figure` and :func:`write_csv` and describes them in
an :class:`Item`. The thesis report (:mod:`synchrosim.analyses.thesis_report`)
and its rig section (:mod:`synchrosim.rig.rig_report`) both build on this
module; it imports neither.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field
from pathlib import Path

from .io import atomic_savefig, atomic_to_csv

__all__ = ["Item", "pyplot", "save_figure", "write_csv", "html_table"]


@dataclass
class Item:
    """One figure or table of the report.

    ``thesis`` quotes the thesis, ``ours`` states our result, ``why`` explains
    a difference; ``figure`` and ``data`` are paths relative to the report
    folder (``figures/NAME.png``, ``data/NAME.csv``).
    """

    key: str
    title: str
    what: str
    thesis: str
    ours: str
    why: str = ""
    figure: str = ""
    table_html: str = ""
    data: list = field(default_factory=list)


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend, with the report's style."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3, "font.size": 9.5})
    return plt


def save_figure(fig, out: Path, name: str) -> str:
    """Write ``fig`` as ``out/figures/NAME.png`` and ``.svg`` (atomically), close it; return the PNG's link."""
    import matplotlib.pyplot as plt

    fig_dir = Path(out) / "figures"
    atomic_savefig(fig, fig_dir / f"{name}.png", dpi=130)
    atomic_savefig(fig, fig_dir / f"{name}.svg")
    plt.close(fig)
    return f"figures/{name}.png"


def write_csv(frame, out: Path, name: str) -> str:
    """Write the DataFrame ``frame`` as ``out/data/NAME.csv`` (atomically); return its link."""
    atomic_to_csv(frame, Path(out) / "data" / f"{name}.csv")
    return f"data/{name}.csv"


def html_table(headers, rows) -> str:
    """An HTML table of ``rows`` under ``headers``, every cell escaped."""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
