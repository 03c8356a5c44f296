"""How good a glass is, as numbers: density and pressure noise, residual motion,
and how much of the start grid survives.

Noise is measured with a fixed *measurement* kernel (M4 cubic spline, nSmooth 32
in 3D, the kernel the thesis's runs use), whatever kernel relaxed the glass, so
glasses made different ways compare on one scale. Grid survival is the
structure factor S(k) = |sum_j exp(i k.x_j)|^2 / N at the start grid's
reciprocal-lattice vectors: S ~ 1 for a random set, S = N for a perfect lattice.
"""
from __future__ import annotations

import itertools
import math

import numpy as np

from ..engine import Engine, EngineConfig
from ..errors import UserError

# Measurement kernel: M4 cubic spline; nSmooth for about 2.4 particle spacings of support.
MEASURE_KERNEL = 0
MEASURE_NSMOOTH = {1: 5.0, 2: 20.0, 3: 32.0}


def box3(box, dim: int) -> tuple:
    """A box padded to the engine's three lengths (unused axes get length 1)."""
    box = tuple(float(b) for b in box)
    if len(box) != dim:
        raise UserError(f"box: {len(box)} lengths for a {dim}D glass; expected {dim}")
    return box + (1.0,) * (3 - dim)


def measure_density(pos, box, dim: int, *, kernel: int = MEASURE_KERNEL, n_smooth=None,
                    threads: int = 0) -> np.ndarray:
    """SPH density of unit-mean-density particles (mass V/N each) at ``pos`` in a periodic box."""
    pos = np.asarray(pos, dtype=np.float64)
    n = pos.shape[0]
    if n == 0:
        raise UserError("glass: no particles; expected at least one")
    n_smooth = MEASURE_NSMOOTH[dim] if n_smooth is None else float(n_smooth)
    volume = float(np.prod(box))
    cfg = EngineConfig(dim=dim, box=box3(box, dim), kernel=kernel, n_smooth=n_smooth, threads=threads)
    eng = Engine(pos, None, volume / n, 1.0, cfg)
    eng.compute_density()
    return eng.get("rho")


def noise(values) -> float:
    """Relative scatter sigma/mean."""
    values = np.asarray(values, dtype=np.float64)
    return float(values.std() / values.mean())


def infer_grid_shape(n: int, box, dim: int):
    """The grid with cubic cells that holds ``n`` particles in ``box``, or None if there is none."""
    spacing = (float(np.prod(box)) / n) ** (1.0 / dim)
    shape = tuple(int(round(b / spacing)) for b in box)
    if min(shape) < 1 or math.prod(shape) != n:
        return None
    return shape


def lattice_wave_vectors(grid_shape, box, dim: int) -> np.ndarray:
    """Reciprocal-lattice vectors k = 2 pi n / spacing of the grid, n in {-1,0,1}^dim, one of each +-k pair."""
    spacing = np.asarray(box, dtype=np.float64) / np.asarray(grid_shape, dtype=np.float64)
    ks = []
    for n in itertools.product((-1, 0, 1), repeat=dim):
        n = np.array(n)
        nz = n[n != 0]
        if nz.size and nz[0] > 0:       # first non-zero component positive: one of each pair
            ks.append(2.0 * np.pi * n / spacing)
    return np.array(ks)


def structure_factor(pos, k: np.ndarray) -> np.ndarray:
    """S(k) = |sum_j exp(i k.x_j)|^2 / N for each row of ``k``."""
    pos = np.asarray(pos, dtype=np.float64)
    dim = k.shape[1]
    phase = pos[:, :dim] @ k.T                     # (N, nk)
    re = np.cos(phase).sum(axis=0)
    im = np.sin(phase).sum(axis=0)
    return (re * re + im * im) / pos.shape[0]


