"""The Gresho–Chan vortex (Gresho & Chan 1990; the SPH form of Springel 2010 and
SWIFT's ``GreshoVortex_2D``): a steady rotating flow of uniform density whose
centrifugal force the pressure gradient balances, so the exact solution at any
time is the initial state.

With rho = 1 and the vortex centred on the origin,

    v_phi = 5 r               (r < 0.2)        P = P0 + 5 + 12.5 r^2
            2 - 5 r           (0.2 <= r < 0.4)     P0 + 9 + 12.5 r^2 - 20 r + 4 ln(5 r)
            0                 (r >= 0.4)           P0 + 3 + 4 ln 2

(dP/dr = rho v_phi^2 / r in each ring; P is continuous at 0.2 and 0.4). ``P0``
adds a constant pressure that changes the Mach number, not the dynamics of the
exact flow; the standard vortex has P0 = 0 (peak Mach number 0.33 for gamma 5/3).
"""
from __future__ import annotations

import math

import numpy as np

R_PEAK = 0.2            # v_phi peaks (v = 1) here
R_EDGE = 0.4            # the vortex ends here: gas at rest beyond
RHO = 1.0


def v_phi(r) -> np.ndarray:
    """The azimuthal velocity at radius ``r``."""
    r = np.asarray(r, dtype=float)
    return np.where(r < R_PEAK, 5.0 * r, np.where(r < R_EDGE, 2.0 - 5.0 * r, 0.0))


def pressure(r, p0: float = 0.0) -> np.ndarray:
    """The pressure at radius ``r`` (``p0`` the constant added to the standard vortex)."""
    r = np.asarray(r, dtype=float)
    ring = 9.0 + 12.5 * r ** 2 - 20.0 * r + 4.0 * np.log(np.maximum(5.0 * r, 1e-300))
    return p0 + np.where(r < R_PEAK, 5.0 + 12.5 * r ** 2, np.where(r < R_EDGE, ring, 3.0 + 4.0 * math.log(2.0)))


def kinetic_energy(rho: float = RHO) -> float:
    """The vortex's kinetic energy per unit length: pi rho int v_phi^2 r dr = pi rho / 37.5."""
    # int_0^0.2 25 r^3 dr = 0.01; int_0.2^0.4 (2 - 5r)^2 r dr = 1/60.
    return math.pi * rho * (0.01 + 1.0 / 60.0)


def azimuthal(pos, vel) -> tuple:
    """(r, v_phi, v_r) of 2D positions and velocities about the origin (v_phi, v_r 0 at r = 0)."""
    pos = np.asarray(pos, dtype=float)[:, :2]
    vel = np.asarray(vel, dtype=float)[:, :2]
    r = np.hypot(pos[:, 0], pos[:, 1])
    safe = np.where(r > 0, r, 1.0)
    vphi = np.where(r > 0, (pos[:, 0] * vel[:, 1] - pos[:, 1] * vel[:, 0]) / safe, 0.0)
    vr = np.where(r > 0, (pos[:, 0] * vel[:, 0] + pos[:, 1] * vel[:, 1]) / safe, 0.0)
    return r, vphi, vr


def velocity(pos) -> np.ndarray:
    """The vortex's Cartesian velocity at 2D positions ``pos`` (N, 2)."""
    pos = np.asarray(pos, dtype=float)[:, :2]
    r = np.hypot(pos[:, 0], pos[:, 1])
    factor = np.where(r > 0, v_phi(r) / np.where(r > 0, r, 1.0), 0.0)
    return np.column_stack([-pos[:, 1] * factor, pos[:, 0] * factor])
