"""Sedov metrics: a snapshot against the Sedov-Taylor blast, radii from the blast centre (minimum image).

- ``shock_radius``: the peak of the binned radial density, placed within its bin
  (bins h0/2 wide, h0 the ambient smoothing length); ``shock_radius_exact``: the
  analytic r_s; ``shock_radius_ratio``: the run's estimate over the same estimate on
  the exact blast smoothed by the run's own kernel widths (at r_s of a few h the
  smoothing moves the peak outward by about h: the estimator's bias, not the code's),
  ``shock_radius_err`` = ratio - 1. The outer half-peak crossing is kept as a second
  opinion in the details (``shock_front``).
- ``L1_rho_radial``: mean over the bins inside 1.2 r_s of |rho_bin - rho(r_centre)| / rho0.
- ``peak_compression``: binned peak rho / rho0; ``peak_compression_ratio``: over the peak
  of the exact blast smoothed by the run's own kernel widths (the ratio over the
  strong-shock (gamma+1)/(gamma-1) is ``details["peak_compression_strong_ratio"]``);
  ``peak_compression_err`` = ratio - 1.
- ``sphericity``: std/mean of the shock radius over direction cones.
- ``energy_err``: (kinetic + thermal - ambient thermal) / injected energy - 1.

Ratios are informative, their ``*_err`` companions are what bounds apply to.
``details["resolution"]`` holds ``blast`` (r_s in h0); a blast inside r_s < 2.5 h0 has
no profile to measure yet: its radius, profile, peak and sphericity metrics are None
with the reason in ``details["unmeasurable"]``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...scoring import detectors
from ...scoring.snapshot import Particles, Score, finite_or_none, pairing_fraction, smoothing_length
from .exact import sedov

# Every metric the score reports (a value may be None where it cannot be measured).
METRICS = (
    "shock_radius", "shock_radius_exact", "shock_radius_ratio", "shock_radius_err", "L1_rho_radial",
    "peak_compression", "peak_compression_ratio", "peak_compression_err", "sphericity", "energy_err",
    "pairing_fraction", "bad_particles",
)
# What each metric is measured in, for figures and pages.
METRIC_UNITS = {"shock_radius": "code length", "shock_radius_exact": "code length", "shock_radius_ratio": "relative",
                "shock_radius_err": "relative", "L1_rho_radial": "in rho0", "peak_compression": "in rho0",
                "peak_compression_ratio": "relative", "peak_compression_err": "relative", "sphericity": "relative",
                "energy_err": "relative"}
# The L1 radius and the radial extent of the profile, in units of r_s.
_SEDOV_L1_EXTENT = 1.2
_SEDOV_PROFILE_EXTENT = 1.6
# The blast radius in ambient smoothing lengths h0 (2 h0 is one kernel support; the
# density peak, some 2 h wide, has to sit clear of the centre: below 2.5 h0 the radius
# and peak estimators scatter by 10-25 % on healthy runs in 1D, 2D and 3D).
_MIN_BLAST_H = 2.5
_PROFILE_METRICS = ("shock_radius_ratio", "shock_radius_err", "L1_rho_radial", "peak_compression_ratio",
                    "peak_compression_err", "sphericity")


def sedov_solution(scene: dict):
    """The scene's Sedov-Taylor solution (geometry index = the scene's dimension)."""
    return sedov(float(scene["energy"]), float(scene["rho0"]), float(scene["gamma"]), int(scene["dim"]))


def _kernel_offsets(dim: int, n: int = 3000, seed: int = 12345) -> np.ndarray:
    """Fixed offsets (n, dim), in units of the support radius, distributed as the cubic spline."""
    q = np.linspace(0.0, 1.0, 4001)
    w = np.where(q < 0.5, 1 - 6 * q ** 2 + 6 * q ** 3, 2 * (1 - q) ** 3) * q ** (dim - 1)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(q))])
    rng = np.random.default_rng(seed)
    radii = np.interp(rng.random(n), cdf / cdf[-1], q)
    directions = rng.standard_normal((n, dim))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return directions * radii[:, None]


def kernel_smoothed_radial(profile, r, support, dim: int, samples: int = 1500) -> np.ndarray:
    """A radial profile convolved with the cubic-spline kernel of support ``support(r)``.

    ``profile(radii)`` is the exact quantity (tabulated once on a fine grid and
    interpolated); the result at each ``r`` is its kernel-weighted mean over the
    ball of radius ``support`` around a point at ``r``: what an SPH estimate of a
    sharp profile gives.
    """
    r = np.asarray(r, dtype=float)
    support = np.broadcast_to(np.asarray(support, dtype=float), r.shape)
    grid = np.linspace(0.0, float(np.max(r + support)) * 1.001 + 1e-12, 8001)
    table = np.asarray(profile(grid), dtype=float)
    offsets = _kernel_offsets(dim, samples)
    out = np.empty(len(r))
    for k in range(0, len(r), 256):  # blocks keep the sample array small
        rr, hh = r[k:k + 256], support[k:k + 256]
        points = hh[:, None, None] * offsets[None, :, :]
        points[:, :, 0] += rr[:, None]
        out[k:k + 256] = np.interp(np.linalg.norm(points, axis=2), grid, table).mean(axis=1)
    return out


@dataclass
class RadialSample:
    """One snapshot around the blast: radii, the ambient smoothing length, the profile's extent."""

    sol: object
    t: float
    dim: int
    rho0: float
    r_s: float
    r: np.ndarray                   # every particle's distance from the centre
    h0: float
    h0_from: str
    dr: float                       # bin width h0/2
    r_max: float
    inside: np.ndarray              # particles within r_max
    rho_exact: np.ndarray           # the exact density at those particles

    @property
    def nbins(self) -> int:
        return max(int(math.ceil(self.r_max / self.dr)), 2)


