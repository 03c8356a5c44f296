"""Noh bounds per preset: max |metric|, calibrated on sphtest's own healthy runs.

Measured with ``benchmarks/problem_ladders.py`` (results in benchmarks/results/
problem_ladders.md), one thread, every snapshot (t = 0.1 ... 0.6) of the presets' default
runs: noh-2d: ci 64 and ladder-2d 32, 64, 128, 256 (r_s 1.8-80 h); noh-3d: ci-3d 32 and
ladder-3d 24, 32, 48 (r_s 3.8-17 h; 64^3 not run). In 3D only the shock radius, L1 and the
energy are bounded: a plateau clear of the centre and the front exists only in the 48^3
run's last two snapshots (plateau -34 %, centre dip 0.64, entropy excess 6.4 at t = 0.6),
too few to calibrate on, so compare reports those metrics unbounded there. The rule of :mod:`sphtest.scoring.bounds` (the tightest power law in
the shock radius in post-shock smoothing lengths above every measurable value, times 1.5);
the comments give the largest |value| measured.

The wall heating (``centre_rho_dip``, ``centre_entropy_excess``) is bounded as the healthy
default run (alpha 1, no conductivity) has it: it does not converge away (0.50-0.53 and
3.1-3.5 at 64^2 ... 256^2), so its bounds catch it growing, not its presence; the
stability suite's ``noh-wall-heating`` case shows it beside conductivity. The energy error
is conservation, not resolution: a constant.
"""
from __future__ import annotations

from ...scoring.bounds import Scaled

BOUNDS: dict[str, dict] = {
    "noh-2d": {
        "plateau_rho_err": Scaled(0.21, "shock", 0.95, (15.6, 80)),      # max 0.137
        "shock_radius_err": Scaled(0.87, "shock", 0.95, (3.2, 80)),      # max 0.537 (32^2 at t = 0.2)
        "L1_rho_radial": Scaled(0.85, "shock", 0.75, (3.2, 80)),         # max 0.395
        "centre_rho_dip": Scaled(0.76, "shock", -0.05, (15.6, 80)),      # max 0.532
        "centre_entropy_excess": Scaled(4.7, "shock", -0.1, (15.6, 80)), # max 3.48
        "energy_err": 0.001, "pairing_fraction": 0.01, "bad_particles": 0,   # max 0.00031, 0, 0
    },
    "noh-3d": {
        "shock_radius_err": Scaled(0.95, "shock", 0.8, (3.8, 17)),       # max 0.564 (32^3 at t = 0.3)
        "L1_rho_radial": Scaled(0.73, "shock", 0.3, (3.8, 17)),          # max 0.465
        "energy_err": 0.001, "pairing_fraction": 0.01, "bad_particles": 0,   # max 0.00025, 0, 0
    },
}
