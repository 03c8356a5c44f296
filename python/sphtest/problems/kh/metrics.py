"""Kelvin–Helmholtz metrics: the seeded mode against linear theory, and mixing.

- ``mode_amplitude``: McNally's M (``exact.mode_amplitude``) with volumes m_i / rho_i;
  ``mode_amplitude_linear``: the reference M(t) of linear theory (``exact.linear_amplitude``);
- ``amplitude_log_err``: ln(M / M_linear), the run's growth against linear theory's since
  t = 0 (-0.69: half the amplitude it should have). Judged while linear theory holds:
  M_linear <= ``LINEAR_LIMIT`` (t <~ 1.05 for the standard setup); afterwards the rolls
  are nonlinear and the metric is reported as not judged;
- ``mixing``: the volume mean of 4 c (1 - c), c a particle's colour (``mixing.colour``:
  0 light, 1 dense, from its mass) averaged over its nSmooth nearest neighbours: 0 for
  two unmixed fluids, 1 fully mixed. The smooth IC starts at ``mixing0`` (the scene's;
  0.09 at 64^2); ``mixing_gain`` = mixing - mixing0, the interface the rolls have made;
- ``energy_err``: (kinetic + thermal) / the IC's - 1;
- ``pairing_fraction``, ``bad_particles`` as for the other problems.

``details["resolution"]`` holds ``interface``: L (0.025) in smoothing lengths h.
"""
from __future__ import annotations

import numpy as np

from ...scoring.snapshot import Particles, Score, finite_or_none, pairing_fraction, smoothing_length
from . import exact
from .mixing import colour, mixedness

METRICS = ("mode_amplitude", "mode_amplitude_linear", "amplitude_log_err", "mixing", "mixing_gain", "energy_err",
           "pairing_fraction", "bad_particles")
LINEAR_LIMIT = 0.05


def volumes(p: Particles, scene: dict) -> np.ndarray:
    """m_i / rho_i; the mean volume where a code wrote no density."""
    mean = float(np.prod(scene["box"][:2])) / p.n
    return np.where(p.rho > 0, p.mass / np.where(p.rho > 0, p.rho, 1.0), mean)


def score(p: Particles, scene: dict, t: float) -> Score:
    """KH metrics at elapsed time ``t`` (see the module docstring)."""
    setup = exact.setup_of(scene)
    V = volumes(p, scene)
    M = exact.mode_amplitude(p.pos, p.vel[:, 1], V)
    M_lin = float(exact.linear_amplitude(t, setup))
    mix = mixedness(p.pos, p.mass, V, scene)
    energy = float(np.sum(p.mass * (0.5 * np.sum(p.vel[:, :2] ** 2, axis=1) + p.u)))
    energy0 = float(scene["kinetic0"]) + float(scene["thermal0"])
    metrics = {"mode_amplitude": M, "mode_amplitude_linear": M_lin, "amplitude_log_err": float(np.log(M / M_lin)),
               "mixing": mix, "mixing_gain": mix - float(scene.get("mixing0", 0.0)),
               "energy_err": energy / energy0 - 1.0, "pairing_fraction": pairing_fraction(p, scene, 2)}
    unmeasurable = {}
    if M_lin > LINEAR_LIMIT:
        unmeasurable["amplitude_log_err"] = (f"linear theory's amplitude is {M_lin:.3g} at t = {t:.4g}, above "
                                             f"{LINEAR_LIMIT:g}: the rolls are nonlinear")
        metrics["amplitude_log_err"] = None
    h, h_from = smoothing_length(p, slice(None), float(setup["rho1"]), 2)
    details = {"h": h, "h_from": h_from, "growth_rate_linear": exact.growth_rate(setup),
               "linear_limit": LINEAR_LIMIT, "resolution": {"interface": setup["width"] / h},
               "unmeasurable": unmeasurable}
    profile = {"pos": p.pos, "rho": p.rho, "vel": p.vel, "time": t, "M": M, "setup": setup,
               "colour": colour(p.mass, scene)}
    return Score("kh", t, {k: finite_or_none(v) for k, v in metrics.items()}, details, profile)