def _sample(p: Particles, scene: dict, t: float) -> RadialSample:
    dim = int(scene["dim"])
    box = [float(b) for b in scene["box"]]
    sol = sedov_solution(scene)
    r_s = sol.shock_radius(t)
    d = detectors.min_image(p.pos[:, :dim] - np.asarray(scene["centre"][:dim]), box)
    r = np.sqrt(np.sum(d * d, axis=1))
    half_box = 0.5 * min(box[:dim])
    ambient = r > 1.5 * r_s
    rho0 = float(scene["rho0"])
    h0, h_source = smoothing_length(p, ambient if np.any(ambient) else slice(None), rho0, dim)
    r_max = min(half_box, _SEDOV_PROFILE_EXTENT * r_s + 4.0 * h0)
    inside = r < r_max
    return RadialSample(sol, t, dim, rho0, r_s, r, h0, h_source, 0.5 * h0, r_max, inside,
                        sol.profile(r[inside], t)["rho"])


def _smoothed_exact(p: Particles, s: RadialSample) -> tuple[np.ndarray, np.ndarray]:
    """(bin centres, the exact density smoothed by the run's own kernel widths there)."""
    nb = s.nbins
    centres = (np.arange(nb) + 0.5) * s.dr
    _, count_h, mean_h, _ = detectors.binned(s.r[s.inside], 2.0 * p.h[s.inside], np.arange(nb + 1) * s.dr)
    support = np.where(count_h > 0, mean_h, 2.0 * s.h0)
    return centres, kernel_smoothed_radial(lambda rr: s.sol.profile(rr, s.t)["rho"], centres, support, s.dim)


