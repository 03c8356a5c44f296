"""The Gresho–Chan vortex IC: a relaxed 2D glass of density 1 in the periodic unit
square, the vortex's velocity (``exact.velocity``) and pressure set particle by
particle (``uniform.flow_ic``: u_i from the glass's own SPH density, so the IC is in
pressure and centrifugal equilibrium to the precision of the Tipsy file, and what the
run does to the vortex is the scheme's). Equal masses; dimensionless units.

The run goes to t = 1 (100 base steps of 0.01, a snapshot every 10: SWIFT's
cadence), about 0.8 turns of the vortex at its peak (period 2 pi 0.2 / 1 = 1.26).
"""
from __future__ import annotations

import numpy as np

from ...io.scene import number, vector
from .. import common
from ..uniform import UniformLayout, flow_ic, uniform_layout
from . import exact

GAMMA = 5.0 / 3.0
ETA_COURANT = 0.3
N_STEPS, DELTA, OUT_INTERVAL = 100, 0.01, 10
# Wendland C4 with 40 neighbours, on a glass relaxed with them (presets.py says why).
KERNEL, N_SMOOTH = 2, 40.0
# A steady flow: no shock to capture. Balsara's switch keeps the viscosity off the
# shear (the no-switch variant is the stability suite's failure).
RUN = {"dConstAlpha": 1.0, "dConstBeta": 2.0, "bSphBalsara": True}


def gresho_layout(dim: int = 2, resolution: int = 64) -> UniformLayout:
    """``resolution``^2 particles in the unit square (2D only: the vortex is a 2D flow)."""
    return uniform_layout("gresho", dim, resolution, 1.0, dims=(2,))


def make_block(layout: UniformLayout, *, seed: int = 0, cache=None, gamma: float = GAMMA,
               glass_options: dict | None = None) -> common.Block:
    """The glass the vortex is set on."""
    return common.glass_block(layout.shape, layout.box, seed=seed, cache=cache, gamma=gamma,
                              glass_options=glass_options)


def gresho_from_block(layout: UniformLayout, block: common.Block, *, gamma: float = GAMMA, p0: float = 0.0,
                      kernel: int = KERNEL, n_smooth: float = N_SMOOTH, preset: str | None = None,
                      n_steps: int = N_STEPS, dDelta: float = DELTA, out_interval: int = OUT_INTERVAL,
                      eta_courant: float = ETA_COURANT) -> common.IC:
    """The vortex on ``block``; refuses a glass that does not fit the layout."""
    ic = flow_ic("gresho", layout, block, rho0=exact.RHO, velocity=exact.velocity,
                 pressure=lambda pos: exact.pressure(np.hypot(pos[:, 0], pos[:, 1]), p0), gamma=gamma,
                 kernel=kernel, n_smooth=n_smooth, run=RUN, preset=preset, n_steps=n_steps, dDelta=dDelta,
                 out_interval=out_interval, eta_courant=eta_courant,
                 comment=f"Gresho-Chan vortex (2D, {layout.resolution}^2 particles), written by sphtest ic")
    ic.scene.update(p0=float(p0), kinetic_exact=exact.kinetic_energy(exact.RHO))
    return ic


def make_gresho(dim: int = 2, resolution: int = 64, *, seed: int = 0, cache=None,
                glass_options: dict | None = None, **kwargs) -> common.IC:
    """The Gresho IC from scratch; ``kwargs`` go to :func:`gresho_from_block`."""
    layout = gresho_layout(dim, resolution)
    block = make_block(layout, seed=seed, cache=cache, gamma=kwargs.get("gamma", GAMMA), glass_options=glass_options)
    return gresho_from_block(layout, block, **kwargs)


def check_scene(path, scene: dict) -> None:
    """The sidecar's Gresho keys: density, the added pressure, the centre, the IC's kinetic energy."""
    number(path, scene, "rho0", positive=True)
    number(path, scene, "p0", minimum=0.0)
    vector(path, scene, "centre")
    number(path, scene, "kinetic0", positive=True)
