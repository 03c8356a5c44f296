"""The KH figures: density maps and the seeded mode's amplitude against linear theory."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ...scoring.plots import info_panel, plane_map, save_png
from . import exact

RHO_RANGE = (0.9, 2.1)


def draw_map(fig, ax, prof, title: str | None = None) -> None:
    """The particles in the plane coloured by density."""
    plane_map(fig, ax, np.asarray(prof["pos"])[:, :2], prof["rho"], r"$\rho$", vmin=RHO_RANGE[0], vmax=RHO_RANGE[1])
    ax.set_xlim(-0.5, 0.5)
    ax.set_ylim(-0.5, 0.5)
    if title:
        ax.set_title(title, fontsize=9)


def draw_amplitude(ax, setup: dict, t_end: float, runs=()) -> None:
    """Linear theory's M(t) (its validity limit dotted) and each run's (label, times, M)."""
    from .metrics import LINEAR_LIMIT

    t = np.linspace(0.0, max(t_end, 0.1), 300)
    M = exact.linear_amplitude(t, setup)
    valid = M <= LINEAR_LIMIT
    ax.semilogy(t[valid], M[valid], color="k", lw=1.0, label=f"linear theory (rate {exact.growth_rate(setup):.3g})")
    ax.semilogy(t[~valid], M[~valid], color="k", lw=0.8, ls="--", label="linear theory, past its validity")
    ax.axhline(LINEAR_LIMIT, color="0.6", lw=0.6, ls=":")
    for (label, times, M), colour in zip(runs, ("tab:orange", "tab:blue", "tab:green", "tab:red", "tab:purple")):
        ax.semilogy(times, M, "o-", ms=3, color=colour, label=label)
    ax.set_xlabel("t")
    ax.set_ylabel("mode amplitude M")
    ax.legend(fontsize=7, loc="upper left")


def kh_figure(score, path, info: dict, verdict: str | None = None) -> None:
    """The density map, M against linear theory (this snapshot's M marked), an info panel."""
    prof = score.profile
    fig = Figure(figsize=(15, 5.5))
    grid = fig.add_gridspec(1, 3, width_ratios=[1.1, 1, 0.7], wspace=0.3)
    draw_map(fig, fig.add_subplot(grid[0, 0]), prof)
    draw_amplitude(fig.add_subplot(grid[0, 1]), prof["setup"], max(2.0, score.time),
                   [("this snapshot", [score.time], [prof["M"]])])
    info_panel(fig.add_subplot(grid[0, 2]), info, score.metrics, verdict)
    fig.suptitle(f"Kelvin-Helmholtz: {info.get('snapshot', '')}  t = {score.time:.5g}")
    save_png(fig, path)


def series_figure(maps: list, runs: list, path, title: str) -> None:
    """Density maps (``maps``: Scores, one panel each, in time order) beside M(t) of ``runs``
    ((label, times, M), up to four) against linear theory."""
    maps = sorted(maps, key=lambda s: s.time)
    fig = Figure(figsize=(4.2 * (len(maps) + 1.3), 4.4), layout="constrained")
    grid = fig.add_gridspec(1, len(maps) + 1, width_ratios=[1] * len(maps) + [1.3])
    for k, s in enumerate(maps):
        draw_map(fig, fig.add_subplot(grid[0, k]), s.profile, f"t = {s.time:.3g}")
    t_end = max(max(times) for _, times, _ in runs)
    draw_amplitude(fig.add_subplot(grid[0, -1]), maps[0].profile["setup"], t_end, runs)
    fig.suptitle(title, fontsize=10)
    save_png(fig, path)


def pair_rows() -> list:
    """The stability suite's panels of a KH variant: the final density map, M(t) against linear theory."""
    def plane(fig, ax, score):
        draw_map(fig, ax, score.profile)

    def amplitude(fig, ax, score):
        history = score.profile.get("history") or [(score.time, score.profile["M"])]
        times, M = zip(*history)
        draw_amplitude(ax, score.profile["setup"], score.time, [("run", times, M)])
    return [plane, amplitude]
