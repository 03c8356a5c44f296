"""What every IC shares: the glasses it is cut from, the density pass that gives
rho and hsmooth, the thesis's run settings, and writing the IC triple
``PREFIX.tipsy`` + ``PREFIX.par`` + ``PREFIX.json``.

The triple is self-contained: the .par names the Tipsy file and the run by their
basenames, so ``sphtest run PREFIX.par`` (or pkdgrav3) started in that folder reads
the IC and writes its snapshots and log beside it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..glass import make as glass_mod
from ..io import atomic, gasoline, params, tipsy
from ..engine import Engine, EngineConfig
from ..errors import UserError
from ..io.jsonsafe import plain
from ..glass.quality import box3
from ..io.scene import SCENE_VERSION, validate_scene, write_scene
from ..io.units import Units

# The largest glass side relaxed in one piece; bigger blocks are tiled from it.
MAX_GLASS_SIDE = 32
# Run kernel: pkdgrav3's default (the thesis left iKernelType commented out).
RUN_KERNEL = 0
MEAN_MOLECULAR_WEIGHT = 1.0


def run_n_smooth(dim: int) -> float:
    """The run's nSmooth: the thesis's 32 in 3D, the cubic spline's equivalents in 1D/2D."""
    return glass_mod.default_n_smooth(RUN_KERNEL, dim)


@dataclass(frozen=True)
class ICFiles:
    """The files of an IC: the triple, and the units for pynbody (``sphtest.io.gasoline``)."""

    tipsy: Path
    par: Path
    json: Path
    param: Path


def ic_paths(prefix) -> ICFiles:
    """``PREFIX.tipsy``, ``PREFIX.par``, ``PREFIX.json``, ``PREFIX.param``."""
    prefix = Path(prefix)
    if not prefix.name or prefix.name in (".", ".."):
        raise UserError(f"-o: {str(prefix)!r} has no file name; expected a prefix such as runs/sod")
    return ICFiles(*(prefix.with_name(prefix.name + ext) for ext in (".tipsy", ".par", ".json", ".param")))


# -- positions ----------------------------------------------------------------------------

