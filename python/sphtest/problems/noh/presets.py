"""Noh presets: CI sizes, ladders in 2D and 3D and the reference resolutions.

The run is the thesis's kernel (pkdgrav3's cubic spline, nSmooth 20 in 2D, 32 in 3D)
with Monaghan's viscosity alpha 1, beta 2, on glasses relaxed as the other scenes'
(the CI ones cheaper). The cold inflow is insensitive to the glass's residual
pressure noise (P0 = 1e-6).
"""
from __future__ import annotations

from ..presets import CI_GLASS, CI_GLASS_2D, Preset

PRESETS = {p.name: p for p in (
    Preset("ci", "noh", 2, (64,), "2D 64^2 glass in [-1, 1)^2 (4096 particles): seconds on 2 cores", glass=CI_GLASS_2D),
    Preset("ci-3d", "noh", 3, (32,), "3D 32^3 glass in [-1, 1)^3 (32768 particles): no post-shock plateau yet",
           glass=CI_GLASS),
    Preset("ladder-2d", "noh", 2, (32, 64, 128, 256), "2D convergence ladder, 32^2 to 256^2"),
    Preset("ladder-3d", "noh", 3, (24, 32, 48, 64), "3D convergence ladder, 24^3 to 64^3"),
    Preset("reference", "noh", 2, (256,), "2D reference resolution, 256^2 (65536 particles)"),
    Preset("reference-3d", "noh", 3, (64,), "3D reference resolution, 64^3 (262144 particles)"),
)}
DEFAULT_RESOLUTION = {2: 64, 3: 32}
