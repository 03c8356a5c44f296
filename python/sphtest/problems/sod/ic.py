"""The Sod shock tube as the thesis built it (§3.4.1; reference §1.2 step 5).

Two uniform blocks with an 8:1 particle-number ratio and equal particle masses:
the dense one on the left (x < 0), the sparse one on the right. In the thesis's
long tube each block is relaxed in a 1 x 1/8 x 1/8 box at density 1, then, as
``sod_combine.py`` does, the left is shifted by -1/2 and the right by +1/2 in x
and every coordinate is halved: left x in [-1/2, 0), right x in [0, 1/2), box
1 x 1/16 x 1/16. Masses make the mean density 1, so rho_L = 16/9, rho_R = 2/9;
T_L = 10 K and T_R = 8 K give the pressure ratio 10.

Geometries: ``tube`` in 1D (a lattice whose spacing ratio is 8), 2D (a strip of
glasses) and 3D (the thesis's tube), and ``cube`` (3D), the cubic box the thesis
started with: the x < 0 half of a (2N)^3 glass beside the x >= 0 half of an N^3
glass in the unit box. ``resolution`` N is the number of particles along x on the
dense side of the interface (thesis tube: 256; thesis cube: 64).

The periodic box holds two interfaces, x = 0 and x = +-1/2; the exact solution
holds until the waves from the two meet (``valid_until``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .exact import PeriodicTube, State
from ...errors import UserError
from ...io.scene import fail, number, vector
from ...io.units import Units
from .. import common

GAMMA = 1.4
UNITS = (0.02, 1.96e4)          # dKpcUnit, dMsolUnit (thesis §3.1)
T_LEFT = 10.0                   # K
T_RIGHT = 8.0                   # K: P_R = P_L / 10 at rho_R = rho_L / 8 (thesis eq. 3.17)
NUMBER_RATIO = 8                # dense : sparse particles per volume
ETA_COURANT = 0.4               # the thesis's Sod run
# The thesis ran 100 steps of 0.01 (end time 1.0 code, just inside valid_until ~ 1.02)
# and plotted step 80; every 10th step keeps that snapshot.
N_STEPS, DELTA, OUT_INTERVAL = 100, 0.01, 10
WINDOW = (-0.25, 0.25)          # the thesis compared |x| < 1/4 only
GEOMETRIES = ("tube", "cube")


@dataclass(frozen=True)
class Block:
    """Where one side's particles come from: a ``shape`` glass/lattice in ``box``."""

    shape: tuple
    box: tuple
    min_reps: tuple | None = None   # cube: even tiling along x, so a half is whole tiles

    @property
    def n(self) -> int:
        return math.prod(self.shape)


@dataclass(frozen=True)
class SodLayout:
    """Particle counts and boxes of a Sod IC, known without relaxing anything."""

    geometry: str
    dim: int
    resolution: int
    left: Block                     # the dense glass (tube: all of it; cube: its x < 0 half is used)
    right: Block
    box: tuple                      # the IC's box, ``dim`` lengths
    n_left: int
    n_right: int
    cross: int | None = None        # tube: dense particles across the tube (2D/3D)

    @property
    def n_total(self) -> int:
        return self.n_left + self.n_right

    @property
    def n_particles(self) -> int:
        return self.n_total

    @property
    def volume(self) -> float:
        return float(np.prod(self.box))

    @property
    def total_mass(self) -> float:
        """Mean density 1: the thesis's tube holds mass 1/256 in volume 1/256."""
        return self.volume

    @property
    def particle_mass(self) -> float:
        return self.total_mass / self.n_total

    @property
    def rho_left(self) -> float:
        return self.particle_mass * self.n_left / (0.5 * self.volume)

    @property
    def rho_right(self) -> float:
        return self.particle_mass * self.n_right / (0.5 * self.volume)


def _need(condition: bool, what: str, expected: str):
    if not condition:
        raise UserError(f"sod: {what}; expected {expected}")


