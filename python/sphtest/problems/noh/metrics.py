"""Noh metrics: a snapshot against the exact implosion, radii from the centre (minimum
image), within r < 1 - t where the periodic box holds the exact inflow:

- ``plateau_rho``: the mean density of the shocked gas between max(r_s/2, 8 h) and
  r_s - 3 h (h the post-shock smoothing length, median hsmooth of the shocked gas):
  clear of the wall-heated centre and of the shock's own width; ``plateau_rho_err``:
  its relative error against rho_2 = rho0 ((gamma+1)/(gamma-1))^d (16 in 2D, 64 in 3D);
- ``shock_radius``: the outermost fall of the binned density (bins h/2 wide) through the
  middle of the jump, half-way from rho_pre(r_s) to the run's own peak behind the shock;
  ``shock_radius_exact`` = t (gamma-1) v0 / 2;
  ``shock_radius_err``: their ratio - 1;
- ``centre_rho_dip``: 1 - (mean density of the nSmooth particles nearest the centre) /
  plateau_rho: Noh's wall heating, the density hole the start-up heating leaves at the
  centre (0 in the exact flow);
- ``centre_entropy_excess``: (mean A = P / rho^gamma of the same particles) / (mean A over
  the plateau) - 1: the excess heat itself;
- ``L1_rho_radial``: mean over the bins inside min(2 r_s, 1 - t) of |mean rho - mean exact
  rho|, both over the bin's particles, over rho_2;
- ``energy_err``: (kinetic + thermal) / the IC's (the scene's ``kinetic0`` + ``thermal0``) - 1;
- ``pairing_fraction``, ``bad_particles`` as for the other problems.

``details["resolution"]`` holds ``shock``: r_s in post-shock smoothing lengths. A shock
within 3 h of the centre has no profile yet; a plateau window narrower than 2 h (shocked
region too thin for a plateau clear of the centre and the front: about r_s < 13 h) leaves
the plateau and centre metrics not judged (``details["unmeasurable"]``). A snapshot whose
shock has reached the region where the box's faces disturb the inflow (r_s + 4 h > 1 - t)
is outside the exact solution (``OutsideValidity``).
"""
from __future__ import annotations

import math

import numpy as np

from ...scoring import detectors
from ...scoring.snapshot import OutsideValidity, Particles, Score, finite_or_none, pairing_fraction
from .exact import noh

METRICS = ("plateau_rho", "plateau_rho_err", "shock_radius", "shock_radius_exact", "shock_radius_err",
           "centre_rho_dip", "centre_entropy_excess", "L1_rho_radial", "energy_err", "pairing_fraction",
           "bad_particles")
# Plateau window: from max(PLATEAU_START r_s, WALL_H h) to r_s - FRONT_H h, at least MIN_PLATEAU_H h wide.
PLATEAU_START = 0.5
WALL_H = 8.0
FRONT_H = 3.0
MIN_PLATEAU_H = 2.0
MIN_SHOCK_H = 3.0
EDGE_H = 4.0
L1_EXTENT = 2.0                # L1 over r < L1_EXTENT r_s
_PLATEAU_METRICS = ("plateau_rho", "plateau_rho_err", "centre_rho_dip", "centre_entropy_excess")
_SHOCK_METRICS = ("shock_radius", "shock_radius_err", "L1_rho_radial")


def solution(scene: dict):
    """The scene's exact implosion."""
    return noh(int(scene["dim"]), float(scene["gamma"]), float(scene["rho0"]), float(scene["v0"]),
               float(scene.get("p0", 0.0)))


def entropy(p: Particles, gamma: float) -> np.ndarray:
    """A = P / rho^gamma per particle."""
    return p.P / np.where(p.rho > 0, p.rho, np.nan) ** gamma


def _median_h(p: Particles, sel) -> float | None:
    h = p.h[sel]
    h = h[h > 0]
    return float(np.median(h)) if len(h) else None


