"""The KH band ``sphtest analytic kh`` writes: the equilibrium across y, and linear theory's amplitude."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..profile import Profile, check_gamma, load_sidecar, number
from . import exact


def kh_profile(t: float, gamma: float | None, dim: int | None, n: int, sidecar: Path | None = None,
               data: dict | None = None) -> Profile:
    """y in [-1/2, 1/2): rho, v (= v_x), P, u of the band; the title gives M(t) of linear theory."""
    setup, source = dict(exact.STANDARD), "McNally et al. 2012"
    if sidecar is not None:
        data = data if data is not None else load_sidecar(sidecar)
        setup = {k: number(sidecar, data, k, default=v) for k, v in exact.STANDARD.items()}
        source = str(sidecar)
    if gamma is not None:
        setup["gamma"] = float(gamma)
    check_gamma(setup["gamma"], sidecar)
    y = np.linspace(-0.5, 0.5, n, endpoint=False)
    rho = exact.density(y, setup)
    P = np.full(n, setup["P0"])
    columns = {"y": y, "rho": rho, "v": exact.shear_velocity(y, setup), "P": P, "u": P / ((setup["gamma"] - 1.0) * rho)}
    title = (f"Kelvin-Helmholtz band ({source}), gamma {setup['gamma']:g}, t = {t:g}: linear theory's mode "
             f"amplitude {float(exact.linear_amplitude(t, setup)):.4g} (growth rate {exact.growth_rate(setup):.4g})")
    return Profile("y", columns, title)
