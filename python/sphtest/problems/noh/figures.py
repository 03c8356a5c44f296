"""The Noh figure of ``sphtest compare --plot``: rho(r) against the exact implosion with the
centre magnified, the entropy against the post-shock value, a density map."""
from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from ...scoring.plots import binned_panel, info_panel, plane_map, save_png

# The magnified centre: this many post-shock smoothing lengths (the wall-heated region is about 8).
CENTRE_H = 12.0


def draw_density(ax, prof, label: str | None = None, color: str = "tab:orange", points: bool = True) -> None:
    """rho(r): particles, binned mean +- spread, the exact line, the exact shock."""
    binned_panel(ax, prof["r"], prof["rho"], prof["centres"], prof["mean"], prof["std"], prof["line_r"],
                 prof["line_rho"], color=color, label=label, points=points)
    ax.axvline(prof["r_s"], color="0.6", ls=":", lw=0.8)
    ax.set_ylabel(r"density $\rho$ [initial density]")


def draw_centre(ax, prof, color: str = "tab:orange") -> None:
    """The inner CENTRE_H h: the wall-heating dip against rho_2, the plateau window and the centre's particles."""
    r_in = CENTRE_H * prof["h"]
    sel = prof["r"] < r_in
    ax.plot(prof["r"][sel], prof["rho"][sel], ".", ms=2, color="tab:blue", alpha=0.5, rasterized=True)
    ok = np.isfinite(prof["mean"]) & (prof["centres"] < r_in)
    ax.plot(prof["centres"][ok], prof["mean"][ok], color=color, lw=1.2)
    ax.axhline(prof["rho_post"], color="k", lw=1.0)
    if prof.get("plateau_rho") is not None:
        ax.axhline(prof["plateau_rho"], color="tab:green", lw=0.8, ls="--", label="plateau")
    if prof.get("centre_radius"):
        ax.axvspan(0.0, prof["centre_radius"], color="tab:red", alpha=0.12, lw=0, label="centre")
    lo, hi = prof["plateau_window"]
    if hi > lo:
        ax.axvspan(lo, min(hi, r_in), color="tab:green", alpha=0.08, lw=0)
    ax.set_xlim(0.0, r_in)
    ax.set_ylim(0.0, 1.15 * prof["rho_post"])
    ax.set_xlabel(f"r, inner {CENTRE_H:g} h magnified", fontsize=8)
    ax.tick_params(labelsize=7)


def draw_entropy(ax, prof, label: str | None = None, color: str = "tab:purple") -> None:
    """A / A_2 against r (log): 1 in the exact shocked gas; wall heating is the excess at the centre."""
    ok = np.isfinite(prof["mean_A"]) & (prof["centres"] < 1.3 * prof["r_s"])
    ax.semilogy(prof["centres"][ok], prof["mean_A"][ok] / prof["entropy_post"], color=color, lw=1.2,
                label=label or "binned mean")
    ax.axhline(1.0, color="k", lw=1.0)
    ax.axvline(prof["r_s"], color="0.6", ls=":", lw=0.8)
    ax.set_ylabel("entropy function\n" + r"$A / A_2$ (post-shock exact)", fontsize=8)
    ax.set_xlabel("r, distance from the centre [code length]")


def draw_map(fig, ax, prof) -> None:
    """Particles within 2 r_s coloured by density (3D: the slice |z| < 2 h through the centre)."""
    pos, rho, centre = np.asarray(prof["pos"]), np.asarray(prof["all_rho"]), np.asarray(prof["centre"], dtype=float)
    near = np.all(np.abs(pos[:, :2] - centre[:2]) < 2.0 * prof["r_s"], axis=1)
    if prof["dim"] >= 3:
        near &= np.abs(pos[:, 2] - centre[2]) < 2.0 * prof["h"]
    plane_map(fig, ax, pos[near], rho[near], r"$\rho$ [initial density]", order_by_value=True)
    ax.set_xlabel("x [code length]")
    ax.set_ylabel("y [code length]")
    ax.set_title("slice through the centre" if prof["dim"] >= 3 else "particles", fontsize=9)


def noh_figure(score, path, info: dict, verdict: str | None = None) -> None:
    """rho(r) against the exact implosion (the centre magnified in an inset), A/A_2(r), a map, an info panel."""
    prof = score.profile
    fig = Figure(figsize=(16, 6.5))
    grid = fig.add_gridspec(2, 3, height_ratios=[3, 1.4], width_ratios=[1.3, 1, 0.7], hspace=0.28, wspace=0.25)
    ax = fig.add_subplot(grid[0, 0])
    draw_density(ax, prof)
    if prof["measured_radius"] is not None and math.isfinite(prof["measured_radius"]):
        ax.axvline(prof["measured_radius"], color="tab:red", ls="--", lw=0.8, label="measured shock")
    ax.set_ylim(0.0, 1.12 * prof["rho_post"])
    ax.legend(fontsize=7, loc="lower left", framealpha=0.8)
    inset = ax.inset_axes([0.62, 0.42, 0.36, 0.54])   # over the low pre-shock gas
    draw_centre(inset, prof)
    draw_entropy(fig.add_subplot(grid[1, 0]), prof)
    draw_map(fig, fig.add_subplot(grid[:, 1]), prof)
    info_panel(fig.add_subplot(grid[:, 2]), info, score.metrics, verdict)
    fig.suptitle(f"Noh implosion ({prof['dim']}D): {info.get('snapshot', '')}  t = {score.time:.5g}")
    fig.subplots_adjust(bottom=0.16)  # room for the note under the axes
    fig.text(0.05, 0.005, "Dimensionless code units: the box [-1, 1), initial density 1, inflow speed 1. Exact: a shock at r = t/3 "
             "(dotted), post-shock density rho_2 (black).\nInset: the red band is the centre whose dip is "
             "centre_rho_dip, the green band the plateau window. Wall heating: A / A_2 above 1 at the centre.",
             fontsize=8, color="0.3")
    save_png(fig, path)


def pair_rows() -> list:
    """The stability suite's panels of a Noh variant: the magnified centre's density, A/A_2(r)."""
    def centre(fig, ax, score):
        draw_centre(ax, score.profile)
        ax.set_ylabel(r"$\rho$ [initial density]")
        ax.legend(fontsize=7, loc="lower right")

    def entropy(fig, ax, score):
        draw_entropy(ax, score.profile)
    return [centre, entropy]
