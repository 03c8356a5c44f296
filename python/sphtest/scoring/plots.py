"""Figures for ``sphtest compare``: each problem's (``problems/<name>/figures.py``), metric histories.

Built on ``matplotlib.figure.Figure`` with the Agg canvas (no pyplot state, no
display needed) and written atomically as PNG.
"""
from __future__ import annotations

import io
import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..io.atomic import write_bytes

# At most this many particles are scattered per panel (a random subset beyond).
_MAX_POINTS = 60000


def save_png(fig: Figure, path) -> None:
    """The figure as a PNG at ``path``, written atomically."""
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    write_bytes(path, buf.getvalue())


def subset(n: int, seed: int = 0) -> np.ndarray:
    """Indices of at most _MAX_POINTS of ``n`` particles (all of them, or a fixed random subset)."""
    if n <= _MAX_POINTS:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, _MAX_POINTS, replace=False))


def info_text(info: dict) -> str:
    """The info panel's lines from {label: value}."""
    lines = []
    for key, value in info.items():
        if value is None:
            continue
        if isinstance(value, float):
            value = f"{value:.5g}"
        lines.append(f"{key}: {value}")
    return "\n".join(lines)


def info_panel(ax, info: dict, metrics: dict, verdict: str | None) -> None:
    """The info text, the metrics and the verdict in an axis of their own."""
    ax.axis("off")
    shown = {k: v for k, v in metrics.items() if v is not None}
    text = info_text(info) + "\n\n" + "\n".join(f"{k} = {v:.4g}" for k, v in shown.items())
    if verdict:
        text += f"\n\nverdict: {verdict.upper()}"
    ax.text(0.0, 1.0, text, va="top", ha="left", family="monospace", fontsize=7, transform=ax.transAxes)


def binned_panel(ax, x, q, centres, mean, std, line_x, line_q, *, color: str = "tab:orange",
                 label: str | None = None, points: bool = True) -> None:
    """A profile panel: the particles (a subset), their binned mean +- spread, the exact line."""
    ok = np.isfinite(mean)
    if points:
        keep = subset(len(x))
        ax.plot(np.asarray(x)[keep], np.asarray(q)[keep], ",", color="tab:blue", alpha=0.3, rasterized=True)
    ax.fill_between(centres[ok], (mean - std)[ok], (mean + std)[ok], color=color, alpha=0.25, lw=0)
    ax.plot(centres[ok], mean[ok], color=color, lw=1.2, label=label or "binned mean")
    ax.plot(line_x, line_q, color="k", lw=1.0, label="exact")


def plane_map(fig, ax, pos, value, label: str, *, order_by_value: bool = False, **scatter) -> None:
    """Particles in the x-y plane coloured by ``value`` (a subset; the largest on top if asked), a colour bar."""
    keep = subset(len(pos), seed=1)
    if order_by_value:
        keep = keep[np.argsort(np.asarray(value)[keep])]
    im = ax.scatter(pos[keep, 0], pos[keep, 1], c=np.asarray(value)[keep], s=1.0, cmap="viridis",
                    rasterized=True, **scatter)
    fig.colorbar(im, ax=ax, shrink=0.8, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")


def snapshot_figure(score, path, info: dict, verdict: str | None = None) -> None:
    """The figure of one scored snapshot, drawn by its problem."""
    from .. import problems

    problems.get(score.test).figure(score, path, info, verdict)


def time_series_figure(records: list, path, names=None) -> None:
    """Metrics against time, one panel each, bounds as dashed lines (from compare's JSON records)."""
    records = sorted(records, key=lambda r: r["time"])
    if names is None:
        names = [n for n in records[0]["metrics"] if any(r["metrics"].get(n) is not None for r in records)]
    cols = 4
    rows = max(1, math.ceil(len(names) / cols))
    fig = Figure(figsize=(4 * cols, 2.6 * rows))
    times = np.array([r["time"] for r in records])
    for k, name in enumerate(names):
        ax = fig.add_subplot(rows, cols, k + 1)
        values = np.array([np.nan if r["metrics"].get(name) is None else r["metrics"][name] for r in records])
        ax.plot(times, values, "o-", ms=3, lw=1.0)
        bound = records[0]["bounds"].get(name)
        if bound is not None:
            ax.axhline(bound, color="tab:red", ls="--", lw=0.8)
            finite = values[np.isfinite(values)]
            if finite.size and finite.min() < 0:  # signed metric: the bound is on |value|
                ax.axhline(-bound, color="tab:red", ls="--", lw=0.8)
        ax.set_title(name, fontsize=9)
        ax.tick_params(labelsize=7)
        if k >= len(names) - cols:
            ax.set_xlabel("t (code)", fontsize=8)
    fig.subplots_adjust(left=0.05, right=0.98, bottom=0.08, top=0.95, hspace=0.5, wspace=0.3)
    save_png(fig, path)
