"""KH bounds per preset: max |metric|, calibrated on sphtest's own healthy runs.

Measured with ``benchmarks/problem_ladders.py`` (results in benchmarks/results/
problem_ladders.md), one thread, every snapshot (t = 0.1 ... 2; the mode's error while
linear theory holds, t <= 1) of the presets' default runs (Wendland C4, 40 neighbours,
alpha 1, beta 2, Balsara's switch): ci 96^2 and the ladder 32, 96, 128, 192, 256^2 (the
interface width 0.45-3.6 h). The rule of :mod:`sphtest.scoring.bounds`: the tightest
power law in the interface width in smoothing lengths above every value, times 1.5.

What they catch: the viscosity without Balsara's switch (the 96^2 CI scene's
amplitude_log_err -2.41 at t = 1 against a bound of 1.45; measured -0.95 with the switch).
The energy error is conservation, not resolution: a constant. The mixing gain has no
exact value to bound (SWIFT's SPHENIX mixes more than sphtest, not wrongly); it is reported.
"""
from __future__ import annotations

from ...scoring.bounds import Scaled

BOUNDS: dict[str, dict] = {
    "kh-2d": {
        "amplitude_log_err": Scaled(3.5, "interface", 0.8, (0.448, 3.59)),   # max 1.84 (32^2 at t = 1)
        "energy_err": 0.001, "pairing_fraction": 0.01, "bad_particles": 0,   # max 0.00041, 0, 0
    },
}
