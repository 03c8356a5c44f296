"""Figures for ``sphtest compare``: each problem's (``problems/<name>/figures.py``), metric histories.

Built on ``matplotlib.figure.Figure`` with the Agg canvas (no pyplot state, no
display needed) and written atomically as PNG.
"""
from __future__ import annotations

import io
import math
from pathlib import Path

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


# Units of the metrics every problem reports (each problem lists its own in ``metric_units``).
_COMMON_UNITS = {"pairing_fraction": "fraction", "bad_particles": "particles"}


def metric_unit(name: str, test: str) -> str:
    """What a metric is measured in (``in h_R``, ``relative``...), for labels; "" if unknown."""
    if name in _COMMON_UNITS:
        return _COMMON_UNITS[name]
    from .. import problems

    if test not in problems.names():
        return ""
    return problems.get(test).metric_units.get(name, "")


def units_note(units: dict | None) -> str:
    """One line giving what a code unit is in SI (the scene's units), for a figure's foot."""
    if not units or units.get("kpc_unit") is None:
        return "code units (dimensionless: no dKpcUnit / dMsolUnit)"
    return (f"code units: length {units['kpc_unit']:g} kpc = {units['length_m']:.3g} m, mass {units['msol_unit']:g} "
            f"Msun; density 1 = {units['density_kgm3']:.3g} kg/m³, pressure 1 = {units['pressure_Pa']:.3g} Pa, "
            f"velocity 1 = {units['velocity_ms']:.3g} m/s, time 1 = {units['time_s']:.3g} s")


def particles(ax, x, y, keep) -> None:
    """The particles of a profile panel (a subset ``keep``), as small dots with a legend entry."""
    ax.plot(x[keep], y[keep], ".", ms=1.0, color="tab:blue", alpha=0.3, rasterized=True, label="particles")


def info_panel(ax, info: dict, metrics: dict, verdict: str | None, test: str = "") -> None:
    """The info text, the metrics (each with its unit) and the verdict in an axis of their own."""
    ax.axis("off")
    shown = {k: v for k, v in metrics.items() if v is not None}
    width = max((len(k) for k in shown), default=0)
    lines = []
    for k, v in shown.items():
        unit = metric_unit(k, test)
        lines.append(f"{k:<{width}} {v:>9.4g}" + (f" {unit}" if unit else ""))
    text = info_text(info) + "\n\n" + "\n".join(lines)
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
    """Metrics against time, one panel each, each snapshot's bound on |value| dashed (from
    compare's JSON records); a snapshot where a metric is not judged has no point."""
    records = sorted(records, key=lambda r: r["time"])
    if names is None:
        names = [n for n in records[0]["metrics"] if any(r["metrics"].get(n) is not None for r in records)]
    cols = 4
    rows = max(1, math.ceil(len(names) / cols))
    height = 2.6 * rows + 0.6
    fig = Figure(figsize=(4 * cols, height))
    times = np.array([r["time"] for r in records])
    pad = 0.05 * (times.max() - times.min()) or 0.05 * abs(times.max()) or 0.05
    test = records[0].get("scene", {}).get("test", "")
    for k, name in enumerate(names):
        ax = fig.add_subplot(rows, cols, k + 1)
        values = np.array([np.nan if r["metrics"].get(name) is None else r["metrics"][name] for r in records])
        ax.plot(times, values, "o-", ms=3, lw=1.0)
        bounds = np.array([np.nan if r["bounds"].get(name) is None else r["bounds"][name] for r in records])
        if np.any(np.isfinite(bounds)):
            ax.plot(times, bounds, color="tab:red", ls="--", lw=0.8)
            finite = values[np.isfinite(values)]
            if finite.size and finite.min() < 0:  # signed metric: the bound is on |value|
                ax.plot(times, -bounds, color="tab:red", ls="--", lw=0.8)
        ax.set_xlim(times.min() - pad, times.max() + pad)
        unit = metric_unit(name, test)
        ax.set_title(name + (f" [{unit}]" if unit else ""), fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.2)
        if k >= len(names) - cols:
            ax.set_xlabel("t since t0 [code time]", fontsize=8)
    fig.suptitle(f"{Path(records[0]['snapshot']).name.rsplit('.', 1)[0]}: metrics against time (dashed red: "
                 "the bound on |value| at each snapshot; no point: not judged at that resolution)", fontsize=10)
    fig.subplots_adjust(left=0.05, right=0.98, bottom=0.6 / height, top=1 - 0.6 / height, hspace=0.55, wspace=0.3)
    save_png(fig, path)
