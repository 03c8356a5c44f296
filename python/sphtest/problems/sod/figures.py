"""The Sod figure of ``sphtest compare --plot``: profiles against the exact tube, residuals, metrics."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ...scoring.plots import info_panel, particles, save_png, subset, units_note

_LABELS = {"rho": r"density $\rho$", "P": r"pressure $P$", "v": r"velocity $v_x$",
           "u": r"specific internal energy $u$"}
# What each residual is divided by (metrics.score_sod's norms).
_NORMS = {"rho": r"$\rho_L$", "P": r"$P_L$", "v": r"$c_L$", "u": r"$P_L/\rho_L$"}


def sod_figure(score, path, info: dict, verdict: str | None = None) -> None:
    """Density, pressure, velocity, internal energy against x in the compared window:
    particles, binned mean +- spread, the exact Riemann solution; under each a residual
    panel (binned mean - exact, over the left state's scale); the metrics beside."""
    prof = score.profile
    fig = Figure(figsize=(14, 8.8))
    grid = fig.add_gridspec(4, 3, height_ratios=[3, 1, 3, 1], width_ratios=[1, 1, 0.75], hspace=0.1, wspace=0.3,
                            left=0.08, right=0.98, top=0.92, bottom=0.11)
    keep = subset(len(prof["x"]))
    for k, q in enumerate(("rho", "P", "v", "u")):
        row, col = 2 * (k // 2), k % 2
        ax = fig.add_subplot(grid[row, col])
        res = fig.add_subplot(grid[row + 1, col], sharex=ax)
        mean, std = prof["bins"][q]
        ok = np.isfinite(mean)
        particles(ax, prof["x"], prof["run"][q], keep)
        ax.fill_between(prof["centres"][ok], (mean - std)[ok], (mean + std)[ok], color="tab:orange", alpha=0.3,
                        lw=0, label=r"binned mean $\pm$ std")
        ax.plot(prof["centres"][ok], mean[ok], color="tab:orange", lw=1.0)
        ax.plot(prof["line_x"], prof["line"][q], color="k", lw=1.0, label="exact (Riemann solution)")
        for j, x in enumerate(prof["exact_positions"].values()):
            ax.axvline(float(x), color="0.6", lw=0.6, ls=":",
                       label="exact fan head, fan tail, contact, shock" if j == 0 else None)
        ax.set_ylabel(f"{_LABELS[q]} [code]")
        ax.tick_params(labelbottom=False)
        ax.grid(alpha=0.2)
        exact_c = prof["exact_centre"][q]
        res.plot(prof["centres"][ok], (mean[ok] - exact_c[ok]) / prof["norms"][q], color="tab:red", lw=0.8)
        res.axhline(0.0, color="k", lw=0.5)
        res.set_ylabel(f"(mean − exact)\n/ {_NORMS[q]}", fontsize=8)
        res.grid(alpha=0.2)
        if row == 2:
            res.set_xlabel("x [code length]")
        else:
            res.tick_params(labelbottom=False)
        if k == 0:
            ax.legend(fontsize=7, loc="upper right", markerscale=6)
    info_panel(fig.add_subplot(grid[:, 2]), info, score.metrics, verdict, "sod")
    lo, hi = prof.get("window", (prof["x"].min(), prof["x"].max()))
    fig.suptitle(f"Sod shock tube: {info.get('snapshot', '')} at t = {score.time:.5g} (code time since t0), "
                 f"compared window {lo:.3g} ≤ x < {hi:.3g}" + (f": {verdict.upper()}" if verdict else ""))
    fig.text(0.08, 0.015, units_note(prof.get("units")) + ".\nResiduals: bin mean minus the exact value at the "
             "bin centre, over the left state's density, pressure, sound speed and P/ρ (as the L1 metrics).",
             fontsize=7.5, color="0.3")
    save_png(fig, path)
