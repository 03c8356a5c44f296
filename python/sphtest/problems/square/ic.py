"""The square test (Saitoh & Makino 2013, ApJ 768, 44, §4.3): a dense square in pressure equilibrium.

A square of density 4 and side 1/2 centred in the periodic unit box, gas of density
1 around it, P = 2.5 everywhere, gamma 5/3, at rest (or, as the second case,
everything moving with v = (1, 1): after t = 1 the square is back where it started).
Nothing should happen: the exact solution at time t is the IC translated by v t.
Density-entropy SPH smooths rho across the contact but not the entropy, so P
jumps there, the contact gains a surface tension and the square rounds into a
circle; a pressure-based formulation or artificial conductivity removes it.

The contrast is made by particle spacing at equal mass (Saitoh & Makino's and
Hopkins 2013's choice; SWIFT's ``makeIC.py`` too): the square is a glass of N x N
particles in a 1/2 x 1/2 box (spacing 1/(2N)), the gas an N x N glass of the unit
box with the square cut out (spacing 1/N). Equal masses keep every particle's
kernel at the same neighbour number and mass resolution on both sides; unequal
masses (SWIFT's ``makeICDifferentMasses.py``) put four times the mass on a dense
particle, and the density-entropy estimate across the contact is then worse, not
better, for the formulation under test. ``resolution`` N is the particles along
the box in the gas (N/2 along the square's side at spacing 1/N; N along it inside).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import UserError
from ...io import tipsy
from ...io.scene import fail, number, vector
from ...io.units import Units
from .. import common

GAMMA = 5.0 / 3.0
UNITS = (6.0, 2.65e9)            # dKpcUnit, dMsolUnit: the Sedov scene's (any fixed pair does; P is in code units)
RHO_SQUARE, RHO_GAS = 4.0, 1.0
PRESSURE = 2.5
HALF_SIDE = 0.25                 # the square spans [-1/4, 1/4)^2 in the box [-1/2, 1/2)^2
MOVING_VELOCITY = (1.0, 1.0)     # diagonal: one box length per unit time in x and y
ETA_COURANT = 0.3
# t = 1 in 20 base steps of 0.05 (the rungs split them), snapshots at t = 0.5 and 1.
N_STEPS, DELTA, OUT_INTERVAL = 20, 0.05, 10


@dataclass(frozen=True)
class SquareLayout:
    """A square IC's boxes and (approximate: the cut glass varies by a few) counts."""

    resolution: int
    dim: int = 2

    @property
    def box(self) -> tuple:
        return (1.0, 1.0)

    @property
    def gas_shape(self) -> tuple:
        return (self.resolution, self.resolution)

    @property
    def square_box(self) -> tuple:
        return (2 * HALF_SIDE, 2 * HALF_SIDE)

    @property
    def particle_mass(self) -> float:
        """Density 1 at spacing 1/N: m = 1/N^2 (the square's N^2 particles in area 1/4 give 4)."""
        return 1.0 / self.resolution ** 2

    @property
    def n_particles(self) -> int:
        """N^2 in the square plus about 3/4 N^2 around it."""
        n = self.resolution ** 2
        return n + round(n * (1.0 - (2 * HALF_SIDE) ** 2))


def square_layout(dim: int = 2, resolution: int = 64) -> SquareLayout:
    """The layout for ``resolution`` gas particles along the box; 2D only."""
    if dim != 2:
        raise UserError(f"square: --dim {dim}; expected 2 (the square test is two-dimensional)")
    n = int(resolution)
    if n != resolution or n < 8 or n % 4:
        raise UserError(f"square: --resolution {resolution!r}; expected a multiple of 4, at least 8 "
                        "(gas particles along the box)")
    return SquareLayout(n)


def inside_square(pos, centre=(0.0, 0.0), box=(1.0, 1.0), half_side: float = HALF_SIDE) -> np.ndarray:
    """Whether each position lies in the square of ``half_side`` centred on ``centre`` (minimum image)."""
    d = np.asarray(pos, dtype=float)[:, :2] - np.asarray(centre, dtype=float)[:2]
    size = np.asarray(box, dtype=float)[:2]
    d -= size * np.round(d / size)
    return np.all(np.abs(d) < half_side, axis=1)


def make_blocks(layout: SquareLayout, *, seed: int = 0, cache=None, glass_options: dict | None = None):
    """The gas glass (N x N in the unit box) and the square's (N x N in a 1/2 x 1/2 box)."""
    specs = [{"shape": layout.gas_shape, "box": layout.box, "seed": seed},
             {"shape": layout.gas_shape, "box": layout.square_box, "seed": seed + 1}]
    return common.glass_blocks(specs, cache=cache, gamma=GAMMA, glass_options=glass_options)


