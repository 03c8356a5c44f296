"""Gresho metrics: a snapshot against the steady vortex (the IC's own profile), radii
from the vortex centre (minimum image), inside the unit square's inscribed circle
r < 0.5, velocities in units of the peak speed 1:

- ``L1_vphi_binned``: mean over the radial bins (0.02 wide, 25 of them; empty ones
  skipped) of |mean v_phi - mean exact v_phi(r_i)|, both over the bin's particles (so
  the binning of a kinked profile adds no bias of its own): the headline, as Springel
  (2010) and SWIFT plot it;
- ``L1_vphi``: mean over the particles of |v_phi,i - v_phi(r_i)|, which also counts the
  scatter about the binned profile;
- ``kinetic_energy_loss``: 1 - E_kin / E_kin(t = 0), the particles' kinetic energy
  against that of the IC as written (the scene's ``kinetic0``): the exact flow keeps it,
  viscosity in the shear turns it into heat;
- ``vr_rms``: the RMS radial velocity, the particle noise the zeroth-order (E0) error
  of the SPH pressure force drives (exactly 0 in the exact flow);
- ``pairing_fraction``, ``bad_particles`` as for the other problems.

``details["resolution"]`` holds ``vortex``: the radius of the velocity peak (0.2) in
smoothing lengths h (median hsmooth). With the peak inside one kernel support
(vortex < 2) the kernel smooths the whole core, and the profile metrics are not
judged (``details["unmeasurable"]``).
"""
from __future__ import annotations

import numpy as np

from ...scoring import detectors
from ...scoring.snapshot import Particles, Score, finite_or_none, pairing_fraction, smoothing_length
from . import exact

METRICS = ("L1_vphi_binned", "L1_vphi", "kinetic_energy_loss", "vr_rms", "pairing_fraction", "bad_particles")
R_MAX = 0.5                    # the unit square's inscribed circle
BIN_WIDTH = 0.02
# The velocity peak (r = 0.2) in smoothing lengths below which the core is one kernel.
MIN_VORTEX_H = 2.0
_PROFILE_METRICS = ("L1_vphi_binned", "L1_vphi", "kinetic_energy_loss", "vr_rms")


def vortex_profile(r, vphi, edges=None) -> dict:
    """Binned v_phi of the run and of the exact vortex at the same particles."""
    edges = np.arange(0.0, R_MAX + 0.5 * BIN_WIDTH, BIN_WIDTH) if edges is None else edges
    centres, count, mean, std = detectors.binned(r, vphi, edges)
    _, _, exact_mean, _ = detectors.binned(r, exact.v_phi(r), edges)
    return {"edges": edges, "centres": centres, "count": count, "mean": mean, "std": std,
            "exact_mean": exact_mean}


def score(p: Particles, scene: dict, t: float) -> Score:
    """Gresho metrics at elapsed time ``t`` (see the module docstring)."""
    box = [float(b) for b in scene["box"]]
    d = detectors.min_image(p.pos[:, :2] - np.asarray(scene["centre"][:2]), box)
    r, vphi, vr = exact.azimuthal(d, p.vel)
    inside = r < R_MAX
    prof = vortex_profile(r[inside], vphi[inside])
    filled = prof["count"] > 0
    metrics = {
        "L1_vphi_binned": float(np.mean(np.abs(prof["mean"] - prof["exact_mean"])[filled])),
        "L1_vphi": float(np.mean(np.abs(vphi[inside] - exact.v_phi(r[inside])))),
        "vr_rms": float(np.sqrt(np.mean(vr[inside] ** 2))),
    }
    kinetic = float(np.sum(0.5 * p.mass * np.sum(p.vel[:, :2] ** 2, axis=1)))
    kinetic0 = float(scene["kinetic0"])
    metrics["kinetic_energy_loss"] = 1.0 - kinetic / kinetic0
    metrics["pairing_fraction"] = pairing_fraction(p, scene, 2)
    h, h_from = smoothing_length(p, inside, float(scene["rho0"]), 2)
    vortex_h = exact.R_PEAK / h
    unmeasurable = {}
    if vortex_h < MIN_VORTEX_H:
        reason = (f"the velocity peak (r = {exact.R_PEAK:g}) is {vortex_h:.3g} h from the centre, inside one "
                  f"kernel support (needs {MIN_VORTEX_H:g} h: a resolution of "
                  f"{scene.get('resolution', '?')} particles per axis is too coarse)")
        for name in _PROFILE_METRICS:
            unmeasurable[name] = reason
            metrics[name] = None
    peak = int(np.nanargmax(np.where(filled, prof["mean"], -np.inf)))
    details = {"h": h, "h_from": h_from, "bin_width": BIN_WIDTH, "r_max": R_MAX, "n_compared": int(inside.sum()),
               "kinetic": kinetic, "kinetic0": kinetic0, "kinetic_exact": scene.get("kinetic_exact"),
               "peak_vphi": float(prof["mean"][peak]), "peak_radius": float(prof["centres"][peak]),
               "resolution": {"vortex": vortex_h}, "unmeasurable": unmeasurable}
    line_r = np.linspace(0.0, R_MAX, 1001)
    profile = {"r": r[inside], "vphi": vphi[inside], "vr": vr[inside], "line_r": line_r,
               "line_vphi": exact.v_phi(line_r), **{k: prof[k] for k in ("centres", "mean", "std", "exact_mean")},
               "pos": p.pos, "vel": p.vel, "centre": scene["centre"], "h": h}
    return Score("gresho", t, {k: finite_or_none(v) for k, v in metrics.items()}, details, profile)
