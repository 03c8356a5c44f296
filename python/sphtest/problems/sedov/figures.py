"""The Sedov figure of ``sphtest compare --plot``: the radial profile against the exact blast and
the same smoothed by the run's kernel (the metrics' reference), the particles, the metrics."""
from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from ...scoring.plots import info_panel, particles, save_png, subset, units_note


def sedov_figure(score, path, info: dict, verdict: str | None = None) -> None:
    """Radial density: particles, binned mean +- spread, the exact Sedov-Taylor blast and
    the same smoothed by the run's own kernel widths (what the shock radius and peak are
    measured against), with residuals; beside it the particles in the plane (a slice
    through the centre in 3D; both sides of the blast in 1D) and the metrics."""
    prof = score.profile
    fig = Figure(figsize=(15.5, 6.4))
    grid = fig.add_gridspec(2, 3, height_ratios=[3, 1], width_ratios=[1.25, 1, 0.75], hspace=0.1, wspace=0.3,
                            left=0.05, right=0.98, top=0.88, bottom=0.15)
    ax = fig.add_subplot(grid[0, 0])
    res = fig.add_subplot(grid[1, 0], sharex=ax)
    ok = np.isfinite(prof["mean"])
    _radial_panel(ax, prof, ok)
    _residual_panel(res, prof, ok)
    sl = fig.add_subplot(grid[:, 1])
    if prof["dim"] == 1:
        _both_sides_panel(sl, prof)
    else:
        _plane_panel(fig, sl, prof)
    info_panel(fig.add_subplot(grid[:, 2]), info, score.metrics, verdict, "sedov")
    fig.suptitle(f"Sedov blast ({prof['dim']}D): {info.get('snapshot', '')} at t = {score.time:.5g} "
                 f"(code time since t0)" + (f": {verdict.upper()}" if verdict else ""))
    fig.text(0.05, 0.015, units_note(prof.get("units")) + ".\nThe sharp blast peaks at the strong-shock "
             "(γ+1)/(γ−1) ρ0; a blast a few smoothing lengths wide cannot, so the peak and the shock radius are "
             "judged against the kernel-smoothed exact blast.", fontsize=7.5, color="0.3")
    save_png(fig, path)


def _radial_panel(ax, prof: dict, ok) -> None:
    """Density against radius: particles, binned mean +- std, the sharp and the smoothed exact blast, radii."""
    keep = subset(len(prof["r"]))
    particles(ax, prof["r"], prof["rho"], keep)
    ax.fill_between(prof["centres"][ok], (prof["mean"] - prof["std"])[ok], (prof["mean"] + prof["std"])[ok],
                    color="tab:orange", alpha=0.3, lw=0, label=r"binned mean $\pm$ std")
    ax.plot(prof["centres"][ok], prof["mean"][ok], color="tab:orange", lw=1.0)
    ax.plot(prof["line_r"], prof["line_rho"], color="0.55", lw=0.9, ls="--", label="exact Sedov–Taylor (sharp)")
    if "smoothed_r" in prof:
        ax.plot(prof["smoothed_r"], prof["smoothed_rho"], color="k", lw=1.3,
                label="exact, smoothed by the run's kernel\n(reference of shock radius, peak)")
        if math.isfinite(prof.get("smoothed_peak_r", math.nan)):
            ax.axvline(prof["smoothed_peak_r"], color="k", ls=":", lw=0.8, label="reference peak radius")
    ax.axvline(prof["r_s"], color="0.55", ls=":", lw=0.8, label=f"exact shock radius r_s = {prof['r_s']:.3g}")
    if prof["measured_radius"] is not None and math.isfinite(prof["measured_radius"]):
        ax.axvline(prof["measured_radius"], color="tab:red", ls="--", lw=0.8, label="measured (binned density peak)")
    ax.set_ylabel(r"density $\rho$ [code]")
    ax.tick_params(labelbottom=False)
    ax.grid(alpha=0.2)
    # The scale of what is compared: the sharp blast's peak may leave the top (said in the legend).
    seen = [np.nanmax(prof["mean"] + prof["std"]) if np.any(ok) else 0.0, np.percentile(prof["rho"], 99.9)]
    if "smoothed_rho" in prof:
        seen.append(float(np.max(prof["smoothed_rho"])))
    top = 1.2 * max(seen)
    sharp_peak = float(np.max(prof["line_rho"]))
    if sharp_peak > top:
        ax.set_ylim(top=top)
        ax.annotate(f"sharp peak {sharp_peak / prof['rho0']:.2g} ρ0 ↑", (prof["r_s"], top), xytext=(4, -12),
                    textcoords="offset points", fontsize=7, color="0.4")
    ax.legend(fontsize=6.5, loc="lower right", markerscale=6)


