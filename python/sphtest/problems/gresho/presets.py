"""Gresho presets: a CI size, the convergence ladder and the reference resolution.

Every preset runs Wendland C4 with 40 neighbours on a glass relaxed with that same
kernel and neighbour number. A glass is in equilibrium only under the kernel it was
relaxed with, and the vortex, a pressure of about 5 balanced by a centrifugal force
of about 2 over h, feels the rest as noise: on the 64^2 glass relaxed with Wendland
C4 (40 neighbours), the radial acceleration of the IC is off the centrifugal one by
0.10 rms with that kernel, by 3.5 with the cubic spline at 20 neighbours (the
centrifugal acceleration is 2.1 rms); on the CI glass (Wendland C2, 20 neighbours)
the cubic spline is off by 3.2 (and Wendland C2 by 0.9).
"""
from __future__ import annotations

from ..presets import Preset
from .ic import KERNEL, N_SMOOTH

# The run's kernel and neighbours (ic.KERNEL, ic.N_SMOOTH) for the glass; the CI glass
# relaxes for 100 steps.
GLASS = {"kernel": KERNEL, "n_smooth": N_SMOOTH}
CI_GLASS = {**GLASS, "steps": 100}

PRESETS = {p.name: p for p in (
    Preset("ci", "gresho", 2, (32,), "32^2 glass (1024 particles): seconds on 2 cores", glass=CI_GLASS),
    Preset("ladder", "gresho", 2, (32, 64, 128, 256), "convergence ladder, 32^2 to 256^2", glass=GLASS),
    Preset("reference", "gresho", 2, (256,), "the reference resolution, 256^2 (65536 particles)", glass=GLASS),
)}
DEFAULT_RESOLUTION = {2: 32}
