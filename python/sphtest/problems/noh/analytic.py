"""The exact Noh implosion ``sphtest analytic noh`` writes: the standard problem or a sidecar's."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import UserError
from ..profile import Profile, check_gamma, load_sidecar, number, numbers
from .exact import noh

STANDARD = {"gamma": 5.0 / 3.0, "dim": 2, "rho0": 1.0, "v0": 1.0, "p0": 0.0}


def noh_profile(t: float, gamma: float | None, dim: int | None, n: int, sidecar: Path | None = None,
                data: dict | None = None) -> Profile:
    """rho, v (radial), P, u on r in [0, 3 r_s] (or up to where the sidecar's box holds the exact inflow)."""
    params, source, box = dict(STANDARD), "standard Noh", None
    if sidecar is not None:
        data = data if data is not None else load_sidecar(sidecar)
        for key in ("gamma", "rho0", "v0"):
            params[key] = number(sidecar, data, key)
        params["p0"] = number(sidecar, data, "p0", default=0.0)
        params["dim"] = int(number(sidecar, data, "dim"))
        box = numbers(sidecar, data, "box", 1, 3)
        source = str(sidecar)
    if gamma is not None:
        params["gamma"] = gamma
    if dim is not None:
        params["dim"] = dim
    check_gamma(params["gamma"], sidecar)
    try:
        sol = noh(**params)
    except ValueError as err:
        raise UserError(f"{sidecar or '--gamma/--dim'}: Noh parameters: {err}") from None
    r_s = sol.shock_radius(t)
    r_max = 3.0 * r_s if r_s > 0 else 1.0
    if box is not None:
        r_max = min(r_max, 0.5 * min(box[:params["dim"]]) - sol.v0 * t) if t > 0 else 0.5 * min(box)
    r = np.linspace(0.0, max(r_max, 0.0), n)
    out = sol.profile(r, t)
    columns = {"r": r, "rho": out["rho"], "v": out["v"], "P": out["P"], "u": out["u"]}
    title = (f"Noh ({source}), dim {params['dim']}, gamma {params['gamma']:g}, t = {t:g}, "
             f"r_s = {r_s:.5g}, rho_2 = {sol.rho_post:.5g}")
    return Profile("r", columns, title)
