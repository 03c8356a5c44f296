"""The square figure of ``sphtest compare --plot``: the density map with the exact outline, the pressure."""
from __future__ import annotations

import numpy as np
from matplotlib import patheffects
from matplotlib.figure import Figure

from ...scoring.plots import info_panel, save_png, subset
from .metrics import signed_distance


def draw_map(fig, ax, prof) -> None:
    """Particles coloured by density around the square's exact centre, the exact square (dashed)
    and the measured boundary (red)."""
    pos, rho, a = prof["pos"], prof["rho"], prof["a"]
    order = np.argsort(rho)
    im = ax.scatter(pos[order, 0], pos[order, 1], c=rho[order], s=4.0 * 1024 / max(len(rho), 1) + 0.5,
                    cmap="viridis", vmin=prof["rho_gas"], vmax=prof["rho_square"], rasterized=True)
    fig.colorbar(im, ax=ax, shrink=0.85, label=r"density $\rho$ [code]")
    edge = [patheffects.Stroke(linewidth=2.6, foreground="k"), patheffects.Normal()]  # visible on any colour
    ax.plot([-a, a, a, -a, -a], [-a, -a, a, a, -a], "w--", lw=1.2, zorder=4, path_effects=edge,
            label="exact square (the IC's outline)")
    theta, r_b = prof["theta"], prof["r_b"]
    ax.plot(np.append(r_b * np.cos(theta), r_b[0] * np.cos(theta[0])),
            np.append(r_b * np.sin(theta), r_b[0] * np.sin(theta[0])), color="tab:red", lw=1.0,
            label=r"measured: $\rho$ = " + f"{0.5 * (prof['rho_square'] + prof['rho_gas']):g}")
    half = 0.5 * min(prof["box"])
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")
    ax.set_xlabel("x − square centre at t [code length]")
    ax.set_ylabel("y − square centre at t [code length]")
    ax.legend(fontsize=7, loc="upper right")


def draw_pressure(ax, prof) -> None:
    """P / P0 against the distance from the exact square's boundary."""
    sd = signed_distance(prof["pos"], prof["a"])
    keep = subset(len(sd))
    ax.plot(sd[keep], prof["P"][keep] / prof["P0"], ".", ms=1.5, color="tab:blue", alpha=0.5, rasterized=True)
    ax.axhline(1.0, color="k", lw=0.8, label="exact")
    ax.axvline(0.0, color="0.5", ls=":", lw=0.8)
    ax.set_xlabel("distance from the exact edge [code length], < 0 inside")
    ax.set_ylabel(r"pressure $P / P_0$ (uniform in the IC)")
    ax.legend(fontsize=7)


def square_figure(score, path, info: dict, verdict: str | None = None) -> None:
    """The density map with the exact and the measured outline; P / P0 across the boundary; an info panel."""
    prof = score.profile
    fig = Figure(figsize=(15, 6))
    grid = fig.add_gridspec(1, 3, width_ratios=[1.15, 1, 0.7], wspace=0.3)
    draw_map(fig, fig.add_subplot(grid[0, 0]), prof)
    draw_pressure(fig.add_subplot(grid[0, 1]), prof)
    info_panel(fig.add_subplot(grid[0, 2]), info, score.metrics, verdict)
    fig.suptitle(f"Square test: {info.get('snapshot', '')}  t = {score.time:.4g}")
    save_png(fig, path)


def pair_rows() -> list:
    """The stability suite's panels of a square variant: the density map with both outlines, P / P0."""
    def plane(fig, ax, score):
        draw_map(fig, ax, score.profile)

    def pressure(fig, ax, score):
        draw_pressure(ax, score.profile)
    return [plane, pressure]
