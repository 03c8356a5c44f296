"""Which fluid a KH particle is and how mixed its neighbourhood is.

The IC sets the density by mass on one glass, so a particle's mass says which fluid it
came from for the whole run (``colour``); SPH particles never exchange mass, so mixing
shows only as the fluids' particles interleaving within a kernel (``mixedness``).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def colour(mass, scene: dict) -> np.ndarray:
    """0 the light gas (rho1), 1 the band (rho2), in between across the smooth interface."""
    ratio = np.asarray(mass, dtype=float) / float(scene["light_mass"])
    return np.clip((ratio - 1.0) / (float(scene["rho2"]) / float(scene["rho1"]) - 1.0), 0.0, 1.0)


def neighbour_colour(pos, c, box, k: int) -> np.ndarray:
    """Each particle's colour averaged over its k nearest neighbours (itself included), periodic."""
    size = np.asarray(box, dtype=float)[:2]
    wrapped = np.mod(np.asarray(pos, dtype=float)[:, :2] + 0.5 * size, size)
    _, index = cKDTree(wrapped, boxsize=size).query(wrapped, k=min(int(k), len(c)))
    return np.asarray(c)[index].mean(axis=1)


def mixedness(pos, mass, volume, scene: dict) -> float:
    """The volume mean of 4 c (1 - c) over the neighbour-averaged colour c: 0 unmixed, 1 fully mixed."""
    c = neighbour_colour(pos, colour(mass, scene), scene["box"], round(float(scene.get("n_smooth", 40))))
    volume = np.asarray(volume, dtype=float)
    return float(np.sum(volume * 4.0 * c * (1.0 - c)) / np.sum(volume))
