"""Gresho bounds per preset: max |metric|, calibrated on sphtest's own healthy runs.

Measured with ``benchmarks/problem_ladders.py`` (results in benchmarks/results/
problem_ladders.md), one thread, every snapshot (t = 0.1 ... 1.0) of the presets'
default runs (Wendland C4, 40 neighbours, alpha 1, beta 2, Balsara's switch): ci 32^2 and
the ladder 32^2, 64^2, 128^2, 256^2 (the velocity peak at 3.6-29 h). The rule of
:mod:`sphtest.scoring.bounds`: the tightest power law in the peak's radius in smoothing
lengths above every value, times 1.5; the comments give the largest |value| measured.
The errors grow with time (the largest at t = 1), so an early snapshot has room.

What they catch (the 64^2 CI scene, broken on purpose): the viscosity without the
switch (kinetic_energy_loss 0.59, L1_vphi_binned 0.17 against bounds of 0.36 and 0.092),
no viscosity (the E0 error's particle noise unchecked: vr_rms 0.10 against 0.061) and the
cubic spline at 20 neighbours on the glass relaxed with Wendland C4 (presets.py:
L1_vphi_binned 0.14, kinetic_energy_loss 0.51 against 0.070 and 0.28).
"""
from __future__ import annotations

from ...scoring.bounds import Scaled

BOUNDS: dict[str, dict] = {
    "gresho-2d": {
        "L1_vphi_binned": Scaled(0.16, "vortex", 0.8, (3.58, 28.7)),         # max 0.103
        "L1_vphi": Scaled(0.17, "vortex", 0.7, (3.58, 28.7)),                # max 0.106
        "vr_rms": Scaled(0.089, "vortex", 0.55, (3.58, 28.7)),               # max 0.059
        "kinetic_energy_loss": Scaled(0.56, "vortex", 0.65, (3.58, 28.7)),   # max 0.369
        "pairing_fraction": 0.01, "bad_particles": 0,                        # max 0, 0
    },
}