def _radius_and_peak(p: Particles, s: RadialSample, metrics: dict) -> dict:
    """Shock radius and peak compression against the smoothed exact blast; returns their details."""
    r_in, rho_in = s.r[s.inside], p.rho[s.inside]
    run_radius, run_peak = detectors.radial_shock_radius(r_in, rho_in, s.dr, s.rho0, s.r_max)
    ref_radius, ref_peak = detectors.radial_shock_radius(r_in, s.rho_exact, s.dr, s.rho0, s.r_max)
    # The same estimator on the exact profile smoothed by the run's own kernel
    # widths: the smoothing moves a half-peak crossing outward by about h, and
    # that bias is the estimator's, not the code's.
    centres_s, smoothed = _smoothed_exact(p, s)
    smooth_peak = float(np.max(smoothed))
    smooth_front = detectors.outer_crossing(centres_s, smoothed, s.rho0 + 0.5 * (smooth_peak - s.rho0))
    # Headline estimator: the binned density peak (sub-bin), on the run and on the
    # smoothed exact blast. The half-peak front is kept as a second opinion.
    run_peak_r, _ = detectors.radial_peak_radius(r_in, rho_in, s.dr, s.r_max)
    smooth_peak_r, _ = detectors.peak_position(centres_s, smoothed)
    metrics["shock_radius"] = run_peak_r
    metrics["shock_radius_exact"] = s.r_s
    ratio = run_peak_r / smooth_peak_r if math.isfinite(run_peak_r) and smooth_peak_r > 0 else math.nan
    metrics["shock_radius_ratio"] = ratio
    metrics["shock_radius_err"] = ratio - 1.0
    return {"run_radius": run_radius, "run_peak": run_peak, "ref_radius": ref_radius, "ref_peak": ref_peak,
            "smooth_peak": smooth_peak, "smooth_front": smooth_front, "smooth_peak_r": smooth_peak_r,
            "run_peak_r": run_peak_r, "smoothed_r": centres_s, "smoothed_rho": smoothed}


def _radial_profile(p: Particles, s: RadialSample, metrics: dict, found: dict) -> tuple:
    """L1 of the binned radial density and the peak compression; returns (centres, mean, std)."""
    edges = np.arange(s.nbins + 1) * s.dr
    centres, count, mean, std = detectors.binned(s.r[s.inside], p.rho[s.inside], edges)
    l1_sel = (count > 0) & (centres < _SEDOV_L1_EXTENT * s.r_s)
    exact_centres = s.sol.profile(centres, s.t)["rho"]
    metrics["L1_rho_radial"] = (float(np.mean(np.abs(mean[l1_sel] - exact_centres[l1_sel]))) / s.rho0
                                if np.any(l1_sel) else None)
    metrics["peak_compression"] = found["run_peak"] / s.rho0
    # Against the peak of the exact blast smoothed by the run's own kernel widths, as
    # the shock radius: at r_s of a few h the smoothing, not the code, sets the peak
    # (a healthy 16^3 blast peaks at 1.2 rho0, 0.30 of the strong-shock 4).
    metrics["peak_compression_ratio"] = found["run_peak"] / found["smooth_peak"] if found["smooth_peak"] > 0 \
        else math.nan
    metrics["peak_compression_err"] = metrics["peak_compression_ratio"] - 1.0
    return centres, mean, std


def _details(s: RadialSample, found: dict, gamma: float, scene: dict) -> dict:
    strong = (gamma + 1.0) / (gamma - 1.0)
    smooth_front = found["smooth_front"]
    return {"h0": s.h0, "h0_from": s.h0_from, "bin_width": s.dr, "r_max": s.r_max,
            "shock_radius_exact_sampled": found["ref_radius"], "shock_peak_exact_smoothed": found["smooth_peak_r"],
            "shock_front": found["run_radius"], "shock_front_exact_smoothed": smooth_front,
            "shock_front_ratio": found["run_radius"] / smooth_front if smooth_front > 0 else None,
            "strong_shock_compression": strong,
            "peak_compression_exact_smoothed": found["smooth_peak"] / s.rho0,
            "peak_compression_strong_ratio": found["run_peak"] / s.rho0 / strong,
            # The binned peak of the exact density at the same particles: the binning's share.
            "peak_compression_exact_sampled": found["ref_peak"] / s.rho0,
            "inject": scene.get("inject")}