def lattice(shape, box, offset: float = 0.5) -> np.ndarray:
    """A regular lattice of ``prod(shape)`` points in ``box`` centred on 0, x fastest.

    ``offset`` 0.5 puts points at cell centres; 0 puts one on the origin (even counts).
    """
    # (i + offset - n/2) * dx: symmetric about 0 to the last bit.
    axes = [(np.arange(n) + offset - n / 2.0) * (b / n) for n, b in zip(shape, box)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return glass_mod.wrap(np.stack([m.ravel(order="F") for m in mesh], axis=1), box)


def tile_reps(shape, min_reps=None, max_side: int = MAX_GLASS_SIDE) -> tuple:
    """Per axis, the fewest copies r (a divisor of the count) with count/r <= ``max_side``.

    Tiling keeps the cell size, so a block with cubic cells has a base with cubic cells.
    ``min_reps`` asks for at least that many copies (rounded up to a divisor).
    """
    reps = []
    for axis, count in enumerate(shape):
        low = 1 if min_reps is None else int(min_reps[axis])
        r = next((r for r in range(max(low, 1), count + 1) if count % r == 0 and count // r <= max_side), count)
        reps.append(r)
    return tuple(reps)


def _cubic_cells(shape, box) -> bool:
    cells = [b / n for n, b in zip(shape, box)]
    return all(abs(c - cells[0]) <= 1e-9 * cells[0] for c in cells)


@dataclass
class Block:
    """Positions of one uniform region before it is placed in the IC, and how they were made."""

    pos: np.ndarray        # (N, dim), centred on 0 in ``box``
    box: tuple
    dim: int
    recipe: dict
    regular: bool          # a lattice: exactly uniform, no density pass needed


def lattice_block(shape, box, offset: float = 0.5) -> Block:
    """A lattice block (the natural 1D equilibrium)."""
    shape = tuple(int(s) for s in shape)
    box = tuple(float(b) for b in box)
    return Block(lattice(shape, box, offset), box, len(shape),
                 {"kind": "lattice", "shape": list(shape), "box": list(box), "offset": offset}, True)


def glass_block(shape, box, *, seed: int = 0, cache=None, gamma: float = 5 / 3, min_reps=None,
                glass_options: dict | None = None) -> Block:
    """A glass of ``prod(shape)`` particles in ``box``, tiled from a relaxed base of at most
    ``MAX_GLASS_SIDE`` particles a side and cached by its recipe (``sphtest.glass.make.cached_glass``).

    The base starts from the thesis's perturbed grid when its cells are cubic, else
    from random positions. ``glass_options`` overrides the relaxation recipe (steps, kernel...);
    its ``tile_side`` replaces ``MAX_GLASS_SIDE``.
    """
    shape = tuple(int(s) for s in shape)
    box = tuple(float(b) for b in box)
    dim = len(shape)
    if len(box) != dim:
        raise UserError(f"glass: {len(box)} box lengths for shape {shape}; expected {dim}")
    glass_options = dict(glass_options or {})
    max_side = int(glass_options.pop("tile_side", MAX_GLASS_SIDE))
    reps = tile_reps(shape, min_reps, max_side)
    base_shape = tuple(s // r for s, r in zip(shape, reps))
    base_box = tuple(b / r for b, r in zip(box, reps))
    recipe = {"shape": base_shape, "box": base_box, "dim": dim, "seed": int(seed), "gamma": float(gamma),
              "start": "perturbed" if _cubic_cells(base_shape, base_box) else "random"}
    recipe.update(glass_options)
    base = glass_mod.cached_glass(cache_dir=cache, **recipe)
    if base.n != math.prod(base_shape) or base.dim != dim:
        raise UserError(f"glass cache: a glass of {base.n} particles in {base.dim}D for shape {base_shape}; "
                        "expected the recipe's count (delete the cached file)")
    glass = glass_mod.tile(base, reps) if any(r > 1 for r in reps) else base
    return Block(np.asarray(glass.pos, dtype=np.float64), tuple(glass.box), dim, glass.recipe, False)


def glass_blocks(specs, *, cache=None, gamma: float = 5 / 3, glass_options: dict | None = None) -> tuple:
    """``glass_block(**spec)`` for each spec (shape, box, seed, min_reps), the glasses to relax
    relaxed at once, one per core, when each engine takes one thread by itself.

    A base glass below ``MIN_PARTICLES_PER_THREAD`` x 2 particles runs on one thread, so
    relaxing the two glasses of a tube one after the other leaves a core idle (the
    thesis's tube: two 16^3 glasses, 35 s each). With a progress display (a bar per
    glass) or an explicit thread count they go one after the other.
    """
    from concurrent.futures import ThreadPoolExecutor

    from ..engine.threads import MIN_PARTICLES_PER_THREAD, available_cores

    def build(spec):
        return glass_block(spec["shape"], spec["box"], seed=spec.get("seed", 0), cache=cache, gamma=gamma,
                           min_reps=spec.get("min_reps"), glass_options=glass_options)

    options = glass_options or {}
    side = int(options.get("tile_side", MAX_GLASS_SIDE))
    one_thread = all(math.prod(s // r for s, r in zip(spec["shape"], tile_reps(spec["shape"], spec.get("min_reps"), side)))
                     < 2 * MIN_PARTICLES_PER_THREAD for spec in specs)
    workers = min(len(specs), available_cores())
    if workers < 2 or not one_thread or options.get("progress") or options.get("threads"):
        return tuple(build(spec) for spec in specs)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return tuple(pool.map(build, specs))


def check_block(block, shape, box, what: str) -> None:
    """Refuse a glass that does not fit the layout: wrong dimension, count or box."""
    pos = np.asarray(block.pos)
    dim = len(shape)
    n = math.prod(shape)
    if pos.ndim != 2 or pos.shape[1] != dim:
        raise UserError(f"{what}: positions of shape {pos.shape}; expected ({n}, {dim}) for a {dim}D layout")
    if pos.shape[0] != n:
        raise UserError(f"{what}: {pos.shape[0]} particles; expected {n} "
                        f"({' x '.join(map(str, shape))}) for this layout")
    if len(block.box) != dim or any(not math.isclose(a, b, rel_tol=1e-9) for a, b in zip(block.box, box)):
        raise UserError(f"{what}: box {tuple(block.box)}; expected {tuple(box)}")
    half = np.asarray(box) / 2.0
    if np.any(pos < -half * (1 + 1e-12)) or np.any(pos >= half * (1 + 1e-12)):
        raise UserError(f"{what}: positions outside the box [-L/2, L/2) of {tuple(box)}; "
                        "expected a periodic glass centred on 0")


# -- densities and temperatures ---------------------------------------------------------------

def density_pass(pos, mass, box, dim: int, gamma: float, n_smooth=None, kernel: int = RUN_KERNEL,
                 threads: int = 0):
    """SPH density and support radius fBall of ``pos`` in the periodic ``box`` (run kernel)."""
    n_smooth = run_n_smooth(dim) if n_smooth is None else float(n_smooth)
    cfg = EngineConfig(dim=dim, box=box3(box, dim), kernel=kernel, n_smooth=n_smooth, gamma=gamma,
                       threads=threads)
    eng = Engine(np.asarray(pos)[:, :dim], None, mass, 1.0, cfg)
    eng.compute_density()
    return eng.get("rho"), eng.get("fball")


def isentrope_temperature(T_side: float, block: Block, gamma: float, n_smooth=None) -> np.ndarray:
    """T_i = T_side (rho_i / <rho>)^(gamma-1) from the block's own density (thesis §3.3.3).

    rho_i is the block's SPH density in its own periodic box, as the thesis took it
    from the relaxed glass; a lattice is uniform, so every T_i = T_side.
    """
    n = block.pos.shape[0]
    if block.regular:
        return np.full(n, float(T_side))
    rho, _ = density_pass(block.pos, float(np.prod(block.box)) / n, block.box, block.dim, gamma, n_smooth)
    return glass_mod.isentrope_u(rho, float(T_side), gamma)


# -- parameter file ---------------------------------------------------------------------------

def run_parameters(*, dim: int, box, gamma: float, units: Units, eta_courant: float, n_steps: int,
                   dDelta: float, out_interval: int, n_smooth=None) -> dict:
    """The thesis's run settings (reference §1.3) as pkdgrav3 2023 parameters.

    1D and 2D add sphtest's ``iSphDimension``, which makes the file sphtest-only.
    """
    box = box3(tuple(box)[:dim], dim)
    values = {
        "bDoGas": True, "bNewSPH": True, "bMeshlessHydro": False,
        "bDoGravity": False, "bEwald": False, "bComove": False, "bPeriodic": True,
        "dxPeriod": box[0], "dyPeriod": box[1], "dzPeriod": box[2],
        "nSmooth": int(round(run_n_smooth(dim) if n_smooth is None else n_smooth)),
        "iKernelType": RUN_KERNEL,
        "dConstAlpha": 1.5, "dConstBeta": 3.0, "dConstGamma": float(gamma),
        "dEtaCourant": float(eta_courant), "bEpsAccStep": True, "dBallSizeLimit": 1.0,
        "bGasIsentropic": True, "bGasBuiltinIdeal": True,
        "bGasConsistentPrediction": True, "bGasOnTheFlyPrediction": False, "bGasInterfaceCorrection": False,
        "dFastGasFraction": 0.01, "bNewKDK": True,
        "dKpcUnit": units.kpc_unit, "dMsolUnit": units.msol_unit, "dMeanMolWeight": MEAN_MOLECULAR_WEIGHT,
        "iStartStep": 0, "nSteps": int(n_steps), "dDelta": float(dDelta),
        "iOutInterval": int(out_interval), "iLogInterval": 1,
        "bStandard": True, "bOverwrite": True, "bWriteIC": True,
    }
    if dim != 3:
        values["iSphDimension"] = dim
    if units.is_dimensionless:
        # pkdgrav3 without dKpcUnit/dMsolUnit: every conversion 1, k_B/m_H = dGasConst.
        del values["dKpcUnit"], values["dMsolUnit"]
        values["dGasConst"] = units.gas_const
    return values


# -- writing ---------------------------------------------------------------------------------

@dataclass
class IC:
    """A built IC: the snapshot, the parameter values (without file names) and the scene."""

    snapshot: tipsy.Snapshot
    parameters: dict
    scene: dict
    comment: str = ""


def base_scene(test: str, dim: int, box, gamma: float, n: int, units: Units, preset: str | None,
               resolution, glass: dict) -> dict:
    """The keys every sidecar has (io/scene.py's format)."""
    box = list(box3(tuple(box)[:dim], dim))
    return {"sphtest_scene": SCENE_VERSION, "test": test, "dim": dim, "gamma": float(gamma), "box": box,
            "t0": 0.0, "n_particles": int(n), "units": units.as_dict(),
            "mean_molecular_weight": MEAN_MOLECULAR_WEIGHT, "preset": preset or "custom",
            "resolution": resolution, "glass": plain(glass)}


def gas_snapshot(pos, mass, temp, gamma: float, box, dim: int, n_smooth=None):
    """The IC's Tipsy gas (big-endian): rho and hsmooth = fBall/2 from one density pass."""
    rho, fball = density_pass(pos, mass, box, dim, gamma, n_smooth)
    return tipsy.gas_snapshot(0.0, mass, pos, rho=rho, temp=temp, hsmooth=fball / 2.0,
                              metals=0.0, phi=0.0, byteorder="big")


def write_ic(prefix, ic: IC) -> ICFiles:
    """Write ``PREFIX.tipsy``, ``PREFIX.par`` (2023 dialect), ``PREFIX.json`` and ``PREFIX.param`` atomically.

    achInFile and achOutName are basenames, so the run is started in the prefix's folder.
    """
    files = ic_paths(prefix)
    values = dict(ic.parameters)
    values["achInFile"] = files.tipsy.name
    values["achOutName"] = Path(prefix).name
    # Check both before writing anything, so a bad IC leaves no partial triple.
    text = params.dumps(values, "2023", ic.comment or None)
    scene = plain(ic.scene)
    validate_scene(scene, files.json)
    tipsy.write(files.tipsy, ic.snapshot, byteorder="big")
    atomic.write_text(files.par, text)
    write_scene(files.json, scene)
    gasoline.write_param(prefix, Units.from_params(values), gamma=values["dConstGamma"],
                         mean_molecular_weight=values.get("dMeanMolWeight", MEAN_MOLECULAR_WEIGHT),
                         what=files.tipsy.name)
    return files
