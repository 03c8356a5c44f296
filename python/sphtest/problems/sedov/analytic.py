"""The exact Sedov-Taylor profile ``sphtest analytic sedov`` writes: the standard blast or a sidecar's."""
from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from ...errors import UserError
from ..profile import Profile, check_gamma, load_sidecar, number, numbers
from .exact import sedov

STANDARD = {"energy": 1.0, "rho0": 1.0, "gamma": 5.0 / 3.0, "dim": 3}


def _dim(path: Path, data: dict) -> int:
    value = number(path, data, "dim", default=3.0)
    if value not in (1.0, 2.0, 3.0):
        raise UserError(f"{path}: dim: {value:g}; expected 1, 2 or 3")
    return int(value)


def _blast_parameters(gamma, dim, sidecar, data) -> tuple[dict, list | None, str]:
    """(energy, rho0, gamma, dim), the box and the source's name: the standard blast, a sidecar's, options on top."""
    params = dict(STANDARD)
    box = None
    source = "standard Sedov"
    if sidecar is not None:
        data = data if data is not None else load_sidecar(sidecar)
        params["energy"] = number(sidecar, data, "energy")
        params["rho0"] = number(sidecar, data, "rho0")
        if gamma is None:
            params["gamma"] = number(sidecar, data, "gamma")
        if dim is None:
            params["dim"] = _dim(sidecar, data)
        box = numbers(sidecar, data, "box", 1, 3)
        source = sidecar.name  # a name, not the machine's path, in a figure's title
    params["gamma"] = gamma if gamma is not None else params["gamma"]
    params["dim"] = dim if dim is not None else params["dim"]
    return params, box, source


def sedov_profile(t: float, gamma: float | None, dim: int | None, n: int,
                  sidecar: Path | None = None, data: dict | None = None) -> Profile:
    """Exact Sedov–Taylor profile at elapsed time ``t`` on r in [0, 1.2 r_s]."""
    params, box, source = _blast_parameters(gamma, dim, sidecar, data)
    check_gamma(params["gamma"], sidecar)
    try:
        blast = sedov(**params)
    except ValueError as err:
        raise UserError(f"{sidecar or '--gamma/--dim'}: Sedov parameters: {err}")
    rs = blast.shock_radius(t)
    if box is not None and rs > 0.5 * min(box[: params["dim"]]):
        click.echo(
            f"sphtest: warning: shock radius {rs:.4g} exceeds half the box ({0.5 * min(box):g}); "
            "the periodic images of the blast interact there",
            err=True,
        )
    r_max = 1.2 * rs if rs > 0 else (0.5 * min(box) if box else 1.0)
    r = np.linspace(0.0, r_max, n)
    out = blast.profile(r, t)
    columns = {"r": r, "rho": out["rho"], "v": out["v"], "P": out["p"], "u": out["u"]}
    title = (f"Sedov ({source}), dim {params['dim']}, gamma {params['gamma']:g}, "
             f"E {params['energy']:g}, t = {t:g}, r_s = {rs:.5g}")
    return Profile("r", columns, title)