def _residual_panel(res, prof: dict, ok) -> None:
    """The binned mean minus the sharp exact blast, over rho0 (as L1_rho_radial)."""
    exact_c = np.interp(prof["centres"], prof["line_r"], prof["line_rho"])
    res.plot(prof["centres"][ok], (prof["mean"][ok] - exact_c[ok]) / prof["rho0"], color="tab:red", lw=0.8)
    res.axhline(0.0, color="k", lw=0.5)
    res.set_xlabel("r, distance from the blast centre [code length]")
    res.set_ylabel("(mean − sharp exact)\n" + r"/ $\rho_0$ (as L1_rho_radial)", fontsize=7)
    res.grid(alpha=0.2)


def _both_sides_panel(sl, prof: dict) -> None:
    """1D: density against signed x, both sides of the blast (they should mirror each other)."""
    pos, rho, centre = prof["pos"], prof["all_rho"], np.asarray(prof["centre"], dtype=float)
    x = pos[:, 0] - centre[0]
    near = np.abs(x) < 1.3 * prof["r_s"] + 4 * prof["h0"]
    sl.plot(x[near], rho[near], ".", ms=2, color="tab:blue", label="particles")
    mirror = np.concatenate([-prof["line_r"][::-1], prof["line_r"]])
    sl.plot(mirror, np.concatenate([prof["line_rho"][::-1], prof["line_rho"]]), color="0.55", lw=0.9, ls="--",
            label="exact (sharp)")
    if "smoothed_r" in prof:
        sl.plot(np.concatenate([-prof["smoothed_r"][::-1], prof["smoothed_r"]]),
                np.concatenate([prof["smoothed_rho"][::-1], prof["smoothed_rho"]]), color="k", lw=1.2,
                label="exact, kernel-smoothed")
    sl.set_xlabel("x − blast centre [code length]")
    sl.set_ylabel(r"density $\rho$ [code]")
    sl.set_title("both sides of the planar blast", fontsize=9)
    sl.legend(fontsize=7)
    sl.grid(alpha=0.2)


def _plane_panel(fig, sl, prof: dict) -> None:
    """2D and 3D: the particles in the plane coloured by density (3D: a slice through the centre)."""
    pos, rho, centre = prof["pos"], prof["all_rho"], np.asarray(prof["centre"], dtype=float)
    what = "particles"
    if prof["dim"] >= 3:
        thin = np.abs(pos[:, 2] - centre[2]) < prof["h0"]
        pos, rho = pos[thin], rho[thin]
        what = f"slice |z − z_c| < h0 = {prof['h0']:.3g} through the centre"
    keep = subset(len(pos), seed=1)
    order = keep[np.argsort(rho[keep])]  # dense particles drawn last, on top
    if len(order):
        im = sl.scatter(pos[order, 0], pos[order, 1], c=rho[order], s=1.5, cmap="viridis", rasterized=True)
        fig.colorbar(im, ax=sl, shrink=0.8, label=r"density $\rho$ [code]")
    sl.set_aspect("equal")
    sl.set_xlabel("x [code length]")
    sl.set_ylabel("y [code length]")
    sl.set_title(what, fontsize=9)