def sod_layout(dim: int = 3, resolution: int = 256, geometry: str = "tube", cross: int | None = None) -> SodLayout:
    """The layout of a Sod IC (counts, boxes) for ``resolution`` dense particles along x.

    Tube cross-sections: ``cross`` dense particles across (default N/8, the thesis's
    aspect, but at least 16 in 3D and 32 in 2D so the sparse side holds a kernel
    across its width).
    """
    _need(geometry in GEOMETRIES, f"geometry {geometry!r}", "tube or cube")
    _need(dim in (1, 2, 3), f"--dim {dim}", "1, 2 or 3")
    n = int(resolution)
    _need(n == resolution and n > 0, f"--resolution {resolution!r}", "a positive integer")
    if geometry == "cube":
        _need(dim == 3, f"the cube geometry in {dim}D", "--dim 3")
        # The sparse half is relaxed as N/2 x N x N: at least 8 across for the kernel.
        _need(n % 2 == 0 and n >= 16, f"--resolution {n} for the cube",
              "an even number >= 16 (the x >= 0 half of an N^3 glass, 8 or more particles across)")
        dense = Block((2 * n,) * 3, (1.0,) * 3, (2, 1, 1))
        sparse = Block((n,) * 3, (1.0,) * 3, (2, 1, 1))
        return SodLayout("cube", 3, n, dense, sparse, (1.0, 1.0, 1.0), dense.n // 2, sparse.n // 2)
    if dim == 1:
        _need(n % NUMBER_RATIO == 0, f"--resolution {n} in 1D", "a multiple of 8 (N left, N/8 right)")
        left, right = Block((n,), (1.0,)), Block((n // 8,), (1.0,))
        return SodLayout("tube", 1, n, left, right, (1.0,), left.n, right.n)
    c = int(cross) if cross is not None else max(n // 8, 16 if dim == 3 else 32)
    _need(c >= 2 and c % 2 == 0, f"{c} particles across the tube", "an even number >= 2")
    width = c / n                     # glass box width: cubic cells of 1/N
    if dim == 2:
        _need(n % 4 == 0, f"--resolution {n} in 2D", "a multiple of 4 (N x c left, N/4 x c/2 right)")
        left = Block((n, c), (1.0, width))
        right = Block((n // 4, c // 2), (1.0, width))
    else:
        _need(n % 2 == 0, f"--resolution {n} in 3D", "an even number (N x c x c left, N/2 x c/2 x c/2 right)")
        left = Block((n, c, c), (1.0, width, width))
        right = Block((n // 2, c // 2, c // 2), (1.0, width, width))
    box = (1.0,) + (0.5 * width,) * (dim - 1)
    return SodLayout("tube", dim, n, left, right, box, left.n, right.n, c)


def sod_states(units: Units | None = None, mu: float = common.MEAN_MOLECULAR_WEIGHT) -> dict:
    """The left and right states in code units and SI: rho, P, v, T_K, rho_kgm3, P_Pa."""
    units = units or Units(*UNITS)
    out = {}
    for side, rho, T in (("left", 16.0 / 9.0, T_LEFT), ("right", 2.0 / 9.0, T_RIGHT)):
        P = float(units.pressure_code(rho, T, mu))
        out[side] = {"rho": rho, "P": P, "v": 0.0, "T_K": T,
                     "rho_kgm3": rho * units.density_kgm3, "P_Pa": P * units.pressure_Pa}
    return out


def periodic_tube(states: dict, gamma: float = GAMMA, length: float = 1.0) -> PeriodicTube:
    """The exact solution of the periodic tube (interfaces at 0 and +-length/2)."""
    left, right = (State(states[s]["rho"], states[s]["v"], states[s]["P"]) for s in ("left", "right"))
    return PeriodicTube(left, right, gamma, length=length, x0=0.0)


def place(layout: SodLayout, left_pos: np.ndarray, right_pos: np.ndarray):
    """Positions of the two sides in the IC box.

    Tube: shift left by -1/2, right by +1/2 in x, halve everything (sod_combine.py).
    Cube: the x < 0 half of the dense glass, the x >= 0 half of the sparse one.
    """
    if layout.geometry == "cube":
        left = left_pos[left_pos[:, 0] < 0.0]
        right = right_pos[right_pos[:, 0] >= 0.0]
        for side, pos, n in (("dense", left, layout.n_left), ("sparse", right, layout.n_right)):
            if len(pos) != n:
                raise UserError(f"sod cube: the {side} glass's half holds {len(pos)} particles; expected {n} "
                                "(a glass tiled an even number of times along x)")
        return left, right
    shift = np.zeros(layout.dim)
    shift[0] = 0.5
    left = 0.5 * (left_pos - shift)
    right = 0.5 * (right_pos + shift)
    # Rounding at the seams: keep x in [-1/2, 0) and [0, 1/2).
    left[:, 0] = np.clip(left[:, 0], -0.5, np.nextafter(0.0, -1.0))
    right[:, 0] = np.clip(right[:, 0], 0.0, np.nextafter(0.5, 0.0))
    return left, right


def make_blocks(layout: SodLayout, *, seed: int = 0, cache=None, gamma: float = GAMMA,
                glass_options: dict | None = None):
    """The two sides' particle sets: lattices in 1D, cached (tiled) glasses otherwise."""
    if layout.dim == 1:
        return (common.lattice_block(layout.left.shape, layout.left.box),
                common.lattice_block(layout.right.shape, layout.right.box))
    specs = [{"shape": b.shape, "box": b.box, "seed": seed + k, "min_reps": b.min_reps}
             for k, b in enumerate((layout.left, layout.right))]
    return common.glass_blocks(specs, cache=cache, gamma=gamma, glass_options=glass_options)


def sod_from_blocks(layout: SodLayout, left_block, right_block, *, units: Units | None = None,
                    gamma: float = GAMMA, n_smooth=None, preset: str | None = None,
                    n_steps: int = N_STEPS, dDelta: float = DELTA, out_interval: int = OUT_INTERVAL,
                    eta_courant: float = ETA_COURANT) -> common.IC:
    """Build the IC from the two sides' glasses (``common.Block``); refuses ones that do not fit.

    Temperatures: each particle on its side's isentrope through (mean glass density,
    T_side), with the glass's own density. The end time nSteps*dDelta must lie
    inside ``valid_until``.
    """
    units = units or Units(*UNITS)
    common.check_block(left_block, layout.left.shape, layout.left.box, "sod: left (dense) glass")
    common.check_block(right_block, layout.right.shape, layout.right.box, "sod: right (sparse) glass")
    n_smooth = common.run_n_smooth(layout.dim) if n_smooth is None else float(n_smooth)
    T_left = common.isentrope_temperature(T_LEFT, left_block, gamma, n_smooth)
    T_right = common.isentrope_temperature(T_RIGHT, right_block, gamma, n_smooth)
    if layout.geometry == "cube":
        T_left = T_left[left_block.pos[:, 0] < 0.0]
        T_right = T_right[right_block.pos[:, 0] >= 0.0]
    left_pos, right_pos = place(layout, left_block.pos, right_block.pos)
    pos = np.concatenate([left_pos, right_pos])
    temp = np.concatenate([T_left, T_right])
    mass = layout.particle_mass

    states = sod_states(units)
    for side, rho, n in (("left", layout.rho_left, layout.n_left), ("right", layout.rho_right, layout.n_right)):
        if not math.isclose(rho, states[side]["rho"], rel_tol=1e-12):
            raise UserError(f"sod: {side} density {rho:.6g}; expected {states[side]['rho']:.6g} (an 8:1 layout)")
        states[side]["n"] = n
    tube = periodic_tube(states, gamma, layout.box[0])
    valid_until = tube.valid_until()
    if not n_steps * dDelta <= valid_until:
        raise UserError(f"sod: end time nSteps*dDelta = {n_steps}*{dDelta:g} = {n_steps * dDelta:g} is after "
                        f"valid_until = {valid_until:.6g}; expected an end inside the exact solution's range")

    snap = common.gas_snapshot(pos, mass, temp, gamma, layout.box, layout.dim, n_smooth)
    parameters = common.run_parameters(dim=layout.dim, box=layout.box, gamma=gamma, units=units,
                                       eta_courant=eta_courant, n_steps=n_steps, dDelta=dDelta,
                                       out_interval=out_interval, n_smooth=n_smooth)
    glass = {"left": left_block.recipe, "right": right_block.recipe}
    scene = common.base_scene("sod", layout.dim, layout.box, gamma, layout.n_total, units, preset,
                              layout.resolution, glass)
    scene.update({
        "geometry": layout.geometry, "left": states["left"], "right": states["right"],
        "interfaces": [0.0, 0.5 * layout.box[0]], "valid_until": valid_until,
        "window": list(WINDOW), "t_end": n_steps * dDelta, "n_smooth": n_smooth,
        "particle_mass": mass,
    })
    if layout.cross is not None:
        scene["cross"] = layout.cross
    comment = (f"Sod shock tube ({layout.geometry}, {layout.dim}D, resolution {layout.resolution}: "
               f"{layout.n_left} + {layout.n_right} particles), written by sphtest ic")
    return common.IC(snap, parameters, scene, comment)


def make_sod(dim: int = 3, resolution: int = 256, geometry: str = "tube", *, cross: int | None = None,
             seed: int = 0, cache=None, glass_options: dict | None = None, **kwargs) -> common.IC:
    """The Sod IC from scratch: layout, glasses (cached by recipe), combination.

    ``kwargs`` go to :func:`sod_from_blocks` (preset, n_steps, dDelta, out_interval, n_smooth...).
    """
    layout = sod_layout(dim, resolution, geometry, cross)
    left, right = make_blocks(layout, seed=seed, cache=cache, gamma=kwargs.get("gamma", GAMMA),
                              glass_options=glass_options)
    return sod_from_blocks(layout, left, right, **kwargs)


def _check_state(path, scene: dict, side: str) -> None:
    state = scene.get(side)
    if not isinstance(state, dict):
        fail(path, side, f"{state!r} is not an object", "{rho, P, v, T_K, rho_kgm3, P_Pa}")
    for key in ("rho", "P"):
        number(path, state, key, f"{side}.", positive=True)
    number(path, state, "v", f"{side}.")
    for key in ("T_K", "rho_kgm3", "P_Pa"):
        number(path, state, key, f"{side}.", minimum=0.0)


def check_scene(path, scene: dict) -> None:
    """The sidecar's Sod keys: the two states, the interfaces half a tube apart, valid_until."""
    _check_state(path, scene, "left")
    _check_state(path, scene, "right")
    interfaces = vector(path, scene, "interfaces", 2)
    length = float(scene["box"][0])
    # The exact solution is a periodic tube: the second interface half a tube away.
    gap = (interfaces[1] - interfaces[0]) % length
    if not math.isclose(gap, 0.5 * length, rel_tol=1e-6, abs_tol=1e-9 * length):
        fail(path, "interfaces", f"{interfaces!r} are not half a tube (Lx = {length:g}) apart",
             "[x0, x0 + Lx/2] (a periodic tube)")
    number(path, scene, "valid_until", minimum=0.0)
