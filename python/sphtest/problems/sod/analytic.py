"""The exact Sod profile ``sphtest analytic sod`` writes: the standard tube or a sidecar's scene."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import UserError
from ..profile import Profile, check_gamma, load_sidecar, number, numbers
from .exact import PeriodicTube, State, solve

STANDARD = {"left": State(1.0, 0.0, 1.0), "right": State(0.125, 0.0, 0.1), "gamma": 1.4}


def _state(path: Path, data: dict, side: str) -> State:
    block = data.get(side)
    if not isinstance(block, dict):
        raise UserError(f"{path}: {side}: {'missing' if block is None else repr(block)}; "
                        'expected an object {"rho": .., "P": .., "v": ..}')
    where = f"{side}."
    if isinstance(block.get("v"), list) and block["v"]:
        block = {**block, "v": block["v"][0]}  # a velocity vector: the tube runs along x
    return State(
        rho=number(path, block, "rho", where),
        u=number(path, block, "v", where, default=0.0),
        p=number(path, block, "P", where),
    )


def _periodic_tube(sidecar, left, right, g, interfaces, box, t) -> PeriodicTube:
    """The sidecar's periodic tube, refused unless its interfaces are half a tube apart and t is before they meet."""
    length = box[0]
    x0 = interfaces[0]
    gap = (interfaces[1] - x0) % length
    if abs(gap - 0.5 * length) > 1e-9 * length:
        raise UserError(
            f"{sidecar}: interfaces: {interfaces}; expected the second half a box length "
            f"({0.5 * length:g}) from the first, as in a periodic tube"
        )
    tube = PeriodicTube(left, right, g, length=length, x0=x0)
    if t > tube.valid_until():
        raise UserError(
            f"{sidecar}: interfaces: at elapsed time {t:g} the waves of the two interfaces "
            f"have met (at {tube.valid_until():.6g}); expected an elapsed time before that"
        )
    return tube


def sod_profile(t: float, gamma: float | None, dim: int | None, n: int, sidecar: Path | None = None,
                data: dict | None = None) -> Profile:
    """Exact Sod-tube profile at elapsed time ``t``: the standard tube or a sidecar's scene.

    ``data`` is the parsed sidecar (read from ``sidecar`` if not given); ``dim`` is not used.
    """
    if sidecar is None:
        left, right = STANDARD["left"], STANDARD["right"]
        g = gamma if gamma is not None else STANDARD["gamma"]
        interfaces, box, source = [0.0], None, "standard Sod"
    else:
        data = data if data is not None else load_sidecar(sidecar)
        left, right = _state(sidecar, data, "left"), _state(sidecar, data, "right")
        g = gamma if gamma is not None else number(sidecar, data, "gamma")
        interfaces = numbers(sidecar, data, "interfaces", 1, 2) or [0.0]
        box = numbers(sidecar, data, "box", 1, 3)
        source = sidecar.name  # a name, not the machine's path, in a figure's title
    check_gamma(g, sidecar)
    x_lo, x_hi = (-0.5, 0.5) if box is None else (-0.5 * box[0], 0.5 * box[0])
    x = np.linspace(x_lo, x_hi, n)
    x0 = interfaces[0]
    try:
        if len(interfaces) == 2 and box is not None:
            out = _periodic_tube(sidecar, left, right, g, interfaces, box, t).profile(x, t)
        else:
            sol = solve(left, right, g)
            xi = np.where(x < x0, -np.inf, np.inf) if t == 0 else (x - x0) / t
            out = sol.sample(xi)
    except ValueError as err:
        raise UserError(f"{sidecar or '--gamma'}: states: {err}; expected rho > 0, P > 0 (or both 0)")
    columns = {"x": x, "rho": out["rho"], "v": out["u"], "P": out["p"], "u": out["e"]}
    return Profile("x", columns, f"Sod ({source}), gamma {g:g}, t = {t:g}")
