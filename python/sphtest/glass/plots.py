"""Figures of a glass relaxation (thesis figs. 3.1-3.4): density against x before
and after, RMS velocity and density noise over the steps, a slice of the particles."""
from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..io import atomic  # noqa: E402


def _save(fig, path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    atomic.write_bytes(path, buf.getvalue())


def density_before_after(path, before, after, labels=("start", "relaxed"), kernel_note="") -> None:
    """rho/mean against x for two states, side by side; each state is (pos, rho).

    Each panel has its own y axis (a relaxed glass's scatter is a hundredth of the
    start's, flat on a shared axis); the panel titles give each one's sigma/mean.
    One state only (``after`` None, no relaxation steps): one panel.
    """
    states = [(before, labels[0])] + ([(after, labels[1])] if after is not None else [])
    fig, axes = plt.subplots(1, len(states), figsize=(5.5 * len(states), 4), squeeze=False)
    for ax, ((pos, rho), label) in zip(axes[0], states):
        mean = rho.mean()
        ax.scatter(pos[:, 0], rho / mean, s=0.3, alpha=0.4, color="tab:blue", rasterized=True, label="particles")
        ax.axhline(1.0, color="tab:red", lw=1, label="mean density")
        ax.set_title(f"{label}: $\\sigma_\\rho$/mean = {100 * rho.std() / mean:.3g} %", fontsize=10)
        ax.set_xlabel("x [code length]")
        ax.set_ylabel(r"$\rho$ / mean $\rho$")
        ax.legend(fontsize=7, loc="upper right")
    if kernel_note:
        fig.text(0.5, -0.02, kernel_note, ha="center", va="top", fontsize=8)
    _save(fig, path)


def vrms_history(path, history, label="relaxation") -> bool:
    """RMS velocity and density noise (relaxation kernel) over the steps, log scale.

    Writes nothing and returns False without a step to draw (``--steps 0``).
    """
    if len(history) < 2:
        return False
    steps = np.array([r["step"] for r in history])
    vrms = np.array([r["vrms"] for r in history])
    noise = np.array([r["density_noise"] for r in history])
    fig, ax = plt.subplots(figsize=(7, 4))
    lines = ax.semilogy(steps[1:], vrms[1:], color="tab:blue", label="RMS velocity (left axis)")
    ax.set_xlabel("relaxation step")
    ax.set_ylabel("RMS velocity [code units]", color="tab:blue")
    ax2 = ax.twinx()
    lines += ax2.semilogy(steps, 100 * noise, color="tab:orange", label=r"density $\sigma$/mean (right axis)")
    ax2.set_ylabel(r"density $\sigma$/mean [%] (relaxation kernel)", color="tab:orange")
    ax.legend(lines, [ln.get_label() for ln in lines], fontsize=8, loc="upper right")
    ax.set_title(f"{label}: relaxation history", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    _save(fig, path)
    return True


def particle_slice(path, pos, box, rho=None, thickness=None, title="slice") -> None:
    """Particles of |z| < thickness/2 (3D) in the x-y plane, coloured by density if given."""
    pos = np.asarray(pos)
    if pos.shape[1] >= 3:
        t = thickness if thickness is not None else 0.2 * box[2]
        keep = np.abs(pos[:, 2]) < t / 2
        what = f"particles with |z| < {t / 2:.3g}"
    else:
        keep = np.ones(len(pos), dtype=bool)
        what = "all particles"
    fig, ax = plt.subplots(figsize=(8, 8 * (box[1] / box[0] if len(box) > 1 else 0.1) + 1))
    y = pos[keep, 1] if pos.shape[1] > 1 else np.zeros(keep.sum())
    c = None if rho is None else rho[keep] / rho.mean()
    sc = ax.scatter(pos[keep, 0], y, s=2, c=c, cmap="viridis", rasterized=True)
    if c is not None:
        fig.colorbar(sc, ax=ax, label=r"$\rho$ / mean $\rho$ (cubic spline, measurement nSmooth)", shrink=0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x [code length]")
    ax.set_ylabel("y [code length]")
    ax.set_title(f"{title}: {what}", fontsize=10)
    _save(fig, path)
