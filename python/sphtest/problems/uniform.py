"""The layout of a scene cut from one uniform glass: ``resolution`` particles along each
axis of a periodic cube (square, segment) of side ``side`` centred on the origin.

The Gresho vortex (unit square) and the Noh implosion (side 2, as SWIFT's) are such
scenes; their flows are set on top of the glass's positions.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import UserError
from ..io import tipsy
from ..io.units import Units
from . import common


@dataclass(frozen=True)
class UniformLayout:
    """Counts and box of a uniform-glass scene, known without relaxing anything."""

    dim: int
    resolution: int
    side: float = 1.0

    @property
    def shape(self) -> tuple:
        return (self.resolution,) * self.dim

    @property
    def box(self) -> tuple:
        return (float(self.side),) * self.dim

    @property
    def n(self) -> int:
        return self.resolution ** self.dim

    n_particles = n

    @property
    def volume(self) -> float:
        return float(self.side) ** self.dim

    def particle_mass(self, rho: float = 1.0) -> float:
        """Equal masses giving the mean density ``rho``."""
        return rho * self.volume / self.n


def uniform_layout(test: str, dim: int, resolution, side: float = 1.0, dims=(1, 2, 3)) -> UniformLayout:
    """The layout, refusing a dimension the problem does not have or a resolution below 2."""
    if dim not in dims:
        raise UserError(f"{test}: --dim {dim}; expected {' or '.join(map(str, dims))}")
    n = int(resolution)
    if n != resolution or n < 2:
        raise UserError(f"{test}: --resolution {resolution!r}; expected an integer >= 2 (particles per axis)")
    return UniformLayout(int(dim), n, float(side))


def flow_ic(test: str, layout: UniformLayout, block, *, rho0: float, velocity, pressure, gamma: float,
            kernel: int, n_smooth: float, run: dict, preset: str | None, n_steps: int, dDelta: float,
            out_interval: int, eta_courant: float, comment: str, density=None):
    """A flow set on a uniform glass: ``velocity(pos)`` and ``pressure(pos)`` at each particle.

    Equal masses of mean density ``rho0``, or with ``density(pos)`` masses in proportion
    to it (m_i = density(pos_i) V / N: a density profile by mass on the one glass). The
    pressure goes in through u_i = P_i / ((gamma - 1) rho_i), rho_i the glass's own SPH
    density with the run's kernel and nSmooth, so each particle starts at its exact
    pressure however the glass's density scatters. Dimensionless units (pkdgrav3 without dKpcUnit/dMsolUnit).
    The scene holds ``kinetic0`` and ``thermal0``, the energies of the particles as
    written (float32 masses and velocities), which the scores measure losses against.
    """
    common.check_block(block, layout.shape, layout.box, f"{test}: glass")
    units = Units.dimensionless()
    pos = np.asarray(block.pos, dtype=np.float64)
    mass = layout.particle_mass(rho0) if density is None else layout.particle_mass(1.0) * density(pos)
    rho, fball = common.density_pass(pos, mass, layout.box, layout.dim, gamma, n_smooth, kernel)
    u = pressure(pos) / ((gamma - 1.0) * rho)
    snap = tipsy.gas_snapshot(0.0, mass, pos, velocity(pos), rho=rho, hsmooth=fball / 2.0, metals=0.0, phi=0.0,
                              temp=units.T_from_u(u, gamma, common.MEAN_MOLECULAR_WEIGHT), byteorder="big")
    parameters = common.run_parameters(dim=layout.dim, box=layout.box, gamma=gamma, units=units,
                                       eta_courant=eta_courant, n_steps=n_steps, dDelta=dDelta,
                                       out_interval=out_interval, n_smooth=n_smooth)
    parameters.update(run, iKernelType=int(kernel))
    scene = common.base_scene(test, layout.dim, layout.box, gamma, layout.n, units, preset, layout.resolution,
                              block.recipe)
    m32 = snap.gas["mass"].astype(np.float64)
    v32 = np.column_stack([snap.gas[c] for c in ("vx", "vy", "vz")[:layout.dim]]).astype(np.float64)
    scene.update({"rho0": float(rho0), "centre": [0.0, 0.0, 0.0],
                  "kinetic0": float(0.5 * np.sum(m32 * np.sum(v32 ** 2, axis=1))), "thermal0": float(np.sum(m32 * u)),
                  "t_end": n_steps * dDelta, "n_smooth": float(n_smooth),
                  "particle_mass": float(np.mean(mass))})
    return common.IC(snap, parameters, scene, comment)
