"""Glass-like particle distributions: start sets, isentrope placement, damped
relaxation on the engine, tiling, scaling, files (thesis §3.3).

A :class:`Glass` is geometry: positions in a periodic box centred on 0
(``[-L/2, L/2)`` along each axis), unit mean density by convention; masses and
temperatures are chosen when it is written or built into an IC. It may carry
``u_rel``, the specific internal energy the relaxation ended with relative to
the target at mean density, so that the pressure noise it left is not lost.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io import atomic, cache, files, gasoline, tipsy
from ..engine import Engine, EngineConfig
from ..errors import UserError
from ..io.jsonsafe import plain
from .quality import MEASURE_NSMOOTH, box3, measure_density, noise, quality
from ..io.units import Units

START_KINDS = ("perturbed", "random", "grid-velocities")

# Recommended relaxation settings (measured: benchmarks/relax_quality.py).
# dDelta is given as a Courant-like number: base step = COURANT * spacing / c,
# c the sound speed at the target energy, so the recipe does not depend on units.
RECOMMENDED = {
    "kernel": 2,               # Wendland C4: no pairing with many neighbours
    "n_smooth": {1: 8.0, 2: 40.0, 3: 128.0},
    "courant": 1.0,
    "damper": 0.05,
    "isentrope_every": 10,
    "alpha": 1.0,
    "beta": 2.0,
    "steps": 400,
}
# Thesis units and temperature (dKpcUnit 0.02, dMsolUnit 1.96e4, T = 10 K).
THESIS_UNITS = (0.02, 1.96e4)
THESIS_TEMPERATURE = 10.0


def default_n_smooth(kernel: int, dim: int) -> float:
    """A sensible neighbour number for the kernel and dimension (cubic spline: 5 / 20 / 32)."""
    if kernel == 0:
        return MEASURE_NSMOOTH[dim]
    return RECOMMENDED["n_smooth"][dim]


@dataclass
class Glass:
    """A relaxed (or start) particle set in a periodic box."""

    pos: np.ndarray          # (N, dim)
    box: tuple               # length dim
    dim: int
    recipe: dict = field(default_factory=dict)
    quality: dict = field(default_factory=dict)
    u_rel: np.ndarray | None = None   # u / u0 per particle from the relaxation, or None

    @property
    def n(self) -> int:
        return int(self.pos.shape[0])

    @property
    def volume(self) -> float:
        return float(np.prod(self.box))

    @property
    def spacing(self) -> float:
        """Mean interparticle spacing (V/N)^(1/dim)."""
        return (self.volume / self.n) ** (1.0 / self.dim)

    def density_for_mass(self, total_mass: float) -> float:
        """Mean density if the particles carry ``total_mass`` together."""
        return float(total_mass) / self.volume

    def mass_for_density(self, density: float) -> float:
        """Particle mass that gives mean density ``density``."""
        return float(density) * self.volume / self.n

    def pos3(self) -> np.ndarray:
        """Positions padded to (N, 3) with zeros."""
        out = np.zeros((self.n, 3))
        out[:, : self.dim] = self.pos
        return out


# -- start distributions --------------------------------------------------------------

def _check_shape_box(shape, box, dim: int, need_cubic: bool):
    shape = tuple(int(s) for s in shape)
    box = tuple(float(b) for b in box)
    if len(shape) != dim:
        raise UserError(f"--shape: {len(shape)} numbers for a {dim}D glass; expected {dim}")
    if len(box) != dim:
        raise UserError(f"--box: {len(box)} lengths for a {dim}D glass; expected {dim}")
    if any(s <= 0 for s in shape):
        raise UserError(f"--shape: {','.join(map(str, shape))} has zero particles along an axis; "
                        "expected positive counts")
    if not all(math.isfinite(b) and b > 0 for b in box):
        raise UserError(f"--box: {','.join(map(str, box))}; expected positive finite lengths")
    if need_cubic:
        dx = box[0] / shape[0]
        for axis in range(1, dim):
            d = box[axis] / shape[axis]
            if abs(d - dx) > 1e-9 * dx:
                name = "xyz"[axis]
                raise UserError(
                    f"--box/--shape: cell size along {name} is {box[axis]:g}/{shape[axis]} = {d:.6g} but "
                    f"along x {box[0]:g}/{shape[0]} = {dx:.6g}; expected cubic cells (a {name} length of "
                    f"{dx * shape[axis]:.6g} for {shape[axis]} particles)")
    return shape, box


def grid_nodes(shape, box) -> np.ndarray:
    """Lower corners of the grid cells, (ix - Nx/2) * dx, ...; index i = x + Nx*(y + Ny*z)."""
    axes = [(np.arange(n) - n / 2.0) * (b / n) for n, b in zip(shape, box)]
    mesh = np.meshgrid(*axes, indexing="ij")
    # x fastest, as the thesis generators order particles.
    return np.stack([m.ravel(order="F") for m in mesh], axis=1)


def start_positions(kind, shape, box, dim, seed=0, perturbation=(0.1, 0.9), velocity=0.0):
    """A start distribution of ``prod(shape)`` particles in ``box`` (centred on 0).

    ``perturbed``: the thesis's grid, particle (ix, iy, iz) at ((ix - Nx/2 + U) dx, ...),
    U ~ U(perturbation) per coordinate, cubic cells required. ``random``: uniform.
    ``grid-velocities``: cell centres and random velocities of RMS speed ``velocity``
    (zero net momentum). Returns (pos (N, dim), vel (N, dim)); reproducible from ``seed``.
    """
    if kind not in START_KINDS:
        raise UserError(f"--start: {kind!r} is unknown; expected one of {', '.join(START_KINDS)}")
    shape, box = _check_shape_box(shape, box, dim, need_cubic=kind != "random")
    lo, hi = (float(p) for p in perturbation)
    if not 0.0 <= lo <= hi <= 1.0:
        raise UserError(f"perturbation: {lo:g}..{hi:g}; expected 0 <= low <= high <= 1 (cell fractions)")
    if velocity < 0:
        raise UserError(f"--velocity: {velocity:g}; expected a speed >= 0")
    rng = np.random.default_rng(seed)
    n = math.prod(shape)
    b = np.asarray(box)
    vel = np.zeros((n, dim))
    if kind == "random":
        pos = rng.uniform(-0.5, 0.5, size=(n, dim)) * b
    else:
        dx = b / np.asarray(shape)
        if kind == "perturbed":
            pos = grid_nodes(shape, box) + rng.uniform(lo, hi, size=(n, dim)) * dx
        else:
            pos = grid_nodes(shape, box) + 0.5 * dx
            if velocity > 0:
                vel = rng.normal(size=(n, dim))
                vel -= vel.mean(axis=0)
                vel *= velocity / np.sqrt(np.mean(np.sum(vel * vel, axis=1)))
    return wrap(pos, box), vel


def wrap(pos, box) -> np.ndarray:
    """Positions wrapped into [-L/2, L/2) along each axis."""
    b = np.asarray(box, dtype=np.float64)
    out = pos - b * np.floor(pos / b + 0.5)
    return np.where(out >= b / 2, out - b, out)


# -- isentropes -----------------------------------------------------------------------

def isentrope_u(rho, u0: float, gamma: float, rho_star=None) -> np.ndarray:
    """u_i = u0 (rho_i / rho*)^(gamma-1): every particle on the isentrope through (rho*, u0).

    Equivalent to T_i = T* (rho*/rho_i)^(1-gamma) (thesis eq. 3.15), or one entropy
    A = P / rho^gamma for all. ``rho_star`` defaults to the mean density.
    """
    rho = np.asarray(rho, dtype=np.float64)
    rho_star = float(rho.mean()) if rho_star is None else float(rho_star)
    return u0 * (rho / rho_star) ** (gamma - 1.0)


def sound_speed(u0: float, gamma: float) -> float:
    return math.sqrt(gamma * (gamma - 1.0) * u0)


# -- relaxation -----------------------------------------------------------------------

HISTORY_COLUMNS = ("step", "time", "vrms", "kinetic", "density_noise", "max_density_dev",
                   "pressure_noise", "measured_noise", "dt_min", "substeps", "wall_seconds")


def _parse_stop(stop_at) -> dict:
    if not stop_at:
        return {}
    if isinstance(stop_at, dict):
        items = stop_at.items()
    else:
        items = []
        for part in str(stop_at).split(","):
            name, sep, value = part.partition("=")
            if not sep:
                raise UserError(f"--stop-at: {part!r}; expected name=value with name noise or vrms")
            items.append((name.strip(), value))
    out = {}
    for name, value in items:
        if name not in ("noise", "vrms"):
            raise UserError(f"--stop-at: {name!r} is unknown; expected noise (density sigma/mean) or vrms")
        try:
            value = float(value)
        except ValueError:
            raise UserError(f"--stop-at: {name}={value!r}; expected a number") from None
        if not value > 0:
            raise UserError(f"--stop-at: {name}={value:g}; expected a positive target")
        out[name] = value
    return out


def _vrms(vel) -> float:
    return float(np.sqrt(np.mean(np.sum(vel * vel, axis=1))))


def _row(eng: Engine, dim: int, rec=None, measured=None) -> dict:
    rho = eng.raw.rho
    pressure = eng.raw.pressure
    return {
        "step": int(eng.raw.steps_done),
        "time": float(eng.time),
        "vrms": _vrms(np.asarray(eng.raw.vel)[:, :dim]),
        "kinetic": eng.kinetic_energy(),
        "density_noise": noise(rho),
        "max_density_dev": float(np.max(np.abs(rho / rho.mean() - 1.0))),
        "pressure_noise": noise(pressure),
        "measured_noise": measured,
        "dt_min": rec.dt_min if rec else None,
        "substeps": rec.substeps if rec else None,
        "wall_seconds": rec.wall_seconds if rec else None,
    }


def _check_relax(n: int, steps, dDelta, damper, isentrope_every) -> None:
    if n == 0:
        raise UserError("relax: no particles; expected at least one")
    if not (isinstance(steps, (int, np.integer)) and steps >= 0):
        raise UserError(f"--steps: {steps!r}; expected a step count >= 0")
    if not (dDelta > 0 and math.isfinite(dDelta)):
        raise UserError(f"--dt: {dDelta:g}; expected a positive base step dDelta")
    if not (damper >= 0 and math.isfinite(damper)):
        raise UserError(f"--damper: {damper:g}; expected a damping >= 0 (e-foldings of velocity per step)")
    if isentrope_every < 0:
        raise UserError(f"--isentrope-every: {isentrope_every}; expected a step count >= 0 (0: never)")


def relax(pos, box, dim, *, steps, dDelta, damper, kernel=0, n_smooth=None, gamma=5 / 3, alpha=1.0,
          beta=2.0, isentrope_every=0, stop_at=None, u0=1.0, vel=None, progress=None, mass=None, u=None,
          config: EngineConfig | None = None, measure_every=10, threads=0):
    """Relax particles toward a glass on the engine with velocity damping.

    ``damper`` is pkdgrav3's dVelocityDamper (e-foldings of velocity per base step,
    applied at opening kicks); ``u0`` the target specific energy at mean density
    (code units). The particles start on the isentrope through (mean rho, u0) unless
    ``u`` gives their energies; with ``isentrope_every`` = k they are put back on it
    every k steps (target ``u0``, or, with ``u0=None``, their mean entropy), which
    removes the viscous heat that would leave pressure noise. ``stop_at`` =
    {"noise": x, "vrms": y} (or "noise=x,vrms=y") ends the run early once every
    target is met; density noise is then the measurement kernel's (cubic spline,
    nSmooth 32 in 3D), checked every ``measure_every`` steps when it differs from
    the relaxation kernel. ``mass`` defaults to unit mean density. ``config``, if
    given, replaces the individual engine settings (a parameter file's).
    ``progress(row)`` is called after every step (the row and ``steps``, the count). Returns (pos, history, engine);
    history rows have the keys of :data:`HISTORY_COLUMNS`, row 0 the start state.
    """
    pos = np.asarray(pos, dtype=np.float64)
    n = pos.shape[0]
    _check_relax(n, steps, dDelta, damper, isentrope_every)
    targets = _parse_stop(stop_at)
    box = tuple(float(b) for b in box)
    config = _relax_config(config, box, dim, damper, kernel=kernel, n_smooth=n_smooth, gamma=gamma, alpha=alpha,
                           beta=beta, threads=threads)
    gamma = config.gamma
    if mass is None:
        mass = float(np.prod(box)) / n
    first_u = np.ones(n) if u is None else u
    eng = Engine(pos, vel, mass, first_u, config)
    eng.compute_density()
    u0 = _start_isentrope(eng, u0, gamma, own_u=u is not None)

    same_kernel = config.kernel == 0 and config.n_smooth == MEASURE_NSMOOTH[dim]

    def measured_noise(force=False):
        if same_kernel:
            return noise(eng.raw.rho)
        if force or ("noise" in targets and eng.raw.steps_done % measure_every == 0):
            return noise(measure_density(eng.get("pos")[:, :dim], box, dim, threads=threads))
        return None

    history = [_row(eng, dim, None, measured_noise(force=True))]
    if progress:  # each row with the step count, so a display can show the total
        progress(dict(history[0], steps=steps))
    for _ in range(steps):
        rec = eng.step(dDelta)
        if isentrope_every and eng.raw.steps_done % isentrope_every == 0:
            eng.set_u(isentrope_u(eng.get("rho"), u0, gamma))
        row = _row(eng, dim, rec, measured_noise())
        history.append(row)
        if progress:
            progress(dict(row, steps=steps))
        if targets and _met(targets, row):
            break
    return eng.get("pos")[:, :dim], history, eng


def _start_isentrope(eng: Engine, u0: float | None, gamma: float, own_u: bool) -> float:
    """The target u at mean density (None: the particles' mean entropy's); the particles put on its
    isentrope unless they start with their own energies."""
    if u0 is None:
        rho = eng.get("rho")
        u0 = float(np.mean(eng.get("u") * (rho.mean() / rho) ** (gamma - 1.0)))
    if not own_u:
        eng.set_u(isentrope_u(eng.get("rho"), u0, gamma))
    return u0


def _relax_config(config: EngineConfig | None, box: tuple, dim: int, damper, *, kernel, n_smooth, gamma, alpha,
                  beta, threads) -> EngineConfig:
    """The relaxation's engine settings: ``config`` (a parameter file's) with the damper, else from the arguments."""
    if config is not None:
        return EngineConfig(**{**config.__dict__, "velocity_damper": float(damper)})
    n_smooth = default_n_smooth(kernel, dim) if n_smooth is None else float(n_smooth)
    return EngineConfig(dim=dim, box=box3(box, dim), kernel=int(kernel), n_smooth=n_smooth,
                        alpha=alpha, beta=beta, gamma=gamma, velocity_damper=float(damper),
                        isentropic=True, threads=threads)


def _met(targets: dict, row: dict) -> bool:
    if "noise" in targets and (row["measured_noise"] is None or row["measured_noise"] > targets["noise"]):
        return False
    if "vrms" in targets and row["vrms"] > targets["vrms"]:
        return False
    return True


# -- glasses: make, cache, tile, scale ---------------------------------------------------

def recommended_dDelta(shape, box, dim, u0, gamma, courant=None) -> float:
    """Base step = courant * spacing / c (the recommended recipe's time step)."""
    courant = RECOMMENDED["courant"] if courant is None else courant
    spacing = (float(np.prod(box)) / math.prod(shape)) ** (1.0 / dim)
    return courant * spacing / sound_speed(u0, gamma)


def make_glass(shape, box, dim=None, *, start="perturbed", seed=0, steps=RECOMMENDED["steps"], dDelta=None,
               damper=RECOMMENDED["damper"], kernel=RECOMMENDED["kernel"], n_smooth=None, gamma=5 / 3,
               alpha=RECOMMENDED["alpha"], beta=RECOMMENDED["beta"],
               isentrope_every=RECOMMENDED["isentrope_every"], stop_at=None, u0=None,
               perturbation=(0.1, 0.9), velocity=0.0, progress=None, threads=0) -> Glass:
    """Make a glass: a start set relaxed with the recommended settings (override any).

    ``u0`` (code units) defaults to 10 K in the thesis units; ``dDelta`` to
    ``RECOMMENDED["courant"]`` spacings per sound crossing. The result's
    ``recipe`` records every setting, ``quality`` the measurement-kernel figures.
    """
    dim = len(shape) if dim is None else int(dim)
    if dim not in (1, 2, 3):
        raise UserError(f"--dim: {dim}; expected 1, 2 or 3")
    if u0 is None:
        u0 = float(Units(*THESIS_UNITS).u_from_T(THESIS_TEMPERATURE, gamma))
    if dDelta is None:
        _check_shape_box(shape, box, dim, need_cubic=False)
        dDelta = recommended_dDelta(shape, box, dim, u0, gamma)
    n_smooth = default_n_smooth(kernel, dim) if n_smooth is None else float(n_smooth)
    pos0, vel0 = start_positions(start, shape, box, dim, seed=seed, perturbation=perturbation, velocity=velocity)
    pos, history, eng = relax(pos0, box, dim, steps=int(steps), dDelta=float(dDelta), damper=float(damper),
                              kernel=kernel, n_smooth=n_smooth, gamma=gamma, alpha=alpha, beta=beta,
                              isentrope_every=int(isentrope_every), stop_at=stop_at, u0=u0, vel=vel0,
                              progress=progress, threads=threads)
    recipe = {
        "shape": [int(s) for s in shape], "box": [float(b) for b in box], "dim": dim, "start": start,
        "seed": int(seed), "perturbation": [float(p) for p in perturbation], "velocity": float(velocity),
        "steps": int(steps), "steps_done": history[-1]["step"], "dDelta": float(dDelta),
        "damper": float(damper), "kernel": int(kernel), "n_smooth": float(n_smooth), "gamma": float(gamma),
        "alpha": float(alpha), "beta": float(beta), "isentrope_every": int(isentrope_every),
        "stop_at": _parse_stop(stop_at), "u0": float(u0),
    }
    u_rel = eng.get("u") / u0
    vel = eng.get("vel")[:, :dim]
    q = quality(pos, box, dim, temperature=u_rel, grid_shape=shape if start != "random" else None,
                vel=vel, sound_speed=sound_speed(u0, gamma), threads=threads)
    glass = Glass(pos=pos, box=tuple(float(b) for b in box), dim=dim, recipe=recipe, quality=q, u_rel=u_rel)
    glass.history = history
    return glass


def recipe_key(recipe: dict) -> str:
    """A stable hash of a recipe (sorted JSON)."""
    text = json.dumps(plain(recipe), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _read_cached(path: Path) -> Glass:
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        u_rel = data["u_rel"] if "u_rel" in data.files else None
        return Glass(pos=np.array(data["pos"]), box=tuple(meta["box"]), dim=int(meta["dim"]),
                     recipe=meta["recipe"], quality=meta["quality"], u_rel=u_rel)


def cached_glass(cache_dir=None, **recipe) -> Glass:
    """``make_glass(**recipe)``, stored under a hash of the recipe; a later call reads it back.

    ``cache_dir`` is sphtest's cache folder (``sphtest.io.cache.root``: else
    ``$SPHTEST_CACHE``, ``$XDG_CACHE_HOME/sphtest``, ``~/.cache/sphtest``); the glass is
    ``glasses/glass-<key>.npz`` in it. A second process asking for the same glass
    while the first relaxes it waits for it instead of relaxing it again.
    """
    directory = cache.glasses(cache_dir)
    key_recipe = {k: v for k, v in recipe.items() if k not in ("progress", "threads")}
    path = directory / f"glass-{recipe_key(key_recipe)}.npz"
    if path.exists():
        return _read_cached(path)
    with cache.locked(path.with_suffix(".lock")):
        if path.exists():  # made by another process while this one waited
            return _read_cached(path)
        glass = make_glass(**recipe)
        meta = json.dumps(plain({"box": glass.box, "dim": glass.dim, "recipe": glass.recipe,
                                 "quality": glass.quality}))
        arrays = {"pos": glass.pos, "meta": np.array(meta)}
        if glass.u_rel is not None:
            arrays["u_rel"] = glass.u_rel
        with atomic.atomic_open(path, "wb") as fh:
            np.savez(fh, **arrays)
    return glass


def tile(glass: Glass, reps) -> Glass:
    """The periodic glass repeated reps[k] times along axis k (box grows to reps*box).

    A periodic glass tiles without seams; the quality figures carry over (the
    structure-factor peak scales with the number of copies, S/N does not).
    """
    reps = tuple(int(r) for r in reps)
    if len(reps) != glass.dim or any(r < 1 for r in reps):
        raise UserError(f"--tile: {','.join(map(str, reps))}; expected {glass.dim} counts >= 1")
    box = np.asarray(glass.box)
    copies = math.prod(reps)
    idx = np.stack(np.meshgrid(*[np.arange(r) for r in reps], indexing="ij"), axis=-1).reshape(-1, glass.dim)
    shifts = (idx + 0.5) * box - box * np.asarray(reps) / 2.0          # (copies, dim)
    pos = (glass.pos[None, :, :] + shifts[:, None, :]).reshape(-1, glass.dim)
    new_box = tuple(float(b * r) for b, r in zip(glass.box, reps))
    q = dict(glass.quality)
    q["n"] = glass.n * copies
    for key in ("s_lattice_max", "s_lattice_mean"):
        if key in q:
            q[key] = q[key] * copies
    if "grid_shape" in q:
        q["grid_shape"] = [int(s * r) for s, r in zip(q["grid_shape"], reps)]
    q["measured_on"] = "tile"
    recipe = {"tile": list(reps), "of": glass.recipe}
    u_rel = None if glass.u_rel is None else np.tile(glass.u_rel, copies)
    return Glass(pos=wrap(pos, new_box), box=new_box, dim=glass.dim, recipe=recipe, quality=q, u_rel=u_rel)


def scale(glass: Glass, box) -> Glass:
    """The glass scaled uniformly to ``box`` (every axis by the same factor).

    Density follows from the mass chosen later (:meth:`Glass.mass_for_density`).
    An anisotropic stretch would make the glass anisotropic, so it is refused.
    """
    box = tuple(float(b) for b in box)
    if len(box) != glass.dim:
        raise UserError(f"scale: {len(box)} lengths for a {glass.dim}D glass; expected {glass.dim}")
    factors = [b / g for b, g in zip(box, glass.box)]
    for axis, f in enumerate(factors[1:], start=1):
        if abs(f - factors[0]) > 1e-9 * factors[0]:
            raise UserError(f"scale: axis {'xyz'[axis]} would stretch by {f:.6g} but x by {factors[0]:.6g}; "
                            "expected one factor for all axes (tile first to change the shape)")
    recipe = {"scale": factors[0], "of": glass.recipe}
    return Glass(pos=wrap(glass.pos * factors[0], box), box=box, dim=glass.dim, recipe=recipe,
                 quality=dict(glass.quality), u_rel=None if glass.u_rel is None else glass.u_rel.copy())


# -- files ------------------------------------------------------------------------------

def sidecar_path(path) -> Path:
    """``OUT.tipsy`` -> ``OUT.json``."""
    path = Path(path)
    return path.with_suffix(".json") if path.suffix else path.with_name(path.name + ".json")


def write_glass(path, glass: Glass, temperature: float, units: Units, gamma: float, *, density: float = 1.0,
                mu: float = 1.0, time: float = 0.0) -> None:
    """Write the glass as Tipsy (gas, mean density ``density`` in code units) plus ``<name>.json``.

    Temperatures: ``temperature`` [K] times the relaxation's ``u_rel`` if the glass has
    it, else every particle on the isentrope through (mean rho, ``temperature``) at the
    measurement-kernel density. rho and hsmooth are the measurement kernel's.
    """
    pos3 = glass.pos3()
    mass = glass.mass_for_density(density)
    cfg = EngineConfig(dim=glass.dim, box=box3(glass.box, glass.dim), kernel=0,
                       n_smooth=MEASURE_NSMOOTH[glass.dim])
    eng = Engine(pos3, None, mass, 1.0, cfg)
    eng.compute_density()
    rho = eng.get("rho")
    if glass.u_rel is not None:
        temp = temperature * glass.u_rel
    else:
        temp = temperature * (rho / rho.mean()) ** (gamma - 1.0)
    snap = tipsy.gas_snapshot(time, mass, pos3, rho=rho, temp=temp, hsmooth=eng.get("fball") / 2.0)
    tipsy.write(path, snap)
    side = {
        "kind": "glass",
        "n": glass.n, "dim": glass.dim, "box": list(glass.box),
        "shape": glass.quality.get("grid_shape", glass.recipe.get("shape")),
        "density": density, "particle_mass": mass, "temperature": temperature, "gamma": gamma, "mu": mu,
        "units": units.as_dict(),
        "recipe": glass.recipe, "quality": glass.quality,
    }
    atomic.write_text(sidecar_path(path), json.dumps(plain(side), indent=2) + "\n")
    gasoline.write_param(Path(path).with_suffix(""), units, gamma=gamma, mean_molecular_weight=mu,
                         what=Path(path).name)


def infer_box(pos, dim: int):
    """The box pkdgrav3 users would have laid out for particles with this extent, or None.

    The largest length is the extent rounded up to 1/16 of its power of two; each
    other length the smallest largest/2^k that holds its extent. Accepted only if
    every extent fills its length to within two mean spacings.
    """
    pos = np.asarray(pos, dtype=np.float64)[:, :dim]
    extent = pos.max(axis=0) - pos.min(axis=0)
    big = float(extent.max())
    if not big > 0:
        return None
    step = 2.0 ** (math.floor(math.log2(big)) - 4)
    largest = math.ceil(big / step - 1e-9) * step
    box = []
    for e in extent:
        k = max(0, math.floor(math.log2(largest / e))) if e > 0 else 0
        box.append(largest / 2 ** k)
    spacing = (math.prod(box) / pos.shape[0]) ** (1.0 / dim)
    if any(b - e > 2 * spacing or e > b for b, e in zip(box, extent)):
        return None
    return tuple(box)


def read_glass(path, box=None, dim=None):
    """Read a glass (any gas Tipsy). Returns (Glass, where the box came from).

    Box: from the sidecar ``<name>.json`` if there is one, else from the particles'
    extent (:func:`infer_box`), else ``box``. An explicit ``box`` that disagrees with
    the sidecar or the extent is refused.
    """
    path = Path(path)
    snap = tipsy.read(path)
    if len(snap.gas) == 0:
        raise UserError(f"{path}: no gas particles; expected a gas Tipsy file")
    pos = snap.gas_pos()
    side_path = sidecar_path(path)
    side = None
    if side_path.exists():
        try:
            side = json.loads(files.read_text(side_path, "a glass sidecar"))
        except json.JSONDecodeError as err:
            raise UserError(f"{side_path}: line {err.lineno}: not JSON ({err.msg}); expected a glass sidecar") from None
    if side and "box" in side:
        found, source = tuple(float(b) for b in side["box"]), f"sidecar {side_path}"
        dim = int(side.get("dim", len(found)))
    else:
        if dim is None:
            dim = 3 if np.any(pos[:, 2] != 0) else (2 if np.any(pos[:, 1] != 0) else 1)
        found = infer_box(pos, dim)
        source = "particle extent"
        if found is None:
            if box is None:
                raise UserError(f"{path}: the box cannot be inferred from the particles' extent and there is "
                                f"no sidecar {side_path.name}; expected --box")
            found, source = tuple(float(b) for b in box), "--box"
    if box is not None and source != "--box":
        given = tuple(float(b) for b in box)
        if len(given) != len(found) or any(abs(a - b) > 1e-6 * max(found) for a, b in zip(given, found)):
            raise UserError(f"--box: {','.join(f'{b:g}' for b in given)} disagrees with the box "
                            f"{','.join(f'{b:g}' for b in found)} from the {source}; expected the same box or no --box")
    pos = wrap(pos[:, :dim], found)
    recipe = side.get("recipe", {}) if side else {"read_from": str(path)}
    q = side.get("quality", {}) if side else {}
    temp = np.asarray(snap.gas["temp"], dtype=np.float64)
    u_rel = None
    if side and side.get("temperature") and np.all(temp > 0):
        u_rel = temp / float(side["temperature"])
    glass = Glass(pos=pos, box=found, dim=dim, recipe=recipe, quality=q, u_rel=u_rel)
    return glass, source