def post_shock_h(p: Particles, r, r_s: float, sol, dim: int) -> tuple[float, str]:
    """The shocked gas's smoothing length: median hsmooth in 0.3-0.8 r_s, else the spacing at rho_2."""
    h = _median_h(p, (r > 0.3 * r_s) & (r < 0.8 * r_s))
    if h is not None:
        return h, "hsmooth of the shocked gas"
    return float((np.median(p.mass) / sol.rho_post) ** (1.0 / dim)), "spacing at rho_2"


def score(p: Particles, scene: dict, t: float) -> Score:
    """Noh metrics at elapsed time ``t`` > 0 (see the module docstring)."""
    if not t > 0:
        raise ValueError("the Noh comparison needs an elapsed time > 0")
    dim = int(scene["dim"])
    gamma = float(scene["gamma"])
    box = [float(b) for b in scene["box"]]
    sol = solution(scene)
    r_s = sol.shock_radius(t)
    r = detectors.radii(p.pos, scene["centre"], box, dim)
    r_valid = 0.5 * min(box[:dim]) - sol.v0 * t
    h, h_from = post_shock_h(p, r, r_s, sol, dim)
    h_pre = _median_h(p, (r > r_s + 2.0 * h) & (r < r_valid)) or h * (sol.rho_post / sol.rho0) ** (1.0 / dim)
    if r_s + EDGE_H * h_pre > r_valid:
        where = scene.get("snapshot", "snapshot")
        raise OutsideValidity(f"{where}: at t = {t:.4g} the shock (r_s = {r_s:.4g}) is within {EDGE_H:g} h of "
                              f"r = {r_valid:.4g}, where the periodic box's faces disturb the inflow; expected "
                              f"t < {(0.5 * min(box[:dim])) / (sol.v0 + sol.shock_speed):.3g}")
    A = entropy(p, gamma)
    r_cmp = min(r_valid, L1_EXTENT * r_s + 4.0 * h_pre)
    radial, count = _radial_profile(p, r, A, sol, t, r_cmp, h)
    metrics, level, peak = _shock_metrics(radial, count, sol, r_s, t, h)
    front = metrics["shock_radius"]

    lo, hi = max(PLATEAU_START * r_s, WALL_H * h), r_s - FRONT_H * h
    plateau = (r >= lo) & (r < hi)
    k = int(min(round(float(scene.get("n_smooth", 32))), len(r)))
    nearest = np.argsort(r, kind="stable")[:k]
    details = {"h": h, "h_from": h_from, "h_pre": h_pre, "bin_width": 0.5 * h, "r_valid": r_valid,
               "compared_radius": r_cmp, "shock_level": level, "shock_peak": peak, "plateau_window": [lo, hi],
               "n_plateau": int(plateau.sum()), "rho_post_exact": sol.rho_post,
               "entropy_post_exact": sol.entropy_post, "centre_particles": k,
               "centre_radius": float(r[nearest[-1]]) if k else None}
    unmeasurable = {}
    if hi - lo >= MIN_PLATEAU_H * h and np.count_nonzero(plateau) >= 4:
        details.update(_plateau_metrics(p, A, plateau, nearest, sol, metrics))
    else:
        reason = (f"the shocked region (r_s = {r_s:.3g} = {r_s / h:.3g} h at t = {t:.4g}) has no plateau "
                  f"clear of the wall-heated centre ({WALL_H:g} h) and the front ({FRONT_H:g} h); needs a "
                  f"window of {MIN_PLATEAU_H:g} h, about r_s > {WALL_H + FRONT_H + MIN_PLATEAU_H:g} h")
        for name in _PLATEAU_METRICS:
            unmeasurable[name] = reason
    if r_s < MIN_SHOCK_H * h:
        reason = f"the shock is {r_s / h:.3g} h from the centre at t = {t:.4g} (needs {MIN_SHOCK_H:g} h)"
        for name in _SHOCK_METRICS:
            unmeasurable[name] = reason
    for name in unmeasurable:
        metrics[name] = None

    details.update(_energy(p, scene, dim, metrics))
    metrics["pairing_fraction"] = pairing_fraction(p, scene, dim)
    details["resolution"] = {"shock": r_s / h}
    details["unmeasurable"] = unmeasurable
    profile = dict(radial, r_s=r_s, measured_radius=front, h=h, rho_post=sol.rho_post,
                   entropy_post=sol.entropy_post, plateau_window=(lo, hi), plateau_rho=metrics.get("plateau_rho"),
                   centre_radius=details["centre_radius"], pos=p.pos, all_rho=p.rho, centre=scene["centre"], dim=dim)
    return Score("noh", t, {k: finite_or_none(metrics[k]) for k in METRICS if k in metrics}, details, profile)


