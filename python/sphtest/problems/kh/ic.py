"""The Kelvin–Helmholtz IC: McNally, Lyra & Passy's band (``exact``) on one relaxed 2D glass
of the periodic unit square, centred on the origin.

The density contrast is made by mass, not by spacing: every particle of the one glass
has m_i = rho(y_i) / N^2. McNally's profile is smooth (the density changes over
L = 0.025, about one smoothing length at 64^2), with no contact for a spacing jump to
sit on; equal masses would need a spacing that varies continuously across the
interface, which a glass cut in two or stretched in y cannot give without an
anisotropic, unrelaxed layer right where the instability grows. On one glass the
particle order is the same isotropic one everywhere, every particle has the same
neighbours' geometry, the volumes m_i / rho_i are the same 1/N^2 the mode integral
weighs, and the mass is a Lagrangian colour (``mixing.colour``): the mixing measure reads
which fluid a particle came from. The price is a mass ratio of 2 across the interface,
where density-entropy SPH's contact error (the square test's) then acts as well.

u_i = P / ((gamma - 1) rho_i) with rho_i the glass's own SPH density of those masses
(``uniform.flow_ic``), so every particle starts at P = 2.5; v = (v_x(y), 0.01 sin 4 pi x).
The run goes to t = 2 (200 base steps of 0.01, a snapshot every 0.1): the linear phase to
t ~ 1, the rolls by t = 2. Dimensionless units.
"""
from __future__ import annotations

import numpy as np

from ...io.scene import fail, number
from .. import common
from ..uniform import UniformLayout, flow_ic, uniform_layout
# The Gresho vortex's run (and so its glasses): Wendland C4 with 40 neighbours, alpha 1 and
# beta 2 with Balsara's switch (the shear would otherwise be viscous), no conductivity.
from ..gresho.ic import ETA_COURANT, KERNEL, N_SMOOTH, RUN
from . import exact
from .mixing import mixedness

N_STEPS, DELTA, OUT_INTERVAL = 200, 0.01, 10


def kh_layout(dim: int = 2, resolution: int = 64) -> UniformLayout:
    """``resolution``^2 particles in the unit square (2D only)."""
    return uniform_layout("kh", dim, resolution, 1.0, dims=(2,))


def make_block(layout: UniformLayout, *, seed: int = 0, cache=None, glass_options: dict | None = None):
    """The glass the band is set on."""
    return common.glass_block(layout.shape, layout.box, seed=seed, cache=cache, gamma=exact.GAMMA,
                              glass_options=glass_options)


def kh_from_block(layout: UniformLayout, block: common.Block, *, setup: dict | None = None, kernel: int = KERNEL,
                  n_smooth: float = N_SMOOTH, preset: str | None = None, n_steps: int = N_STEPS,
                  dDelta: float = DELTA, out_interval: int = OUT_INTERVAL, eta_courant: float = ETA_COURANT):
    """The band on ``block``; refuses a glass that does not fit the layout."""
    setup = {**exact.STANDARD, **(setup or {})}
    ic = flow_ic("kh", layout, block, rho0=0.5 * (setup["rho1"] + setup["rho2"]),
                 velocity=lambda pos: exact.velocity(pos, setup),
                 pressure=lambda pos: np.full(len(pos), setup["P0"]), gamma=setup["gamma"], kernel=kernel,
                 n_smooth=n_smooth, run=RUN, preset=preset, n_steps=n_steps, dDelta=dDelta,
                 out_interval=out_interval, eta_courant=eta_courant,
                 density=lambda pos: exact.density(pos[:, 1], setup),
                 comment=f"Kelvin-Helmholtz (McNally et al. 2012, {layout.resolution}^2 particles), "
                         "written by sphtest ic")
    ic.scene.update({k: float(v) for k, v in setup.items()})
    ic.scene["light_mass"] = layout.particle_mass(setup["rho1"])
    gas = ic.snapshot.gas
    mass = np.asarray(gas["mass"], dtype=float)
    ic.scene["mixing0"] = mixedness(block.pos, mass, mass / np.asarray(gas["rho"], dtype=float), ic.scene)
    return ic


def make_kh(dim: int = 2, resolution: int = 64, *, seed: int = 0, cache=None, glass_options: dict | None = None,
            **kwargs):
    """The KH IC from scratch; ``kwargs`` go to :func:`kh_from_block`."""
    layout = kh_layout(dim, resolution)
    return kh_from_block(layout, make_block(layout, seed=seed, cache=cache, glass_options=glass_options), **kwargs)


def check_scene(path, scene: dict) -> None:
    """The sidecar's KH keys: the two densities and velocities, the width, pressure, seed."""
    for key in ("rho1", "rho2", "width", "P0", "light_mass"):
        number(path, scene, key, positive=True)
    for key in ("u1", "u2", "seed"):
        number(path, scene, key)
    if scene["rho2"] == scene["rho1"]:
        fail(path, "rho2", f"{scene['rho2']!r} equals rho1", "a band denser (or lighter) than the gas around it")
