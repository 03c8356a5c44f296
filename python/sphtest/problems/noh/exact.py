"""The Noh implosion (Noh 1987, J. Comput. Phys. 72, 78): cold gas of density rho0
streaming at speed v0 towards a point (3D), a line (2D) or a plane (1D).

A shock leaves the centre at u_s = (gamma - 1) v0 / 2 (r_s = t/3 for gamma 5/3, v0
= 1). Behind it the gas is at rest with all its kinetic energy turned into heat:

    rho_2 = rho0 ((gamma + 1) / (gamma - 1))^d     (4, 16, 64 for gamma 5/3 in d = 1, 2, 3)
    u_2 = v0^2 / 2,   P_2 = (gamma - 1) rho_2 u_2   (16/3 in 2D, 64/3 in 3D)

Ahead of it the gas still streams in, compressed by the convergence alone:
rho = rho0 (1 + v0 t / r)^(d - 1), v = -v0 (radially), and its pressure is the
ambient P0 (rho/rho0)^gamma (adiabatic; the exact problem has P0 = 0). The entropy
function A = P / rho^gamma of the shocked gas is uniform, A_2 = P_2 / rho_2^gamma:
the excess numerical schemes leave at the centre (Noh's "wall heating") is measured
against it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NohSolution:
    """The Noh implosion in ``dim`` dimensions."""

    dim: int
    gamma: float = 5.0 / 3.0
    rho0: float = 1.0
    v0: float = 1.0
    p0: float = 0.0

    def __post_init__(self):
        if self.dim not in (1, 2, 3):
            raise ValueError(f"dim = {self.dim}; expected 1, 2 or 3")
        if not self.gamma > 1:
            raise ValueError(f"gamma = {self.gamma}; expected gamma > 1")
        if not (self.rho0 > 0 and self.v0 > 0 and self.p0 >= 0):
            raise ValueError("expected rho0 > 0, v0 > 0 and p0 >= 0")

    @property
    def shock_speed(self) -> float:
        return 0.5 * (self.gamma - 1.0) * self.v0

    @property
    def rho_post(self) -> float:
        return self.rho0 * ((self.gamma + 1.0) / (self.gamma - 1.0)) ** self.dim

    @property
    def u_post(self) -> float:
        return 0.5 * self.v0 ** 2

    @property
    def p_post(self) -> float:
        return (self.gamma - 1.0) * self.rho_post * self.u_post

    @property
    def entropy_post(self) -> float:
        """A_2 = P_2 / rho_2^gamma."""
        return self.p_post / self.rho_post ** self.gamma

    def shock_radius(self, t: float) -> float:
        return self.shock_speed * float(t)

    def rho_pre(self, r, t: float) -> np.ndarray:
        """The density just ahead of the shock, and anywhere the inflow has not met it."""
        r = np.asarray(r, dtype=float)
        ratio = np.where(r > 0, self.v0 * float(t) / np.where(r > 0, r, 1.0), np.inf if t > 0 else 0.0)
        return self.rho0 * (1.0 + ratio) ** (self.dim - 1)

    def profile(self, r, t: float) -> dict:
        """rho, v (radial), P, u, A at radii ``r`` and time ``t``."""
        r = np.asarray(r, dtype=float)
        inside = r < self.shock_radius(t)
        rho_in = self.rho_pre(np.where(inside, 1.0, r), t)
        rho = np.where(inside, self.rho_post, rho_in)
        p_pre = self.p0 * (rho / self.rho0) ** self.gamma
        P = np.where(inside, self.p_post, p_pre)
        return {"rho": rho, "v": np.where(inside, 0.0, -self.v0), "P": P,
                "u": P / ((self.gamma - 1.0) * rho), "A": P / rho ** self.gamma}


def noh(dim: int, gamma: float = 5.0 / 3.0, rho0: float = 1.0, v0: float = 1.0, p0: float = 0.0) -> NohSolution:
    return NohSolution(int(dim), float(gamma), float(rho0), float(v0), float(p0))
