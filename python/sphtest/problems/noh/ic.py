"""The Noh implosion IC: a relaxed glass of density 1 in the periodic box [-1, 1)^d
(SWIFT's ``Noh_2D``/``Noh_3D``: side 2, the centre in the middle), every particle
moving at speed 1 towards the centre, the gas nearly cold.

The pressure P0 = 1e-6 (SWIFT's; the exact problem has 0, the engine needs u > 0)
is put in through u_i = P0 / ((gamma - 1) rho_i) with rho_i the glass's own SPH
density (``uniform.flow_ic``), so the cold gas starts at one pressure. Equal masses;
dimensionless units.

The box is periodic, so the flow is the exact one only inside r < 1 - t (gas from
further out came from beside the box's faces, where the periodic images stream
apart and leave a void): at t = 0.6 (60 base steps of 0.01, SWIFT's end time) the
shock is at r = 0.2 and the exact inflow reaches r = 0.4.
"""
from __future__ import annotations

import numpy as np

from ...io.scene import number, vector
from .. import common
from ..uniform import UniformLayout, flow_ic, uniform_layout
from .exact import noh

GAMMA = 5.0 / 3.0
SIDE = 2.0
RHO0, V0, P0 = 1.0, 1.0, 1e-6
ETA_COURANT = 0.3
N_STEPS, DELTA, OUT_INTERVAL = 60, 0.01, 10
RUN = {"dConstAlpha": 1.0, "dConstBeta": 2.0}


def noh_layout(dim: int = 2, resolution: int = 64) -> UniformLayout:
    """``resolution``^dim particles in [-1, 1)^dim (2D: a cylindrical implosion, 3D: spherical)."""
    return uniform_layout("noh", dim, resolution, SIDE, dims=(2, 3))


def make_block(layout: UniformLayout, *, seed: int = 0, cache=None, gamma: float = GAMMA,
               glass_options: dict | None = None) -> common.Block:
    """The glass the inflow is set on."""
    return common.glass_block(layout.shape, layout.box, seed=seed, cache=cache, gamma=gamma,
                              glass_options=glass_options)


def inflow_velocity(pos, v0: float = V0) -> np.ndarray:
    """-v0 r_hat at each position (0 for a particle on the centre)."""
    pos = np.asarray(pos, dtype=float)
    r = np.linalg.norm(pos, axis=1)
    return -v0 * pos / np.where(r > 0, r, np.inf)[:, None]


def noh_from_block(layout: UniformLayout, block: common.Block, *, gamma: float = GAMMA, p0: float = P0,
                   kernel: int = common.RUN_KERNEL, n_smooth=None, preset: str | None = None, n_steps: int = N_STEPS,
                   dDelta: float = DELTA, out_interval: int = OUT_INTERVAL,
                   eta_courant: float = ETA_COURANT) -> common.IC:
    """The implosion on ``block``; refuses a glass that does not fit the layout."""
    noh(layout.dim, gamma, RHO0, V0, p0)        # refuse impossible settings before any pass
    shape = {2: "cylindrical", 3: "spherical"}[layout.dim]
    ic = flow_ic("noh", layout, block, rho0=RHO0, velocity=lambda pos: inflow_velocity(pos, V0),
                 pressure=lambda pos: np.full(len(pos), float(p0)), gamma=gamma, kernel=kernel,
                 n_smooth=common.run_n_smooth(layout.dim) if n_smooth is None else float(n_smooth), run=RUN,
                 preset=preset, n_steps=n_steps, dDelta=dDelta, out_interval=out_interval, eta_courant=eta_courant,
                 comment=(f"Noh implosion ({layout.dim}D {shape}, {layout.resolution}^{layout.dim} particles), "
                          "written by sphtest ic"))
    ic.scene.update(v0=V0, p0=float(p0))
    return ic


def make_noh(dim: int = 2, resolution: int = 64, *, seed: int = 0, cache=None,
             glass_options: dict | None = None, **kwargs) -> common.IC:
    """The Noh IC from scratch; ``kwargs`` go to :func:`noh_from_block`."""
    layout = noh_layout(dim, resolution)
    block = make_block(layout, seed=seed, cache=cache, gamma=kwargs.get("gamma", GAMMA), glass_options=glass_options)
    return noh_from_block(layout, block, **kwargs)


def check_scene(path, scene: dict) -> None:
    """The sidecar's Noh keys: density, inflow speed, cold pressure, the centre, the IC's energies."""
    number(path, scene, "rho0", positive=True)
    number(path, scene, "v0", positive=True)
    number(path, scene, "p0", minimum=0.0)
    vector(path, scene, "centre")
    number(path, scene, "kinetic0", positive=True)
    number(path, scene, "thermal0", minimum=0.0)