def seam_noise(pos, rho, box, reps, width: float) -> tuple[float, float]:
    """Density scatter at a tiling's seams and away from them: (seam, interior).

    The tiling ``reps`` of ``box`` has faces every box/reps along each axis (and at the
    box's own periodic faces); particles within ``width`` of a face are the seam's.
    Each figure is the RMS of rho/<rho> - 1 over its particles, <rho> the mean of all.
    """
    pos = np.asarray(pos, dtype=np.float64)
    dim = pos.shape[1]
    tile_box = np.asarray(box, dtype=np.float64)[:dim] / np.asarray(reps, dtype=np.float64)[:dim]
    # Faces sit at -L/2 + k * tile (k integer): distance to the nearest along each axis.
    phase = np.mod(pos + np.asarray(box, dtype=np.float64)[:dim] / 2.0, tile_box)
    near = np.minimum(phase, tile_box - phase) < width
    seam = np.any(near[:, np.asarray(reps)[:dim] > 1], axis=1)
    dev = np.asarray(rho, dtype=np.float64) / np.mean(rho) - 1.0
    if not seam.any() or seam.all():
        raise UserError(f"seam_noise: width {width:g} leaves no particles {'off' if seam.all() else 'at'} "
                        "the seams; expected a width below half a tile")
    return float(np.sqrt(np.mean(dev[seam] ** 2))), float(np.sqrt(np.mean(dev[~seam] ** 2)))


# The figures of merit ``quality`` reports (and suites may bound); the rest of its dict describes the measurement.
QUALITY_METRICS = ("density_noise", "max_density_dev", "pressure_noise", "vrms", "vrms_over_c", "s_lattice_max",
                   "s_lattice_mean", "grid_survival")


def quality(pos, box, dim: int, *, kernel: int = MEASURE_KERNEL, n_smooth=None, temperature=None,
            grid_shape=None, vel=None, sound_speed=None, threads: int = 0) -> dict:
    """Quality figures of a particle distribution in a periodic box.

    Returns ``density_noise`` (sigma/mean of rho with the measurement kernel),
    ``max_density_dev`` (max |rho - mean| / mean), ``pressure_noise`` (sigma/mean of
    rho*T; with ``temperature`` per particle or a scalar, else None),
    ``vrms`` and ``vrms_over_c`` (with ``vel`` and ``sound_speed``), and the
    structure factor at the start grid's reciprocal-lattice vectors:
    ``s_lattice_max``, ``s_lattice_mean`` and ``grid_survival`` = max S / N
    (1 for the lattice itself, about 1/N for a random set). ``grid_shape``
    defaults to the cubic-cell grid that fits N in the box, if there is one.
    """
    pos = np.asarray(pos, dtype=np.float64)[:, :dim]
    n = pos.shape[0]
    n_smooth = MEASURE_NSMOOTH[dim] if n_smooth is None else float(n_smooth)
    rho = measure_density(pos, box, dim, kernel=kernel, n_smooth=n_smooth, threads=threads)
    out = {
        "n": int(n),
        "measure_kernel": int(kernel),
        "measure_nsmooth": float(n_smooth),
        "density_noise": noise(rho),
        "max_density_dev": float(np.max(np.abs(rho / rho.mean() - 1.0))),
        "pressure_noise": None,
    }
    if temperature is not None:
        pressure = rho * np.broadcast_to(np.asarray(temperature, dtype=np.float64), rho.shape)
        out["pressure_noise"] = noise(pressure)
    if vel is not None:
        v = np.asarray(vel, dtype=np.float64)
        vrms = float(np.sqrt(np.mean(np.sum(v * v, axis=1))))
        out["vrms"] = vrms
        if sound_speed:
            out["vrms_over_c"] = vrms / float(sound_speed)
    shape = tuple(grid_shape) if grid_shape is not None else infer_grid_shape(n, box, dim)
    if shape is not None:
        k = lattice_wave_vectors(shape, box, dim)
        s = structure_factor(pos, k)
        out.update({
            "grid_shape": list(shape),
            "s_lattice_max": float(s.max()),
            "s_lattice_mean": float(s.mean()),
            "grid_survival": float(s.max() / n),
        })
    return out


def format_quality(q: dict) -> str:
    """One line of the figures that matter, for terminals and logs."""
    parts = [f"density noise {100 * q['density_noise']:.3f} %",
             f"max |drho|/rho {100 * q['max_density_dev']:.2f} %"]
    if q.get("pressure_noise") is not None:
        parts.append(f"pressure noise {100 * q['pressure_noise']:.3f} %")
    if q.get("vrms") is not None:
        parts.append(f"vrms {q['vrms']:.3g}" + (f" ({q['vrms_over_c']:.2g} c)" if "vrms_over_c" in q else ""))
    if "grid_survival" in q:
        parts.append(f"S(k_grid) max {q['s_lattice_max']:.3g} (grid survival {q['grid_survival']:.3g})")
    return ", ".join(parts)
