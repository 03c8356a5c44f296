"""The stability suite's matrix figure: one row per case, one cell per variant.

A cell is green when the detector gave the expected verdict, red when not;
it names the variant and shows expected -> observed, the detector's value
against its threshold and the cost in seconds.
"""
from __future__ import annotations

import math

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from ..scoring.plots import save_png

_OK, _NOT_OK, _ERROR, _UNJUDGED = "#cfeccf", "#f6c6c6", "#fde9b0", "#e4e4e4"


def _num(value) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.3g}"


def matrix_figure(records: list[dict], path) -> None:
    """Write the case x variant grid of ``records`` (stability records) as a PNG."""
    cases = list(dict.fromkeys(r["case"] for r in records))
    width = max((sum(1 for r in records if r["case"] == c) for c in cases), default=1)
    fig = Figure(figsize=(1.6 + 2.6 * width, 0.5 + 0.9 * max(len(cases), 1)))
    FigureCanvasAgg(fig)
    ax = fig.add_axes([0.0, 0.0, 1.0, 1.0])
    ax.set_xlim(0, 1.25 + width)
    ax.set_ylim(len(cases) + 0.4, 0)
    ax.axis("off")
    ax.text(0.05, 0.2, "case", fontsize=9, weight="bold", va="center")
    ax.text(1.25, 0.2, "variants: expected -> observed, detector value / threshold, seconds",
            fontsize=9, weight="bold", va="center")
    for row, case in enumerate(cases):
        y = row + 0.45
        mine = [r for r in records if r["case"] == case]
        ax.text(0.05, y + 0.45, f"{case}\n({mine[0]['detector']})", fontsize=8, va="center")
        for col, r in enumerate(mine):
            colour = (_ERROR if r["observed"] == "error" else _UNJUDGED if r["ok"] is None
                      else _OK if r["ok"] else _NOT_OK)
            ax.add_patch(Rectangle((1.25 + col, y), 0.96, 0.9, facecolor=colour, edgecolor="#888", lw=0.6))
            text = (f"{r['variant']}\n{r['expected']} -> {r['observed']}\n"
                    f"{_num(r['value'])} / {_num(r['threshold'])}   {r['seconds']:.1f} s")
            ax.text(1.25 + col + 0.48, y + 0.45, text, fontsize=7.5, ha="center", va="center", family="monospace")
    save_png(fig, path)


def pair_figure(entries: list, rows: list, path, title: str) -> None:
    """A case's failing variant beside the one that works: one column per variant, one row per panel.

    ``entries`` are (variant, Score, observed, detector text) in the case's order; ``rows``
    are drawers ``draw(fig, ax, score)``, one panel each, sharing their y axis along a row.
    A column's title names the variant, what it gave and the detector's value.
    """
    ncol, nrow = len(entries), len(rows)
    fig = Figure(figsize=(5.2 * ncol, 3.8 * nrow + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    first = [None] * nrow
    for col, (name, score, observed, text) in enumerate(entries):
        for row, draw in enumerate(rows):
            ax = fig.add_subplot(nrow, ncol, row * ncol + col + 1, sharey=first[row])
            first[row] = first[row] or ax
            draw(fig, ax, score)
            if row == 0:
                colour = {"fails": "tab:red", "passes": "tab:green"}.get(observed, "tab:orange")
                ax.set_title(f"{name}: {observed}\n{text}", fontsize=9, color=colour)
    fig.suptitle(title, fontsize=10)
    save_png(fig, path)
