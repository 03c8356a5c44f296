"""A scene's particles run a few base steps on the engine, back as scoring Particles (shared by problem tests)."""
from __future__ import annotations

from sphtest.engine import Engine
from sphtest.io import tipsy
from sphtest.io.units import Units
from sphtest.scoring.snapshot import particles


def run_particles(p, scene: dict, cfg, steps: int, delta: float):
    """(Particles after ``steps`` base steps of ``delta`` from ``p``, the last StepRecord, E0)."""
    dim = cfg.dim
    eng = Engine(p.pos[:, :dim], p.vel[:, :dim], p.mass, p.u, cfg)
    eng.compute_density()
    e0 = eng.kinetic_energy() + eng.thermal_energy()
    for _ in range(steps):
        rec = eng.step(delta)
    st = eng.state()
    units = Units.from_dict(scene["units"])
    snap = tipsy.gas_snapshot(st["time"], st["mass"], st["pos"], st["vel"], rho=st["rho"],
                              temp=units.T_from_u(st["u"], cfg.gamma), hsmooth=st["fball"] / 2)
    return particles(snap, scene), rec, e0