def _radial_profile(p: Particles, r, A, sol, t: float, r_cmp: float, h: float) -> tuple[dict, np.ndarray]:
    """({the particles within r_cmp, their h/2 bins and the exact line}, the particles per bin)."""
    near = r < r_cmp
    edges = np.arange(0.0, r_cmp + 0.25 * h, 0.5 * h)
    centres, count, mean, std = detectors.binned(r[near], p.rho[near], edges)
    exact_rho = sol.profile(r[near], t)["rho"]
    _, _, exact_mean, _ = detectors.binned(r[near], exact_rho, edges)
    _, _, mean_A, _ = detectors.binned(r[near], A[near], edges)
    line_r = np.linspace(0.0, r_cmp, 2000)
    line = sol.profile(line_r, t)
    return {"r": r[near], "rho": p.rho[near], "A": A[near], "centres": centres, "mean": mean, "std": std,
            "mean_A": mean_A, "exact_mean": exact_mean, "line_r": line_r, "line_rho": line["rho"],
            "line_A": line["A"]}, count


def _shock_metrics(radial: dict, count, sol, r_s: float, t: float, h: float) -> tuple[dict, float, float]:
    """({shock_radius_exact, shock_radius, shock_radius_err, L1_rho_radial}, the front's level, the peak)."""
    centres, mean = radial["centres"], radial["mean"]
    metrics: dict = {"shock_radius_exact": r_s}
    # The front: where the density has risen half-way from the inflow's to the shocked gas's
    # peak in the run (an unresolved 3D shock never reaches rho_2, and a midpoint of the exact
    # jump would then not be crossed at all).
    shocked = (count > 0) & (centres < r_s + FRONT_H * h)
    peak = float(np.max(mean[shocked])) if np.any(shocked) else sol.rho_post
    level = 0.5 * (peak + float(sol.rho_pre(r_s, t)))
    front = detectors.outer_crossing(centres, mean, level)
    metrics["shock_radius"] = front
    metrics["shock_radius_err"] = front / r_s - 1.0 if math.isfinite(front) else math.nan
    l1 = (count > 0) & (centres < L1_EXTENT * r_s)
    metrics["L1_rho_radial"] = (float(np.mean(np.abs(mean - radial["exact_mean"])[l1])) / sol.rho_post
                                if np.any(l1) else None)
    return metrics, level, peak


def _plateau_metrics(p: Particles, A, plateau, nearest, sol, metrics: dict) -> dict:
    """The plateau's density and the centre's dip and excess heat into ``metrics``; their details."""
    rho_p = float(np.mean(p.rho[plateau]))
    A_p = float(np.mean(A[plateau]))
    metrics["plateau_rho"] = rho_p
    metrics["plateau_rho_err"] = rho_p / sol.rho_post - 1.0
    metrics["centre_rho_dip"] = 1.0 - float(np.mean(p.rho[nearest])) / rho_p
    metrics["centre_entropy_excess"] = float(np.mean(A[nearest])) / A_p - 1.0
    return {"plateau_entropy": A_p, "plateau_entropy_err": A_p / sol.entropy_post - 1.0,
            "centre_rho": float(np.mean(p.rho[nearest])), "centre_entropy": float(np.mean(A[nearest]))}


def _energy(p: Particles, scene: dict, dim: int, metrics: dict) -> dict:
    """energy_err into ``metrics``: (kinetic + thermal) against the IC's; the two energies."""
    kinetic = float(np.sum(0.5 * p.mass * np.sum(p.vel[:, :dim] ** 2, axis=1)))
    thermal = float(np.sum(p.mass * p.u))
    energy0 = float(scene["kinetic0"]) + float(scene["thermal0"])
    metrics["energy_err"] = (kinetic + thermal) / energy0 - 1.0
    return {"kinetic": kinetic, "thermal": thermal}
