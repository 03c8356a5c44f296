"""The exact Gresho vortex ``sphtest analytic gresho`` writes (any time: it is steady)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..profile import Profile, check_gamma, load_sidecar, number
from . import exact

STANDARD = {"gamma": 5.0 / 3.0, "p0": 0.0}


def gresho_profile(t: float, gamma: float | None, dim: int | None, n: int, sidecar: Path | None = None,
                   data: dict | None = None) -> Profile:
    """r in [0, 0.5] (the unit square's inscribed circle): rho, v (= v_phi), P, u."""
    g, p0, source = STANDARD["gamma"], STANDARD["p0"], "standard vortex"
    if sidecar is not None:
        data = data if data is not None else load_sidecar(sidecar)
        g = number(sidecar, data, "gamma")
        p0 = number(sidecar, data, "p0", default=0.0)
        source = str(sidecar)
    g = gamma if gamma is not None else g
    check_gamma(g, sidecar)
    r = np.linspace(0.0, 0.5, n)
    rho = np.full(n, exact.RHO)
    P = exact.pressure(r, p0)
    columns = {"r": r, "rho": rho, "v": exact.v_phi(r), "P": P, "u": P / ((g - 1.0) * rho)}
    return Profile("r", columns, f"Gresho-Chan vortex ({source}), gamma {g:g}, t = {t:g} (steady)")
