"""KH presets: a CI size, the convergence ladder and the reference resolution.

The Gresho vortex's kernel, neighbours and glasses (Wendland C4, 40 neighbours, the
32^2 base relaxed 400 steps with them and tiled): one glass cache serves both. No
scene is tiled 2 x 2: a tile of side 1/2 repeats the base's residual structure at
the seeded wavelength, and the glass's own noise then grows as the seeded mode does
(unseeded 64^2 band: M = 0.002 at t = 1; 96^2, 3 x 3 tiles: 2e-5; 128^2, 4 x 4: 2e-4).
The bases relaxed 100 steps or 16^2 are noisier still (unseeded M 0.009-0.014 at t = 1,
against the seeded mode's 0.03), so every preset takes the 400-step 32^2 base.
The CI scene runs the linear phase only (t = 1).
"""
from __future__ import annotations

from ..presets import Preset
from .ic import KERNEL, N_SMOOTH

GLASS = {"kernel": KERNEL, "n_smooth": N_SMOOTH}
LINEAR_PHASE = {"n_steps": 100}

PRESETS = {p.name: p for p in (
    Preset("ci", "kh", 2, (96,), "96^2 glass (9216 particles), the linear phase to t = 1: seconds on 2 cores",
           glass=GLASS, options=LINEAR_PHASE),
    Preset("ladder", "kh", 2, (32, 96, 128, 192, 256), "convergence ladder, 32^2 to 256^2 (no 2 x 2 tiling)",
           glass=GLASS),
    Preset("reference", "kh", 2, (256,), "the reference resolution, 256^2 (65536 particles)", glass=GLASS),
)}
DEFAULT_RESOLUTION = {2: 96}