def square_from_blocks(layout: SquareLayout, gas_block, square_block, *, moving: bool = False,
                       units: Units | None = None, n_smooth=None, preset: str | None = None,
                       n_steps: int = N_STEPS, dDelta: float = DELTA, out_interval: int = OUT_INTERVAL,
                       eta_courant: float = ETA_COURANT) -> common.IC:
    """The IC: the square's glass, the gas glass outside it, equal masses, u = P / ((gamma - 1) rho)."""
    units = units or Units(*UNITS)
    common.check_block(gas_block, layout.gas_shape, layout.box, "square: gas glass")
    common.check_block(square_block, layout.gas_shape, layout.square_box, "square: square glass")
    n_smooth = common.run_n_smooth(2) if n_smooth is None else float(n_smooth)
    gas = gas_block.pos[~inside_square(gas_block.pos)]
    square = square_block.pos
    pos = np.concatenate([square, gas])
    # Each region's nominal density (not its SPH estimate): the pressure is uniform by construction.
    rho = np.concatenate([np.full(len(square), RHO_SQUARE), np.full(len(gas), RHO_GAS)])
    u = PRESSURE / ((GAMMA - 1.0) * rho)
    temp = units.T_from_u(u, GAMMA, common.MEAN_MOLECULAR_WEIGHT)
    velocity = MOVING_VELOCITY if moving else (0.0, 0.0)
    vel = np.tile(np.asarray(velocity, dtype=float), (len(pos), 1))
    mass = layout.particle_mass
    rho_sph, fball = common.density_pass(pos, mass, layout.box, 2, GAMMA, n_smooth)
    snap = tipsy.gas_snapshot(0.0, mass, pos, vel, rho=rho_sph, temp=temp, hsmooth=fball / 2.0,
                              metals=0.0, phi=0.0, byteorder="big")
    parameters = common.run_parameters(dim=2, box=layout.box, gamma=GAMMA, units=units, eta_courant=eta_courant,
                                       n_steps=n_steps, dDelta=dDelta, out_interval=out_interval, n_smooth=n_smooth)
    scene = common.base_scene("square", 2, layout.box, GAMMA, len(pos), units, preset, layout.resolution,
                              {"gas": gas_block.recipe, "square": square_block.recipe})
    scene.update({
        "rho_square": RHO_SQUARE, "rho_gas": RHO_GAS, "P0": PRESSURE, "half_side": HALF_SIDE,
        "centre": [0.0, 0.0, 0.0], "velocity": [*velocity, 0.0], "n_square": int(len(square)),
        "n_gas": int(len(gas)), "t_end": n_steps * dDelta, "n_smooth": n_smooth, "particle_mass": mass,
    })
    comment = (f"Square test ({'moving' if moving else 'at rest'}, resolution {layout.resolution}: "
               f"{len(square)} + {len(gas)} particles), written by sphtest ic")
    return common.IC(snap, parameters, scene, comment)


def make_square(dim: int = 2, resolution: int = 64, *, seed: int = 0, cache=None,
                glass_options: dict | None = None, **kwargs) -> common.IC:
    """The square IC from scratch; ``kwargs`` go to :func:`square_from_blocks` (moving, preset, n_steps...)."""
    layout = square_layout(dim, resolution)
    gas, square = make_blocks(layout, seed=seed, cache=cache, glass_options=glass_options)
    return square_from_blocks(layout, gas, square, **kwargs)


def check_scene(path, scene: dict) -> None:
    """The sidecar's square keys: the two densities, the pressure, the square and its velocity."""
    for key in ("rho_square", "rho_gas", "P0", "half_side"):
        number(path, scene, key, positive=True)
    if not scene["rho_square"] > scene["rho_gas"]:
        fail(path, "rho_square", f"{scene['rho_square']!r} is not above rho_gas {scene['rho_gas']!r}",
             "a square denser than the gas around it")
    if not 2 * scene["half_side"] < min(float(b) for b in scene["box"][:2]):
        fail(path, "half_side", f"{scene['half_side']!r} makes a square wider than the box",
             "a square inside the periodic box")
    vector(path, scene, "centre")
    vector(path, scene, "velocity")


def exact_centre(scene: dict, t: float) -> np.ndarray:
    """The square's centre at elapsed time ``t``: carried by the uniform velocity, wrapped into the box."""
    box = np.asarray(scene["box"][:2], dtype=float)
    c = np.asarray(scene["centre"][:2], dtype=float) + np.asarray(scene["velocity"][:2], dtype=float) * t
    return c - box * np.round(c / box)


def states(scene: dict) -> dict:
    """The two uniform states: rho, P, u."""
    g = float(scene["gamma"])
    P = float(scene["P0"])
    return {side: {"rho": float(scene[key]), "P": P, "u": P / ((g - 1.0) * float(scene[key]))}
            for side, key in (("square", "rho_square"), ("gas", "rho_gas"))}


