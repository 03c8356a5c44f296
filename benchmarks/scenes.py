"""The benchmark scenes: particle sets ready for ``sphtest.engine.Engine``.

Every scene is built with ``sphtest.problems`` (the thesis's layouts, states, units
and run settings), but from **perturbed lattices** instead of relaxed glasses
(``sphtest.glass.make.start_positions("perturbed")``: each particle at its grid
node plus U(0.1, 0.9) of a cell per coordinate), so a benchmark needs no
relaxation and no glass cache. 1D tubes are exact lattices, as sphtest's ICs are.

- ``lattice``: a perturbed N^3 lattice in the unit box at density 1, uniform u
  (the pure engine-throughput case; the thesis's Sod temperature and units).
- ``sod_tube_3d``: the thesis's long tube at resolution N along x on the dense
  side: N x N/4 x N/4 + N/2 x N/8 x N/8 in 1 x 1/8 x 1/8, the dense spacing the
  same along every axis (N = 64: 16384 + 2048 = 18432 particles).
- ``sod_1d``: the 1D tube, N + N/8 lattice particles (N = 800: 900 particles).
- ``sedov_3d``: the Sedov blast, energy in the single particle nearest the centre.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
try:  # an installed sphtest wins; else this checkout's (engine built in place)
    import sphtest  # noqa: F401
except ImportError:
    sys.path.insert(0, str(ROOT / "python"))

from sphtest.glass import make as glass  # noqa: E402
from sphtest.engine import Engine, EngineConfig  # noqa: E402
from sphtest.problems import common  # noqa: E402
from sphtest.problems.sedov import ic as sedov  # noqa: E402
from sphtest.problems.sod import ic as sod  # noqa: E402
from sphtest.io.units import Units  # noqa: E402


@dataclass
class Scene:
    """One benchmark particle set and the settings it runs with.

    ``params`` are pkdgrav3 parameter values (``EngineConfig.from_params``);
    ``ic`` is the ``sphtest.problems.common.IC`` it came from (snapshot, parameters and
    sidecar scene, for ``sphtest run``/``sphtest compare``), None for ``lattice``.
    """

    name: str
    description: str
    pos: np.ndarray                 # (N, dim)
    mass: np.ndarray
    u: np.ndarray                   # specific internal energy, code units
    params: dict
    dDelta: float
    ic: object = None
    extra: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.mass)

    @property
    def dim(self) -> int:
        return int(self.params.get("iSphDimension", 3))

    def config(self, threads: int = 0) -> EngineConfig:
        """The engine settings for ``threads`` threads (0: all cores)."""
        return EngineConfig.from_params(self.params, threads=threads)

    def engine(self, threads: int = 0) -> Engine:
        """A fresh engine at the scene's initial state."""
        return Engine(self.pos, None, self.mass, self.u, self.config(threads))


def perturbed_block(shape, box, seed: int = 0) -> common.Block:
    """A perturbed lattice as an ``ics`` block (not ``regular``: the IC takes its SPH density)."""
    pos, _ = glass.start_positions("perturbed", tuple(shape), tuple(box), len(shape), seed=seed)
    recipe = {"kind": "perturbed-lattice", "shape": list(shape), "box": list(box), "seed": seed,
              "perturbation": [0.1, 0.9]}
    return common.Block(np.asarray(pos, dtype=np.float64), tuple(float(b) for b in box), len(shape), recipe, False)


def _from_ic(name: str, description: str, ic, dDelta: float, n_smooth: float, **extra) -> Scene:
    """A scene from an ``ics`` IC: u from the snapshot's temperatures with the IC's units."""
    gas = ic.snapshot.gas
    scene = ic.scene
    units = Units.from_dict(scene["units"])
    u = np.asarray(units.u_from_T(np.asarray(gas["temp"], dtype=np.float64), scene["gamma"],
                                  scene["mean_molecular_weight"]), dtype=np.float64)
    params = dict(ic.parameters)
    params["nSmooth"] = float(n_smooth)
    params["dDelta"] = float(dDelta)
    pos = ic.snapshot.gas_pos()[:, : scene["dim"]]
    return Scene(name, description, np.ascontiguousarray(pos), np.asarray(gas["mass"], dtype=np.float64), u,
                 params, float(dDelta), ic, dict(extra))


