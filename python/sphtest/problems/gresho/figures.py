"""The Gresho figure of ``sphtest compare --plot``: v_phi(r) against the exact vortex, a map."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ...scoring.plots import binned_panel, info_panel, plane_map, save_png
from . import exact


def draw_profile(ax, prof, label: str | None = None, color: str = "tab:orange", points: bool = True) -> None:
    """v_phi(r): the particles, the binned mean +- spread and the exact vortex."""
    binned_panel(ax, prof["r"], prof["vphi"], prof["centres"], prof["mean"], prof["std"], prof["line_r"],
                 prof["line_vphi"], color=color, label=label, points=points)
    for r in (exact.R_PEAK, exact.R_EDGE):
        ax.axvline(r, color="0.75", lw=0.5, ls=":")
    ax.set_xlim(0.0, prof["line_r"][-1])
    ax.set_ylim(-0.1, 1.15)
    ax.set_ylabel(r"azimuthal velocity $v_\phi$ [peak speed]")


def draw_map(fig, ax, prof) -> None:
    """The particles in the plane coloured by v_phi, the vortex's rings drawn."""
    pos = np.asarray(prof["pos"])[:, :2] - np.asarray(prof["centre"][:2])
    _, vphi, _ = exact.azimuthal(pos, prof["vel"])
    plane_map(fig, ax, pos, vphi, r"$v_\phi$ [peak speed]", vmin=0.0, vmax=1.0)
    ax.set_xlabel("x − vortex centre [box length]")
    ax.set_ylabel("y − vortex centre [box length]")
    t = np.linspace(0, 2 * np.pi, 200)
    for r in (exact.R_PEAK, exact.R_EDGE):
        ax.plot(r * np.cos(t), r * np.sin(t), color="w", lw=0.6, ls="--")


def gresho_figure(score, path, info: dict, verdict: str | None = None) -> None:
    """v_phi(r) with binned mean +- spread, the exact vortex and residuals; a v_phi map; an info panel."""
    prof = score.profile
    fig = Figure(figsize=(15, 6))
    grid = fig.add_gridspec(2, 3, height_ratios=[3, 1], width_ratios=[1.2, 1, 0.7], hspace=0.08, wspace=0.25)
    ax = fig.add_subplot(grid[0, 0])
    res = fig.add_subplot(grid[1, 0], sharex=ax)
    draw_profile(ax, prof)
    ax.tick_params(labelbottom=False)
    ax.legend(fontsize=7, loc="upper right")
    ok = np.isfinite(prof["mean"])
    res.plot(prof["centres"][ok], (prof["mean"] - prof["exact_mean"])[ok], color="tab:red", lw=0.8)
    res.axhline(0.0, color="k", lw=0.5)
    res.set_xlabel("r, distance from the vortex centre [box length]")
    res.set_ylabel("bin mean − exact\n" + r"$v_\phi$ (as L1_vphi_binned)", fontsize=7)
    draw_map(fig, fig.add_subplot(grid[:, 1]), prof)
    info_panel(fig.add_subplot(grid[:, 2]), info, score.metrics, verdict)
    fig.suptitle(f"Gresho-Chan vortex: {info.get('snapshot', '')}  t = {score.time:.5g}")
    fig.subplots_adjust(bottom=0.16)  # room for the note under the axes
    fig.text(0.05, 0.005, "Dimensionless units: the unit box, density 1, peak speed 1 at r = 0.2.\nThe vortex is "
             "steady, so the exact curve at any time is the initial one; the dotted lines mark r = 0.2 and 0.4.",
             fontsize=8, color="0.3")
    save_png(fig, path)


def pair_rows() -> list:
    """The stability suite's panels of a Gresho variant: v_phi(r) against the exact vortex, the v_phi map."""
    def profile(fig, ax, score):
        draw_profile(ax, score.profile)
        ax.set_xlabel("r [box length]")
        ax.legend(fontsize=7, loc="upper right")

    def plane(fig, ax, score):
        draw_map(fig, ax, score.profile)
    return [profile, plane]