def _energy_error(p: Particles, s: RadialSample, scene: dict, metrics: dict, details: dict) -> None:
    """(kinetic + thermal - ambient thermal) / injected energy - 1, the ambient u from the scene or the gas."""
    r, r_s, h0 = s.r, s.r_s, s.h0
    kinetic = float(np.sum(0.5 * p.mass * np.sum(p.vel[:, :s.dim] ** 2, axis=1)))
    thermal = float(np.sum(p.mass * p.u))
    if "u0" in scene:
        u0, u0_from = float(scene["u0"]), "scene u0"
    elif np.any(r > 1.5 * r_s + 2.0 * h0):
        u0, u0_from = float(np.median(p.u[r > 1.5 * r_s + 2.0 * h0])), "median u of unshocked gas"
    else:
        u0, u0_from = None, None
    if u0 is not None:
        ambient_thermal = float(np.sum(p.mass)) * u0
        metrics["energy_err"] = (kinetic + thermal - ambient_thermal) / float(scene["energy"]) - 1.0
    else:
        metrics["energy_err"] = None
    details.update(kinetic=kinetic, thermal=thermal, u0=u0, u0_from=u0_from)


def _unmeasurable(s: RadialSample, metrics: dict) -> dict:
    """A blast inside one kernel support (r_s < 2 h0) has no profile to measure yet."""
    blast_h = s.r_s / s.h0
    unmeasurable = {}
    if blast_h < _MIN_BLAST_H:
        when = s.t * (_MIN_BLAST_H / blast_h) ** ((s.dim + 2) / 2.0)  # r_s ~ t^(2/(dim+2))
        reason = (f"the blast radius is {blast_h:.3g} h0 at t = {s.t:.4g}, inside one kernel support "
                  f"(needs {_MIN_BLAST_H:g} h0, from t = {when:.3g})")
        for name in _PROFILE_METRICS:
            if name in metrics:
                unmeasurable[name] = reason
                metrics[name] = None
    return unmeasurable


def score_sedov(p: Particles, scene: dict, t: float) -> Score:
    """Sedov metrics at elapsed time ``t`` > 0 (see the module docstring)."""
    if not t > 0:
        raise ValueError("the Sedov comparison needs an elapsed time > 0")
    s = _sample(p, scene, t)
    metrics: dict = {}
    found = _radius_and_peak(p, s, metrics)
    centres, mean, std = _radial_profile(p, s, metrics, found)
    details = _details(s, found, float(scene["gamma"]), scene)
    box = [float(b) for b in scene["box"]]
    if s.dim >= 2:
        sph = detectors.sphericity(p.pos, p.rho, scene["centre"], box, s.dim, rho_ambient=s.rho0, dr=s.h0)
        metrics["sphericity"] = sph.value
        details["sphericity_radii"] = sph.details.get("radii")
    _energy_error(p, s, scene, metrics, details)
    metrics["pairing_fraction"] = pairing_fraction(p, scene, s.dim)
    details["resolution"] = {"blast": s.r_s / s.h0}
    details["unmeasurable"] = _unmeasurable(s, metrics)
    line_r = np.linspace(0.0, s.r_max, 1500)
    profile = {"r": s.r[s.inside], "rho": p.rho[s.inside], "rho_exact": s.rho_exact, "centres": centres,
               "mean": mean, "std": std, "line_r": line_r, "line_rho": s.sol.profile(line_r, t)["rho"],
               "r_s": s.r_s, "measured_radius": found["run_peak_r"], "rho0": s.rho0, "pos": p.pos,
               "all_rho": p.rho, "centre": scene["centre"], "h0": s.h0, "dim": s.dim, "units": scene.get("units"),
               # the exact blast smoothed by the run's kernel: the shock radius's and peak's reference
               "smoothed_r": found["smoothed_r"], "smoothed_rho": found["smoothed_rho"],
               "smoothed_peak_r": found["smooth_peak_r"]}
    return Score("sedov", t, {k: finite_or_none(v) for k, v in metrics.items()}, details, profile)