def lattice(n_side: int = 32, n_smooth: float = 32.0, seed: int = 0) -> Scene:
    """A perturbed ``n_side``^3 lattice at density 1 in the unit box, at rest, T = 10 K (thesis Sod units)."""
    n = n_side ** 3
    block = perturbed_block((n_side,) * 3, (1.0,) * 3, seed)
    units = Units(*sod.UNITS)
    u0 = float(units.u_from_T(sod.T_LEFT, sod.GAMMA))
    params = common.run_parameters(dim=3, box=(1.0, 1.0, 1.0), gamma=sod.GAMMA, units=units,
                                   eta_courant=sod.ETA_COURANT, n_steps=1, dDelta=sod.DELTA, out_interval=1)
    params["nSmooth"] = float(n_smooth)
    return Scene(f"lattice-{n_side}^3-ns{int(n_smooth)}",
                 f"perturbed {n_side}^3 lattice, unit box, rho 1, T 10 K, nSmooth {n_smooth:g}",
                 block.pos, np.full(n, 1.0 / n), np.full(n, u0), params, sod.DELTA)


def sod_tube_3d(resolution: int = 64, n_smooth: float = 48.0, cross: int | None = None, seed: int = 0,
                n_steps: int = sod.N_STEPS, dDelta: float = sod.DELTA) -> Scene:
    """The 3D Sod tube from perturbed lattices: ``resolution`` x c x c + half that in 1 x c/(2N) x c/(2N).

    ``cross`` c defaults to N/4 (N = 64: 64x16x16 + 32x8x8 = 18432 in 1 x 1/8 x 1/8).
    """
    c = resolution // 4 if cross is None else int(cross)
    layout = sod.sod_layout(3, resolution, "tube", c)
    left = perturbed_block(layout.left.shape, layout.left.box, seed)
    right = perturbed_block(layout.right.shape, layout.right.box, seed + 1)
    ic = sod.sod_from_blocks(layout, left, right, n_smooth=n_smooth, n_steps=n_steps, dDelta=dDelta,
                             out_interval=n_steps, preset=f"bench-tube-{resolution}")
    shape_l = "x".join(map(str, layout.left.shape))
    shape_r = "x".join(map(str, layout.right.shape))
    return _from_ic(f"sod3d-{layout.n_total}", f"3D Sod tube, perturbed lattices {shape_l} + {shape_r} "
                    f"= {layout.n_total} in {' x '.join(f'{b:g}' for b in layout.box)}, nSmooth {n_smooth:g}",
                    ic, dDelta, n_smooth, layout=layout)


def sod_1d(resolution: int = 800, n_smooth: float | None = None, n_steps: int = sod.N_STEPS,
           dDelta: float = sod.DELTA) -> Scene:
    """The 1D Sod tube: lattices of ``resolution`` + ``resolution``/8 particles in [-1/2, 1/2)."""
    layout = sod.sod_layout(1, resolution)
    n_smooth = common.run_n_smooth(1) if n_smooth is None else float(n_smooth)
    left, right = sod.make_blocks(layout)
    ic = sod.sod_from_blocks(layout, left, right, n_smooth=n_smooth, n_steps=n_steps, dDelta=dDelta,
                             out_interval=n_steps, preset=f"bench-1d-{resolution}")
    return _from_ic(f"sod1d-{layout.n_total}", f"1D Sod tube, lattices {layout.n_left} + {layout.n_right}, "
                    f"nSmooth {n_smooth:g}", ic, dDelta, n_smooth, layout=layout)


def sedov_3d(n_side: int = 32, n_smooth: float = 32.0, seed: int = 0, n_steps: int = 10,
             dDelta: float = sedov.DELTA) -> Scene:
    """The 3D Sedov blast in a perturbed ``n_side``^3 lattice; the thesis's energy in one particle."""
    layout = sedov.sedov_layout(3, n_side)
    block = perturbed_block(layout.shape, layout.box, seed)
    ic = sedov.sedov_from_block(layout, block, inject="particle", n_smooth=n_smooth, n_steps=n_steps,
                                dDelta=dDelta, out_interval=n_steps, preset=f"bench-sedov-{n_side}")
    return _from_ic(f"sedov3d-{n_side}^3", f"3D Sedov, perturbed {n_side}^3 lattice, E = {sedov.ENERGY_J:g} J "
                    f"in one particle, nSmooth {n_smooth:g}, dDelta {dDelta:g}", ic, dDelta, n_smooth)


def build(kind: str, size: int, n_smooth: float | None = None) -> Scene:
    """A scene by kind (lattice, sod3d, sod1d, sedov3d) and size (particles per side or resolution)."""
    if kind == "lattice":
        return lattice(size, 32.0 if n_smooth is None else n_smooth)
    if kind == "sod3d":
        return sod_tube_3d(size, 48.0 if n_smooth is None else n_smooth)
    if kind == "sod1d":
        return sod_1d(size, n_smooth)
    if kind == "sedov3d":
        return sedov_3d(size, 32.0 if n_smooth is None else n_smooth)
    raise ValueError(f"unknown scene kind {kind!r}; expected lattice, sod3d, sod1d or sedov3d")


KINDS = ("lattice", "sod3d", "sod1d", "sedov3d")
